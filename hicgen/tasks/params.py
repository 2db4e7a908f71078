"""Task parameters: every duration (s), force (N), distance (m) and angle (rad) a task uses, named,
with its unit, and the task geometry the robot is told about. The config's [task] table carries
them (sub-tables geometry, contact, calibration, gates, drag, wipe; `task_config` parses and checks
it, every error naming the file and the dotted field). A leaf module: imports nothing of hicgen."""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np


@dataclasses.dataclass(frozen=True)
class CalibrationParams:
    enabled: bool = True         # False: the caller sets theta_ft (e.g. the twin's true payload)
    poses: int = 8               # static poses of the payload least squares
    height: float = 0.25         # m, E above the table top at the first pose (over the object)
    move_time: float = 1.0       # s, shortest joint move between poses
    joint_speed: float = 1.0     # rad/s, mean joint speed bound: a longer move takes longer
    settle: float = 0.4          # s, after each move before averaging
    samples: int = 101           # readings averaged per pose (seed: 101)
    spread: float = 0.6          # rad, candidate poses = first pose + U(-spread, spread) per joint
    candidates: int = 200        # random candidates the greedy selection picks from
    clearance: float = 0.08      # m, every link point this far above the table (and its footprint)
    joint_margin: float = 0.05   # rad, inside the joint limits


@dataclasses.dataclass(frozen=True)
class GateLimits:
    calibration_mass_error_pct: float = 1.0
    calibration_com_error_mm: float = 2.0
    approach_position_error_mm: float = 1.0
    approach_attitude_error_rad: float = 0.01
    force_error_median_pct: float = 2.0      # of F_des, over the steady windows
    force_error_max_pct: float = 5.0
    damage_factor: float = 1.5               # peak true force <= damage_factor * the largest set force
    compliance_deviation_mm: float = 1.0     # |e_xy - c F_xy / K| while moving on the surface
    attitude_error_rad: float = 0.02
    link_clearance_m: float = 0.0            # null-space link above the table top (strict)


