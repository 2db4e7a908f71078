"""Reference blocks a Phase is built from: one time scaling (quintic), anchors, pose blocks (hold,
move along an axis at a time scaling or a bounded speed, move along a path), force blocks (normal
force hold and ramp) and selection; and the joint-space move of the approach law."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import numpy as np

# Layout of the HIC reference (the runtime's hic_ref struct): x_des, xd_des, xdd_des, F_des, s.
X, XD, XDD, F, S = slice(0, 6), slice(6, 12), slice(12, 18), slice(18, 21), slice(21, 24)
POSITION = (0.0, 0.0, 0.0)  # every translational axis position-controlled
FORCE_Z = (0.0, 0.0, 1.0)   # z_ws force-controlled


def quintic(t: float, T: float) -> tuple[float, float, float]:
    """s = 10 r^3 - 15 r^4 + 6 r^5, r = t / T clamped to [0, 1], with ds/dt and d2s/dt2 (seed: pose
    trajectories; the runtime's approach trajectory uses the same polynomial)."""
    r = min(max(t / T, 0.0), 1.0)
    return (r**3 * (10.0 - 15.0 * r + 6.0 * r * r), 30.0 * r * r * (1.0 - r) ** 2 / T,
            60.0 * r * (1.0 - 3.0 * r + 2.0 * r * r) / (T * T))


def value(v, ctx):
    """A block parameter: a number/array, or a function of the run context (values measured earlier)."""
    return v(ctx) if callable(v) else v


# --- anchors: the pose a block starts from -------------------------------------------------------
def from_ref(ctx) -> np.ndarray:
    """The last commanded reference pose (continuity); the measured pose with the task attitude if no
    HIC reference was commanded yet."""
    return ctx.ref[X].copy() if np.isfinite(ctx.ref[0]) else from_measured(ctx)


def measured_x(ctx) -> np.ndarray:
    """x of E by the controller's own forward kinematics (once per phase start) at the q its last step
    used (the sample it accepted, or its prediction for a rejected one: a glitched sample at a phase
    start must not move the anchor)."""
    return np.asarray(ctx.rt.ctrl.law.forward_kinematics(q=ctx.d.q.copy())["x"], float)


def from_measured(ctx) -> np.ndarray:
    """Measured position of E, the task's attitude."""
    return np.r_[measured_x(ctx)[:3], ctx.vars["attitude"]]


def from_ref_z_measured(ctx) -> np.ndarray:
    """The last reference, with z where E is now (leaving force control without a jump)."""
    x = from_ref(ctx)
    x[2] = measured_x(ctx)[2]
    return x


def from_ref_pressing(ctx) -> np.ndarray:
    """The last reference with z where the position law at rest yields the measured contact force
    N_contact: K_z (z_des - z) + c_z N = 0 (docs/law.md, outer loop), so switching z to force control
    from N_contact is bumpless."""
    x = from_ref(ctx)
    K, c = float(ctx.rt.params["K"][2]), float(ctx.rt.params["c"][2])
    x[2] = measured_x(ctx)[2] - c * ctx.vars["N_contact"] / K
    return x


# --- pose blocks ---------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Hold:
    anchor: Callable = from_ref

    def start(self, ctx):
        x0 = self.anchor(ctx)

        def tick(t, ref):
            ref[X] = x0
            ref[6:18] = 0.0
        return tick


@dataclasses.dataclass(frozen=True)
class AxisMove:
    """Move axis `axis` of x by `delta` (m or rad) in T seconds with the quintic time scaling,
    starting `delay` seconds into the phase."""

    axis: int
    delta: Any
    T: float
    anchor: Callable = from_ref
    delay: float = 0.0

    def start(self, ctx):
        x0, d, i = self.anchor(ctx), float(value(self.delta, ctx)), self.axis

        def tick(t, ref):
            s, sd, sdd = quintic(t - self.delay, self.T)
            ref[X] = x0
            ref[6:18] = 0.0
            ref[i] += d * s
            ref[6 + i], ref[12 + i] = d * sd, d * sdd
        return tick


@dataclasses.dataclass(frozen=True)
class SpeedMove:
    """Move axis `axis` by `delta` at constant speed `speed` (m/s), then hold (a guarded move)."""

    axis: int
    delta: Any
    speed: float

    anchor: Callable = from_ref

    def start(self, ctx):
        x0, d, i = self.anchor(ctx), float(value(self.delta, ctx)), self.axis
        T = abs(d) / self.speed
        v = np.sign(d) * self.speed

        def tick(t, ref):
            ref[X] = x0
            ref[6:18] = 0.0
            if t < T:
                ref[i] += v * t
                ref[6 + i] = v
            else:
                ref[i] += d
        return tick


@dataclasses.dataclass(frozen=True)
class Line:
    """Straight displacement `delta` (3, ws) from the start point; path(u), u in [0, 1]."""

    delta: tuple[float, float, float]

    def __call__(self, u):
        d = np.asarray(self.delta, float)
        return u * d, d, np.zeros(3)


@dataclasses.dataclass(frozen=True)
class Circle:
    """`turns` turns of a circle of `radius` in the ws x-y plane, starting at the start point, whose
    centre lies at angle start_angle + pi from it (counter-clockwise for turns > 0)."""

    radius: float
    start_angle: float
    turns: float = 1.0

    def __call__(self, u):
        r, a0, w = self.radius, self.start_angle, 2.0 * np.pi * self.turns
        a = a0 + w * u
        c, s = np.cos(a), np.sin(a)
        return (np.array([r * (c - np.cos(a0)), r * (s - np.sin(a0)), 0.0]),
                np.array([-r * w * s, r * w * c, 0.0]), np.array([-r * w * w * c, -r * w * w * s, 0.0]))


@dataclasses.dataclass(frozen=True)
class PathMove:
    """Follow path(u) (displacement from the anchor, ws) with u = quintic(t, T)."""

    path: Callable
    T: float
    anchor: Callable = from_ref

    def start(self, ctx):
        x0 = self.anchor(ctx)

        def tick(t, ref):
            s, sd, sdd = quintic(t, self.T)
            p, dp, ddp = self.path(s)
            ref[X] = x0
            ref[6:18] = 0.0
            ref[0:3] += p
            ref[6:9] = dp * sd
            ref[12:15] = ddp * sd * sd + dp * sdd
        return tick


# --- force blocks: normal force N (>= 0) the hand presses along -z_ws, F_des = (0, 0, -N) --------
@dataclasses.dataclass(frozen=True)
class Press:
    N: Any = 0.0

    def start(self, ctx):
        N = float(value(self.N, ctx))
        return lambda t: -N


@dataclasses.dataclass(frozen=True)
class PressRamp:
    """Normal force from N_from to N_to in T seconds (quintic), then N_to."""

    N_from: Any
    N_to: Any
    T: float

    def start(self, ctx):
        a, b = float(value(self.N_from, ctx)), float(value(self.N_to, ctx))
        return lambda t: -(a + (b - a) * quintic(t, self.T)[0])


# --- references ----------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Hic:
    """A HIC reference: a pose block, a normal-force block, and the selection s (runtime-ramped)."""

    pose: Any
    force: Any = Press(0.0)
    select: tuple[float, float, float] = POSITION
    mode = "hic"

    def start(self, ctx, m):
        pose, force = self.pose.start(ctx), self.force.start(ctx)
        s0, s1, s2 = np.asarray(self.select, float).tolist()

        def tick(t, m, ctx, ref):
            pose(t, ref)
            ref[18:24] = (0.0, 0.0, force(t), s0, s1, s2)  # F, S
        return tick


@dataclasses.dataclass(frozen=True)
class JointMove:
    """The approach law's quintic joint trajectory from the measured q to q_target in T seconds."""

    q_target: Any
    T: Any
    mode = "joint"

    def start(self, ctx, m):
        st = ctx.rt.approach_start(m.q, np.asarray(value(self.q_target, ctx), float), float(value(self.T, ctx)))
        if st:
            raise RuntimeError(f"approach_start refused: {ctx.rt.ctrl.decode_status(st)}")
        return None
