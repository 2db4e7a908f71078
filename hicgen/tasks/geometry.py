"""What the robot knows of its workspace: the table frame ws (docs/law.md, "Operational state") and
the configured task geometry (table, object, wipe path); never the simulator's object pose."""

from __future__ import annotations

import dataclasses

import numpy as np

from hicgen.robot import Workspace  # noqa: F401  (the table frame; re-exported for the tasks)


def zyx(R: np.ndarray) -> np.ndarray:
    """ZYX angles (psi, theta, phi) of R (3, 3) or (N, 3, 3) (docs/law.md, Euler ZYX)."""
    R = np.asarray(R, float)
    psi = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    theta = np.arctan2(-R[..., 2, 0], np.hypot(R[..., 0, 0], R[..., 1, 0]))
    phi = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    return np.stack([psi, theta, phi], axis=-1)


def Rz(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wrap(a):
    """Angle wrap to (-pi, pi] (docs/law.md)."""
    return np.arctan2(np.sin(a), np.cos(a))


@dataclasses.dataclass(frozen=True)
class TaskGeometry:
    """Configured task geometry in ws (m, rad); the defaults are the twin scene's (SceneParams)."""

    table_size_xy: tuple[float, float] = (0.6, 0.8)     # table top along x_ws, y_ws
    table_edge_x_ws: float = 0.15                        # the border the object is dragged over (+x)
    table_center_y_ws: float = 0.0
    object_xy_ws: tuple[float, float] = (0.0, 0.0)      # object centre as placed
    object_size: tuple[float, float, float] = (0.150, 0.100, 0.003)
    surface_layer: float = 0.0                           # compliant layer on the object top (the seed's foam)
    tool_yaw: float = 0.0                                # psi of E during the task (tool down: theta = phi = 0)
    wipe_radius: float = 0.05                            # wipe circle, from the object centre toward -y_ws

    @property
    def object_top_z(self) -> float:
        """Height of the expected contact surface on the object (ws z)."""
        return self.object_size[2] + self.surface_layer

    def attitude(self) -> np.ndarray:
        return np.array([self.tool_yaw, 0.0, 0.0])

    def on_table(self, ws_xy, margin: float = 0.0) -> np.ndarray:
        """Whether ws points (N, 2) lie over the table top, inflated by margin."""
        xy = np.atleast_2d(ws_xy)
        x0 = self.table_edge_x_ws - self.table_size_xy[0]
        return ((xy[:, 0] >= x0 - margin) & (xy[:, 0] <= self.table_edge_x_ws + margin)
                & (np.abs(xy[:, 1] - self.table_center_y_ws) <= self.table_size_xy[1] / 2 + margin))


def geometry_of_scene(scene, **changes) -> TaskGeometry:
    """The task geometry a correct configuration of this scene states (the robot's knowledge)."""
    return dataclasses.replace(TaskGeometry(table_size_xy=tuple(scene.table_size[:2]),
                                            table_edge_x_ws=scene.table_edge_x_ws,
                                            table_center_y_ws=scene.table_center_y_ws,
                                            object_xy_ws=tuple(scene.object_xy_ws),
                                            object_size=tuple(scene.object_size),
                                            surface_layer=scene.foam_thickness), **changes)
