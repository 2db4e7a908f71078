"""Typed robot configuration, validated once at the boundary (errors name the file and the field).

A robot is one TOML file plus the URDF it names. Every frame, limit, switch and gain the pipeline
needs is read here; nothing in hicgen is specific to one robot. Tables and their fields:

  [robot]          name, urdf, euler, gravity_compensated_by_robot, torque_limits, q_home
  [robot.mount]    position, rpy: the base's pose in the world (floor, wall or ceiling mount)
  [import]         vendor-URDF import: joints to lock, limits of continuous joints (hicgen.urdf_import)
  [sensor]         an F/T sensor added on a flange link (hicgen.urdf_import)
  [tool]           the tool past the sensor and the contact frame E (hicgen.urdf_import)
  [frames]         base, sensor, end_effector; [frames.ws] position, rpy: the table frame in the base
  [null_space]     task = "posture" (default) or "elbow" (position_frame, attitude_frame)
  [controller]     runtime parameters (hicgen.runtime_spec.PARAMS: units and ranges)
  [task]           the experiments' geometry and parameters (hicgen.tasks.params: geometry, contact,
                   calibration, gates, drag, wipe)

Unknown tables and keys are errors. Checks that need the model (vector lengths against the number of
joints, frame names, bounds taken from the URDF's limits) are made by hicgen.robot.Robot, with the
same file-and-field messages. Imports only the leaf modules runtime_spec, urdf_import and tasks.params.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
import tomllib
from pathlib import Path

from hicgen import runtime_spec, urdf_import
from hicgen.tasks import params as task_params


class ConfigError(ValueError):
    """A config or model file is malformed; the message names the file and the field."""


# C keywords and names the generated code uses itself: a robot name is a C identifier prefix.
_C_RESERVED = {
    "auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum", "extern",
    "float", "for", "goto", "if", "inline", "int", "long", "register", "restrict", "return", "short", "signed",
    "sizeof", "static", "struct", "switch", "typedef", "union", "unsigned", "void", "volatile", "while",
    "hicgen", "casadi", "main",
}
_NAME = re.compile(r"^[a-z][a-z0-9_]{0,31}$")

NULL_TASKS = ("posture", "elbow")


@dataclasses.dataclass(frozen=True)
class Pose:
    position: tuple[float, float, float]
    rpy: tuple[float, float, float]  # URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)


@dataclasses.dataclass(frozen=True)
class Frames:
    base: str
    sensor: str
    end_effector: str
    ws: Pose                                  # the table frame in the base

    # read by the old flat names
    @property
    def b_p_ws(self) -> tuple[float, float, float]:
        return self.ws.position

    @property
    def b_rpy_ws(self) -> tuple[float, float, float]:
        return self.ws.rpy


@dataclasses.dataclass(frozen=True)
class NullSpace:
    task: str                                 # "posture" or "elbow"
    position_frame: str | None = None         # elbow: its origin's altitude is held above E
    attitude_frame: str | None = None         # elbow: its third ZYX angle is held

    def frames(self) -> tuple[str, ...]:
        return tuple(f for f in (self.position_frame, self.attitude_frame) if f)


@dataclasses.dataclass(frozen=True)
class RobotConfig:
    path: Path
    name: str
    urdf: Path
    urdf_provenance: dict                     # {"file": ...} or {"package": ..., "version": ..., "path": ...}
    euler: str
    gravity_compensated_by_robot: bool
    torque_limits: tuple[float, ...] | None   # None: the URDF's effort limits
    q_home: tuple[float, ...] | None          # None: the middle of the joint ranges
    mount: Pose
    import_spec: urdf_import.ImportSpec
    sensor_spec: urdf_import.SensorSpec | None
    tool_spec: urdf_import.ToolSpec | None
    frames: Frames
    null_space: NullSpace
    controller: dict[str, tuple[float, ...]]  # the [controller] values given (validated against the spec)
    task: task_params.TaskConfig              # [task]: the experiments' geometry and parameters

    def exported_frames(self) -> tuple[str, ...]:
        """Frames whose pose, Jacobian and drift the exporter writes (no duplicates)."""
        names = (self.frames.sensor, self.frames.end_effector, *self.null_space.frames())
        return tuple(dict.fromkeys(names))

    def compile_time(self) -> dict:
        """The inputs that shape the symbolic graph (changing them needs `make generate`), as JSON data."""
        return json.loads(json.dumps(dict(
            name=self.name, urdf=dict(self.urdf_provenance), euler=self.euler,
            gravity_compensated_by_robot=self.gravity_compensated_by_robot,
            torque_limits=None if self.torque_limits is None else list(self.torque_limits),
            mount=dataclasses.asdict(self.mount),
            import_spec=_plain(self.import_spec), sensor=_plain(self.sensor_spec), tool=_plain(self.tool_spec),
            frames=dict(base=self.frames.base, sensor=self.frames.sensor, end_effector=self.frames.end_effector,
                        ws=dataclasses.asdict(self.frames.ws)),
            null_space=dataclasses.asdict(self.null_space),
        )))

    def compile_time_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.compile_time(), sort_keys=True).encode()).hexdigest()


def _plain(x):
    if x is None:
        return None
    if dataclasses.is_dataclass(x):
        return {f.name: _plain(getattr(x, f.name)) for f in dataclasses.fields(x)}
    if isinstance(x, (tuple, list)):
        return [_plain(v) for v in x]
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in sorted(x.items())}
    return x


# ------------------------------------------------------------------------------------------ fields
class _Table:
    """One TOML table being read: typed getters that name the file and dotted field on error, and a
    check that every key was consumed."""

    def __init__(self, data, where: str, path: Path):
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: [{where}] must be a table, got {type(data).__name__}")
        self.data, self.where, self.path, self.used = data, where, path, set()

    def field(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def err(self, key: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.path}: field '{self.field(key)}' {msg}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default=...):
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                raise ConfigError(f"{self.path}: missing field '{self.field(key)}'")
            return default
        return self.data[key]

    def str(self, key: str, default=...) -> str:
        v = self.raw(key, default)
        if v is not default and not isinstance(v, str):
            raise self.err(key, f"must be a string, got {type(v).__name__} {v!r}")
        return v

    def bool(self, key: str, default=...) -> bool:
        v = self.raw(key, default)
        if v is not default and not isinstance(v, bool):
            raise self.err(key, f"must be true or false, got {type(v).__name__} {v!r}")
        return v

    def number(self, key: str, default=...) -> float:
        v = self.raw(key, default)
        if v is default:
            return v
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.err(key, f"must be a finite number, got {v!r}")
        return float(v)

    def vector(self, key: str, n: int | None = None, default=...) -> tuple[float, ...]:
        v = self.raw(key, default)
        if v is default:
            return v
        if not isinstance(v, list):
            raise self.err(key, f"must be a list of numbers, got {type(v).__name__} {v!r}")
        if n is not None and len(v) != n:
            raise self.err(key, f"must have {n} numbers, got {len(v)}")
        for i, x in enumerate(v):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise ConfigError(f"{self.path}: field '{self.field(key)}[{i}]' must be a finite number, got {x!r}")
        return tuple(float(x) for x in v)

    def table(self, key: str, required: bool = True) -> "_Table | None":
        self.used.add(key)
        if key not in self.data:
            if required:
                raise ConfigError(f"{self.path}: missing table [{self.field(key)}]")
            return None
        return _Table(self.data[key], self.field(key), self.path)

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            where = f"[{self.where}]" if self.where else "the top level"
            raise ConfigError(f"{self.path}: unknown field(s) in {where}: {', '.join(unknown)}")


def _pose(t: _Table | None) -> Pose:
    if t is None:
        return Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    pose = Pose(t.vector("position", 3, default=(0.0, 0.0, 0.0)), t.vector("rpy", 3, default=(0.0, 0.0, 0.0)))
    t.done()
    return pose


# ------------------------------------------------------------------------------------------ loading
def load_robot_config(path: str | Path) -> RobotConfig:
    """Read and validate a robot TOML file. Raises ConfigError naming the file and field."""
    path = Path(path).resolve()
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: robot config file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None

    top = _Table(data, "", path)
    unknown = sorted(set(data) - {"robot", "import", "sensor", "tool", "frames", "null_space", "controller", "task"})
    if unknown:  # first: a misspelt table must not show up as a consequence elsewhere
        raise ConfigError(f"{path}: unknown field(s) in the top level: {', '.join(unknown)}")
    robot = top.table("robot")
    name = robot.str("name")
    if not _NAME.match(name) or name in _C_RESERVED:
        raise robot.err("name", f"must be a lower-case C identifier of at most 32 characters (letters, digits, "
                                f"'_', starting with a letter) and not a C keyword, got {name!r}")
    try:
        urdf, provenance = urdf_import.resolve_urdf(robot.raw("urdf"), path)
    except urdf_import.URDFImportError as exc:
        raise ConfigError(f"{path}: field 'robot.urdf': {exc}") from None
    if not urdf.is_file():
        raise robot.err("urdf", f"names {urdf}, which does not exist")
    euler = robot.str("euler", "ZYX")
    if euler != "ZYX":
        raise robot.err("euler", f"must be \"ZYX\" (the only supported convention), got {euler!r}")
    gravity = robot.bool("gravity_compensated_by_robot")
    torque_limits = robot.vector("torque_limits", default=None)
    if torque_limits is not None and (not torque_limits or any(t <= 0.0 for t in torque_limits)):
        raise robot.err("torque_limits", "must be a non-empty list of positive numbers (Nm)")
    q_home = robot.vector("q_home", default=None)
    mount = _pose(robot.table("mount", required=False))
    robot.done()

    try:
        import_spec, sensor_spec, tool_spec = urdf_import.parse_import_tables(data, path)
    except urdf_import.URDFImportError as exc:
        raise ConfigError(str(exc)) from None
    for key in ("import", "sensor", "tool"):
        top.used.add(key)

    frames_t = top.table("frames")
    frame_names = {k: frames_t.str(k) for k in ("base", "sensor", "end_effector")}
    ws_t = frames_t.table("ws")
    ws = Pose(ws_t.vector("position", 3), ws_t.vector("rpy", 3))
    ws_t.done()
    frames_t.done()

    null_space = _null_space(top.table("null_space", required=False))
    controller = _controller(top.table("controller", required=False) or _Table({}, "controller", path),
                             null_space.task)
    try:
        task = task_params.task_config(top.raw("task", {}), path)
    except task_params.TaskConfigError as exc:
        raise ConfigError(str(exc)) from None
    top.done()
    return RobotConfig(
        path=path, name=name, urdf=urdf, urdf_provenance=provenance, euler=euler,
        gravity_compensated_by_robot=gravity, torque_limits=torque_limits, q_home=q_home, mount=mount,
        import_spec=import_spec, sensor_spec=sensor_spec, tool_spec=tool_spec,
        frames=Frames(**frame_names, ws=ws), null_space=null_space, controller=controller, task=task)


def _null_space(t: _Table | None) -> NullSpace:
    if t is None:
        return NullSpace("posture")
    task = t.str("task", "posture")
    if task not in NULL_TASKS:
        raise t.err("task", f"must be one of {', '.join(map(repr, NULL_TASKS))}, got {task!r}")
    if task == "elbow":
        out = NullSpace(task, t.str("position_frame"), t.str("attitude_frame"))
    else:
        out = NullSpace(task)
    t.done()
    return out


def _controller(t: _Table, null_task: str) -> dict[str, tuple[float, ...]]:
    """[controller]: every 'controller' parameter of the spec (for this null-space task), optional
    overrides of the 'robot' ones; each value range-checked where the bound is a number (bounds taken
    from the model are checked by hicgen.robot)."""
    out = {}
    specs = runtime_spec.params_for(null_task)
    allowed = {p.name for p in specs if p.origin != "calibration"}
    other_task = {p.name: p.null_task for p in runtime_spec.PARAMS if p.null_task and p.null_task != null_task}
    for key in t.data:
        if key in other_task:
            raise t.err(key, f"belongs to the null-space task {other_task[key]!r}, but [null_space] task is "
                             f"{null_task!r}")
        if key not in allowed and not any(p.name == key for p in runtime_spec.PARAMS):
            continue  # reported by done() as unknown
        if key not in allowed:
            raise t.err(key, "is set at run time (calibration), not in the config")
    for p in specs:
        if p.origin == "calibration":
            continue
        if p.origin == "robot" and not t.has(p.name):
            continue
        if not t.has(p.name) and p.default is not None:  # the spec's default (docs/runtime.md)
            out[p.name] = p.default if isinstance(p.default, tuple) else (float(p.default),)
            t.used.add(p.name)
            continue
        value = t.vector(p.name) if isinstance(t.data.get(p.name), list) else (t.number(p.name),)
        if p.size != "n" and len(value) != p.size:
            raise t.err(p.name, f"({p.doc}, {p.unit}) must have {p.size} number{'s' if p.size > 1 else ''}, "
                                f"got {len(value)}")
        check_bounds(p, value, lambda msg, p=p: t.err(p.name, msg))
        out[p.name] = value
    t.done()
    for c in runtime_spec.CONSTRAINTS:
        names = {c.param, *re.findall(r"p->(\w+)", c.c_expr)}
        if names <= set(out):
            import numpy as np

            if not c.check({k: np.asarray(v) for k, v in out.items()}):
                raise t.err(c.param, f"violates a constraint: {c.doc}")
    return out


def check_bounds(p: runtime_spec.Param, value, error, resolve=None) -> None:
    """Raise error(msg) when an element of `value` is outside p's bounds; `resolve(name)` gives the
    per-joint vector of a model bound (None: such bounds are skipped)."""
    for i, v in enumerate(value):
        lo, hi = (_bound(b, i, resolve) for b in (p.lower, p.upper))
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            where = f"[{i}]" if len(value) > 1 else ""
            raise error(f"({p.doc}) element{where} = {v!r} is outside [{_fmt(lo)}, {_fmt(hi)}] {p.unit}")


def _bound(b, i, resolve):
    if isinstance(b, tuple):
        b = b[i]
    if isinstance(b, str):
        return None if resolve is None else float(resolve(b)[i])
    return float(b)


def _fmt(x) -> str:
    return "?" if x is None else f"{x:g}"
