"""Stand-in for the code not yet moved onto hicgen.robot.Robot (removed when the sim/tasks rewrite lands)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hicgen.config import RobotConfig
from hicgen.robot import Robot, rpy_to_R


_ROBOTS: dict[int, tuple[RobotConfig, Robot]] = {}


def robot_of(cfg: RobotConfig) -> Robot:
    if id(cfg) not in _ROBOTS:
        _ROBOTS[id(cfg)] = (cfg, Robot(cfg))
    return _ROBOTS[id(cfg)][1]


def load_model(cfg: RobotConfig) -> pin.Model:
    return robot_of(cfg).model


def load_arm_model(cfg: RobotConfig) -> pin.Model:
    return robot_of(cfg).arm_model


def b_R_ws(cfg: RobotConfig) -> np.ndarray:
    return rpy_to_R(cfg.frames.ws.rpy)


def arm_urdf(cfg: RobotConfig) -> str:
    return robot_of(cfg).arm_urdf_text


def payload_links(cfg: RobotConfig) -> list[str]:
    return robot_of(cfg).payload_links
