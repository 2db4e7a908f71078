"""The numeric Pinocchio model of a configured robot, checked against its config once."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hicgen.config import ConfigError, RobotConfig


def load_model(cfg: RobotConfig) -> pin.Model:
    """Build the fixed-base Pinocchio model from cfg.urdf; errors name the file, field or frame."""
    try:
        model = pin.buildModelFromUrdf(str(cfg.urdf))
    except Exception as exc:  # pinocchio raises ValueError/RuntimeError depending on the failure
        raise ConfigError(f"{cfg.urdf}: not a valid URDF: {exc}") from None
    if model.nq != model.nv or model.nv == 0:
        raise ConfigError(f"{cfg.urdf}: hicgen needs a serial chain of 1-DoF joints (nq == nv > 0)")
    root = model.frames[1].name if len(model.frames) > 1 else ""
    if cfg.frames.base != root:
        raise ConfigError(
            f"{cfg.path}: field 'frames.base' is {cfg.frames.base!r}, but the root link of {cfg.urdf.name} is {root!r}"
        )
    for field in ("sensor", "end_effector", "null_space_position", "null_space_attitude"):
        name = getattr(cfg.frames, field)
        if not model.existFrame(name):
            raise ConfigError(f"{cfg.path}: field 'frames.{field}': frame {name!r} not found in {cfg.urdf.name}")
    if len(cfg.torque_limits) != model.nv:
        raise ConfigError(
            f"{cfg.path}: field 'robot.torque_limits' has {len(cfg.torque_limits)} entries, the model has {model.nv} joints"
        )
    return model


def b_R_ws(cfg: RobotConfig) -> np.ndarray:
    """Rotation of the table frame ws in the base, URDF rpy convention Rz(yaw) Ry(pitch) Rx(roll)."""
    return pin.rpy.rpyToMatrix(np.array(cfg.frames.b_rpy_ws))
