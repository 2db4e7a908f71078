"""What the robot knows of its workspace: the table frame ws (docs/law.md, "Operational state") and
the configured task geometry (table, object, wipe path); never the simulator's object pose."""

from __future__ import annotations

import dataclasses

import numpy as np

from hicgen.robot import Workspace  # noqa: F401  (the table frame; re-exported for the tasks)
from hicgen.tasks.params import TaskGeometry  # noqa: F401  (the configured geometry: [task.geometry])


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


def geometry_of_scene(scene, **changes) -> TaskGeometry:
    """The task geometry a correct configuration of this scene states (the robot's knowledge)."""
    return dataclasses.replace(TaskGeometry(table_size_xy=tuple(scene.table_size[:2]),
                                            table_edge_x_ws=scene.table_edge_x_ws,
                                            table_center_y_ws=scene.table_center_y_ws,
                                            object_xy_ws=tuple(scene.object_xy_ws),
                                            object_size=tuple(scene.object_size),
                                            surface_layer=scene.foam_thickness), **changes)


def scene_of_geometry(geometry: TaskGeometry, base=None):
    """The twin scene a configured geometry describes (the true plant, before its true-plant fields)."""
    from hicgen.sim.twin import SceneParams

    base = base or SceneParams()
    return dataclasses.replace(base, table_size=(*geometry.table_size_xy, base.table_size[2]),
                               table_edge_x_ws=geometry.table_edge_x_ws, table_center_y_ws=geometry.table_center_y_ws,
                               object_xy_ws=tuple(geometry.object_xy_ws), object_size=tuple(geometry.object_size),
                               foam_thickness=geometry.surface_layer)
