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


# Runtime parameters of the generated controller: (name, size, lower bound, strict, doc).
# size "n" = number of joints. Defaults come from the config's [controller] table.
CONTROLLER_FIELDS = (
    ("dt", 1, 0.0, True, "control period (s)"),
    ("velocity_alpha", 1, 0.0, True, "exponential smoothing factor of the velocity estimate, in (0, 1]"),
    ("K", 6, 0.0, False, "impedance stiffness x, y, z, psi, theta, phi"),
    ("D", 6, 0.0, False, "impedance damping"),
    ("c", 3, 0.0, False, "inverse apparent mass on the measured force (x, y, z)"),
    ("K_f", 3, 0.0, False, "direct force gain (x, y, z)"),
    ("B_f", 3, 0.0, False, "force-loop velocity damping (x, y, z)"),
    ("null_gains", 5, None, False, "k_z, k_att, k_d, z_offset, phi_L5_des of the null-space task"),
    ("approach_K_p", "n", 0.0, False, "approach joint stiffness"),
    ("approach_K_d", "n", 0.0, False, "approach joint damping"),
    ("ft_cutoff_hz", 1, None, False, "first-order low-pass of the F/T reading (Hz), <= 0 disables"),
    ("tau_rate_max", 1, None, False, "torque rate limit (Nm/s), <= 0 disables"),
    ("cos_min", 1, 0.0, True, "Euler guard: cos(theta) of E under this is a fault"),
    ("pivot_min", 1, 0.0, True, "LDL pivot bound of J_S B^-1 J_S^T for the damped fallback"),
    ("mu_fallback", 1, 0.0, True, "damping added to J_S B^-1 J_S^T in the fallback"),
    ("s_rate", 1, 0.0, True, "max rate of the selection s (1/s)"),
    ("safe_damping", 1, 0.0, False, "joint braking gain on a fault (1/s)"),
)


@dataclasses.dataclass(frozen=True)
class RobotConfig:
    path: Path
    name: str
    urdf: Path
    euler: str
    gravity_compensated_by_robot: bool
    torque_limits: tuple[float, ...]
    frames: Frames
    controller: dict[str, tuple[float, ...]]
    q_home: tuple[float, ...]  # joint posture near which the task's IK solutions are chosen

    @property
    def n(self) -> int:
        return len(self.torque_limits)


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

    controller = _controller(_section(data, "controller", path), len(torque_limits), path)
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
        controller=controller,
        q_home=_q_home(robot, len(torque_limits), path),
    )


def _q_home(robot: dict, n: int, path: Path) -> tuple[float, ...]:
    if "q_home" not in robot:
        return (0.0,) * n
    return _vector(robot, "q_home", n, "robot.", path)


def _controller(table: dict, n: int, path: Path) -> dict[str, tuple[float, ...]]:
    out = {}
    for name, size, lower, strict, doc in CONTROLLER_FIELDS:
        size = n if size == "n" else size
        value = (float(_get(table, name, float, "controller.", path)),) if size == 1 else \
            _vector(table, name, size, "controller.", path)
        if lower is not None and any(v < lower or (strict and v == lower) for v in value):
            bound = f"> {lower}" if strict else f">= {lower}"
            raise ConfigError(f"{path}: field 'controller.{name}' ({doc}) must be {bound}, got {value}")
        out[name] = value
    if out["velocity_alpha"][0] > 1.0:
        raise ConfigError(f"{path}: field 'controller.velocity_alpha' must be in (0, 1], got {out['velocity_alpha'][0]}")
    unknown = sorted(set(table) - {f[0] for f in CONTROLLER_FIELDS})
    if unknown:
        raise ConfigError(f"{path}: unknown field(s) in [controller]: {', '.join(unknown)}")
    return out
