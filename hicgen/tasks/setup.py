"""What a run needs about the robot, built once per process and passed down: the config, the
controller, the Pinocchio model (parsed once: IK and calibration never re-parse the URDF), the
workspace frame, the configured task geometry, the IK solver and s_g(q)."""

from __future__ import annotations

import dataclasses

import pinocchio as pin

from hicgen.config import RobotConfig
from hicgen.controller import Controller
from hicgen.robot import Robot
from hicgen.tasks.ft_calibration import SensorGravity
from hicgen.tasks.geometry import TaskGeometry, Workspace
from hicgen.ik import IKSolver


@dataclasses.dataclass
class Setup:
    cfg: RobotConfig
    ctrl: Controller
    model: pin.Model
    ws: Workspace
    geometry: TaskGeometry
    ik: IKSolver
    s_g: SensorGravity
    params: dict  # the runtime parameters of the config as it is now ([controller] is read at run time)

    @classmethod
    def build(cls, cfg: RobotConfig, ctrl: Controller, geometry: TaskGeometry | None = None) -> "Setup":
        model, ws = Robot.of(cfg).model, Workspace.from_config(cfg)
        try:
            params = ctrl.config_params()
        except FileNotFoundError:  # a generated folder without its config: the values recorded at generation
            params = ctrl.default_params()
        return cls(cfg, ctrl, model, ws, geometry or cfg.task.geometry, IKSolver(model, cfg.frames.end_effector, ws),
                   SensorGravity(model, cfg.frames.sensor), params)

    def with_geometry(self, geometry: TaskGeometry) -> "Setup":
        return dataclasses.replace(self, geometry=geometry)

    @property
    def chain_frames(self) -> tuple[str, ...]:
        """Frames past the last joint the clearance checks follow (the hand: S and E)."""
        return (self.cfg.frames.sensor, self.cfg.frames.end_effector)
