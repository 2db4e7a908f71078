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


def payload_links(cfg: RobotConfig) -> list[str]:
    """The links past the sensor frame S: the S link and its descendants (the hand, in HIC terms
    part of the environment, sensed by the F/T sensor)."""
    root = _urdf_tree(cfg)
    children: dict[str, list[str]] = {}
    for joint in root.iter("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint.find("child").get("link"))
    out, stack = [], [cfg.frames.sensor]
    while stack:
        link = stack.pop()
        out.append(link)
        stack += children.get(link, [])
    return out


def arm_urdf(cfg: RobotConfig) -> str:
    """The URDF with the inertias past S removed: the arm up to the sensor, whose dynamics the law
    inverts (the payload's weight and inertia reach the arm through the measured wrench)."""
    import xml.etree.ElementTree as ET

    root = _urdf_tree(cfg)
    payload = set(payload_links(cfg))
    for link in root.iter("link"):
        if link.get("name") in payload:
            for inertial in link.findall("inertial"):
                link.remove(inertial)
    return ET.tostring(root, encoding="unicode")


def load_arm_model(cfg: RobotConfig) -> pin.Model:
    """Pinocchio model of arm_urdf(cfg) (same joints and frames, no mass past S)."""
    return pin.buildModelFromXML(arm_urdf(cfg))


def _urdf_tree(cfg: RobotConfig):
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(cfg.urdf).getroot()
    except ET.ParseError as exc:
        raise ConfigError(f"{cfg.urdf}: not a valid URDF: {exc}") from None
    if cfg.frames.sensor not in {link.get("name") for link in root.iter("link")}:
        raise ConfigError(f"{cfg.path}: field 'frames.sensor': the sensor frame must be a URDF link, "
                          f"{cfg.frames.sensor!r} is not one in {cfg.urdf.name}")
    return root