@dataclasses.dataclass(frozen=True)
class ContactTaskParams:
    """The phases every contact task shares: calibration, approach, re-tare, guarded touch, press,
    unload, lift, and the safe reactions."""

    F_des: float = 5.0               # N, normal force pressed on the surface
    hover: float = 0.03              # m, approach target above the expected surface
    approach_time: float = 3.0       # s
    approach_settle: float = 0.5     # s, joint-space hold after the approach trajectory
    hic_settle: float = 0.3          # s, HIC position hold after switching from the approach law
    retare_time: float = 1.5         # s, window of the F/T re-tare in the air (long enough to see a drift's slope)
    retare_torque: bool = False      # also re-tare the torque bias (a light wrist turns its noise into attitude error)
    descend_time: float = 1.0        # s, quintic descent to the pre-touch height
    touch_clearance: float = 0.015   # m, pre-touch height above the expected surface (> its uncertainty)
    touch_speed: float = 0.006       # m/s, guarded descent speed (stiff contact: the impact grows as v sqrt(k m))
    touch_overtravel: float = 0.02   # m, the guarded descent's target below the expected surface
    touch_force: float = 1.0         # N, measured normal force that ends the guarded descent ...
    touch_samples: int = 4           # ... as the mean of this many samples (F/T noise)
    press_time: float = 1.0          # s, force ramp from the contact force to F_des (>= 1 / s_rate)
    press_settle: float = 0.5        # s, at F_des before the steady hold
    hold_time: float = 1.0           # s, steady press
    drift_sigmas: float = 3.0        # a re-tare slope beyond this many standard errors is a drift, followed
    force_trim_rate: float = 6.0     # 1/s, integral trim of the normal force (hicgen.tasks.force_trim)
    force_trim_max: float = 0.8      # x F_des, largest trim
    ft_damping: float = 1.0          # fraction of the force loop's z damping taken from the F/T force rate (hicgen.tasks.ft_damping)
    ft_damping_cutoff_hz: float = 20.0   # Hz, the force-rate filter
    k_e_nominal: float = 0.0         # N/m, the contact stiffness the configured K_f, B_f assume (when k_e is not identified; 0: none)
    q_noise_high: float = 5e-5       # rad, encoder noise (measured at the re-tare) above which, in contact, ...
    velocity_cutoff_contact_hz: float = 30.0  # Hz, ... the runtime's velocity observer runs at this cut-off
    force_reflex_factor: float = 1.25    # x the largest set force: the runtime's F_contact_max from the touch on
    contact_lost_fraction: float = 0.3   # measured force under this fraction of F_des ...
    contact_lost_time: float = 0.02      # s, ... for this long: contact lost
    unload_time: float = 0.5         # s, force ramp F_des -> N_light
    unload_settle: float = 0.1       # s
    N_light: float = 0.5             # N, light touch before leaving the surface
    lift: float = 0.05               # m
    lift_time: float = 1.0           # s, quintic, after the selection ramp to position control
    lift_settle: float = 0.5         # s
    retreat_height: float = 0.05     # m, safe reaction: straight up in position control
    retreat_time: float = 1.0        # s
    F_step: float | None = None      # N, optional force set-point step after the press hold, and back
    # Force-loop gain design at the touch (hicgen.tasks.gain_design; docs/gain_design.md): an identification
    # press measures k_e, then K_f, B_f (z) for design_zeta at the largest admissible w_n. Off: the
    # [controller] gains are used as they are.
    gain_design: bool = False
    design_zeta: float = 0.7          # target damping ratio of the force loop
    design_omega_max: float = 100.0   # rad/s, cap on w_n
    design_omega_dt: float = 0.15     # w_n dt bound (rad per control sample: the loop's sample delay)
    design_transmission: float = 1.5  # K_f Lambda_n bound (the per-sample force correction on a stiff contact; unstable at 2)
    design_payload_loop: float = 0.8  # K_f m_payload at or above this: low-pass the F/T reading ...
    design_ft_cutoff_hz: float = 30.0  # Hz, ... at this cut-off
    identify_hold: float = 0.3        # s, each static hold of the identification press (averaged over its 2nd half)
    identify_force: float = 1.5       # N, the first static level of the identification press
    identify_rise: float = 1.5        # N, force between its two levels
    identify_speed: float = 0.002     # m/s, reference speed of the press to each level (position control)
    design_max_rel_se: float = 0.2    # k_e unresolved above this relative standard error: configured K_f, B_f kept
    step_time: float = 1.5           # s, each half of the step
    calibration: CalibrationParams = CalibrationParams()
    gates: GateLimits = GateLimits()


@dataclasses.dataclass(frozen=True)
class DragToEdgeParams(ContactTaskParams):
    overhang: float = 0.05       # m, the object must stick out of the table edge this far
    drag_time: float = 5.0       # s, quintic drag along +x_ws
    drag_settle: float = 1.0     # s, pressing at the end of the drag
    drag_margin: float = 0.005   # m, extra drag distance for slip under the pad


@dataclasses.dataclass(frozen=True)
class WipeParams(ContactTaskParams):
    path: str = "circle"         # "circle" (TaskGeometry.wipe_radius) or "line" (out and back)
    wipe_time: float = 6.0       # s, per circle turn or per line stroke
    wipe_turns: float = 1.0      # circle turns
    line_length: float = 0.10    # m, line stroke along -y_ws
    wipe_settle: float = 0.5     # s, pressing at the end of the path


@dataclasses.dataclass(frozen=True)
class TaskGeometry:
    """Configured task geometry in ws (m, rad): [task.geometry]; the twin builds this scene (the true plant may
    differ by SceneParams' true-plant fields). Defaults: the LWR4+ demo's."""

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


