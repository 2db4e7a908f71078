"""Task parameters: every duration (s), force (N), distance (m) and angle (rad) a task uses, named,
with its unit. These are the fields the config's [task] table will carry (the lead wires it)."""

from __future__ import annotations

import dataclasses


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
    retare_time: float = 0.2         # s, averaging window of the F/T re-tare in the air
    retare_torque: bool = False      # also re-tare the torque bias (a light wrist turns its noise into attitude error)
    descend_time: float = 1.0        # s, quintic descent to the pre-touch height
    touch_clearance: float = 0.015   # m, pre-touch height above the expected surface (> its uncertainty)
    touch_speed: float = 0.01        # m/s, guarded descent speed
    touch_overtravel: float = 0.02   # m, the guarded descent's target below the expected surface
    touch_force: float = 1.0         # N, measured normal force that ends the guarded descent
    press_time: float = 1.0          # s, force ramp from the contact force to F_des (>= 1 / s_rate)
    press_settle: float = 0.5        # s, at F_des before the steady hold
    hold_time: float = 1.0           # s, steady press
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
