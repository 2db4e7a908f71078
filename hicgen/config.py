"""Typed robot configuration, validated once at the boundary (errors name the file and the field).

A robot is one TOML file plus the URDF it names. Nothing in hicgen is specific to one robot: every
frame, limit and switch the pipeline needs is read here.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path


class ConfigError(ValueError):
    """A config or model file is malformed; the message names the file and the field."""


@dataclasses.dataclass(frozen=True)
class Frames:
    base: str
    sensor: str
    end_effector: str
    null_space_position: str
    null_space_attitude: str
    b_p_ws: tuple[float, float, float]
    b_rpy_ws: tuple[float, float, float]

    def exported(self) -> tuple[str, ...]:
        """The model frames whose pose, Jacobian and drift the exporter writes (no duplicates)."""
        names = (self.sensor, self.end_effector, self.null_space_position, self.null_space_attitude)
        return tuple(dict.fromkeys(names))


@dataclasses.dataclass(frozen=True)
class RobotConfig:
    path: Path
    name: str
    urdf: Path
    euler: str
    gravity_compensated_by_robot: bool
    torque_limits: tuple[float, ...]
    frames: Frames


def _get(table: dict, key: str, kind, where: str, path: Path):
    if key not in table:
        raise ConfigError(f"{path}: missing field '{where}{key}'")
    value = table[key]
    if kind is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, kind) or (kind is float and isinstance(value, bool)):
        raise ConfigError(
            f"{path}: field '{where}{key}' must be {kind.__name__}, got {type(value).__name__} {value!r}"
        )
    return value


def _vector(table: dict, key: str, n: int | None, where: str, path: Path) -> tuple[float, ...]:
    raw = _get(table, key, list, where, path)
    if n is not None and len(raw) != n:
        raise ConfigError(f"{path}: field '{where}{key}' must have {n} numbers, got {len(raw)}")
    out = []
    for i, v in enumerate(raw):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"{path}: field '{where}{key}[{i}]' must be a finite number, got {v!r}")
        out.append(float(v))
    return tuple(out)


def _section(data: dict, key: str, path: Path, where: str = "") -> dict:
    section = data.get(key)
    if not isinstance(section, dict):
        raise ConfigError(f"{path}: missing table [{where}{key}]")
    return section


def load_robot_config(path: str | Path) -> RobotConfig:
    """Read and validate a robot TOML file. Raises ConfigError naming the file and field."""
    path = Path(path).resolve()
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: robot config file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None

    robot = _section(data, "robot", path)
    frames = _section(data, "frames", path)
    ws = _section(frames, "ws", path, "frames.")

    urdf = (path.parent / _get(robot, "urdf", str, "robot.", path)).resolve()
    if not urdf.is_file():
        raise ConfigError(f"{path}: field 'robot.urdf' names {urdf}, which does not exist")
    euler = _get(robot, "euler", str, "robot.", path)
    if euler != "ZYX":
        raise ConfigError(f"{path}: field 'robot.euler' must be \"ZYX\" (the only supported convention), got {euler!r}")
    torque_limits = _vector(robot, "torque_limits", None, "robot.", path)
    if not torque_limits or any(t <= 0.0 for t in torque_limits):
        raise ConfigError(f"{path}: field 'robot.torque_limits' must be a non-empty list of positive numbers")

    names = {}
    for key in ("base", "sensor", "end_effector", "null_space_position", "null_space_attitude"):
        names[key] = _get(frames, key, str, "frames.", path)
    return RobotConfig(
        path=path,
        name=_get(robot, "name", str, "robot.", path),
        urdf=urdf,
        euler=euler,
        gravity_compensated_by_robot=_get(robot, "gravity_compensated_by_robot", bool, "robot.", path),
        torque_limits=torque_limits,
        frames=Frames(
            **names,
            b_p_ws=_vector(ws, "position", 3, "frames.ws.", path),
            b_rpy_ws=_vector(ws, "rpy", 3, "frames.ws.", path),
        ),
    )