class TaskConfigError(ValueError):
    """A [task] table is malformed; the message names the file and the dotted field."""


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    """The parsed [task] table: the geometry and the parameters of the two contact tasks."""

    geometry: TaskGeometry = TaskGeometry()
    drag: DragToEdgeParams = DragToEdgeParams()
    wipe: WipeParams = WipeParams()


_SHARED = {f.name for f in dataclasses.fields(ContactTaskParams)} - {"calibration", "gates"}


def task_config(table: dict, path) -> TaskConfig:
    """[task] -> TaskConfig: [task.geometry], [task.contact] (shared by both tasks), [task.calibration],
    [task.gates], [task.drag], [task.wipe] (the task's own fields). Unknown tables or keys are errors."""
    _known(table, {"geometry", "contact", "calibration", "gates", "drag", "wipe"}, "task", path)
    geometry = _build(TaskGeometry, table.get("geometry", {}), "task.geometry", path)
    calibration = _build(CalibrationParams, table.get("calibration", {}), "task.calibration", path)
    gates = _build(GateLimits, table.get("gates", {}), "task.gates", path)
    contact = _fields(table.get("contact", {}), _SHARED, "task.contact", path)
    shared = dict(_convert(ContactTaskParams, contact, "task.contact", path), calibration=calibration, gates=gates)
    out = {}
    for key, cls in (("drag", DragToEdgeParams), ("wipe", WipeParams)):
        own = {f.name for f in dataclasses.fields(cls)} - _SHARED - {"calibration", "gates"}
        values = _convert(cls, _fields(table.get(key, {}), own, f"task.{key}", path), f"task.{key}", path)
        try:
            out[key] = cls(**shared, **values)
        except (TypeError, ValueError) as exc:
            raise TaskConfigError(f"{path}: [task.{key}]: {exc}") from None
    return TaskConfig(geometry, out["drag"], out["wipe"])


def _known(table, keys, where, path) -> None:
    if not isinstance(table, dict):
        raise TaskConfigError(f"{path}: [{where}] must be a table, got {type(table).__name__}")
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise TaskConfigError(f"{path}: unknown field(s) in [{where}]: {', '.join(unknown)}")


def _fields(table, keys, where, path) -> dict:
    _known(table, keys, where, path)
    return dict(table)


def _build(cls, table, where, path):
    _known(table, {f.name for f in dataclasses.fields(cls)}, where, path)
    return cls(**_convert(cls, table, where, path))


def _convert(cls, values: dict, where: str, path) -> dict:
    """Each value checked against the dataclass field's annotation (float, int, bool, str, tuples, None)."""
    hints = typing.get_type_hints(cls)
    out = {}
    for key, v in values.items():
        out[key] = _value(hints[key], v, f"{where}.{key}", path)
    return out


def _value(hint, v, field, path):
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", typing.Union)) and type(None) in args:
        if v is None:
            return None
        return _value(next(a for a in args if a is not type(None)), v, field, path)
    if origin is tuple:
        n = None if (len(args) == 2 and args[1] is Ellipsis) else len(args)
        if not isinstance(v, list) or (n is not None and len(v) != n):
            raise TaskConfigError(f"{path}: field '{field}' must be a list of {n or 'some'} numbers, got {v!r}")
        return tuple(_value(args[0], x, f"{field}[{i}]", path) for i, x in enumerate(v))
    if hint is bool:
        if not isinstance(v, bool):
            raise TaskConfigError(f"{path}: field '{field}' must be true or false, got {v!r}")
        return v
    if hint is int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise TaskConfigError(f"{path}: field '{field}' must be an integer, got {v!r}")
        return v
    if hint is float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise TaskConfigError(f"{path}: field '{field}' must be a finite number, got {v!r}")
        return float(v)
    if hint is str:
        if not isinstance(v, str):
            raise TaskConfigError(f"{path}: field '{field}' must be a string, got {v!r}")
        return v
    raise TaskConfigError(f"{path}: field '{field}' has an unsupported type {hint}")
