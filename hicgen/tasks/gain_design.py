"""Force-loop gains from the robot and the environment, designed at the touch (issue 9, "Gains that
follow robot and environment"; docs/gain_design.md). One rule for every robot:

Identification (a short press in position control after the guarded touch): the contact stiffness
k_e is the force difference over the height difference of two static levels' means (F = a - k_e z,
quasi-static; unresolved under noise: then the configured gains stay); the payload mass m is the calibrated theta_ft[0]; Lambda_n is the
hand's apparent mass along the surface normal, Lambda_v = (J_v B^-1 J_v^T)^-1 of the whole robot at
the measured q (ws axes, rotation free), Lambda_n = n^T Lambda_v n.

Model (docs/law.md, outer loop): on the force axis a_z = K_f (F_des - F) - B_f z', and the reading F
holds the contact force k_e (z - z_c) plus the payload's inertial force m z'' (one sample late), so

    (1 + K_f m) z'' + B_f z' + K_f k_e z = K_f F_des:
    w_n^2 = K_f k_e / (1 + K_f m),   zeta = B_f / (2 w_n (1 + K_f m)).

Rule: for a target zeta and w_n,

    K_f = w_n^2 / (k_e - m w_n^2),   B_f = 2 zeta w_n (1 + K_f m),

with w_n = min(w_max, w_dt / dt, w_Lambda) where
  - w_dt / dt: the loop sees the force one sample late (plus the zero-order hold); w_n dt <= 0.1
    keeps the phase lag at w_n ~0.15 rad, a damping loss under ~0.08;
  - w_Lambda: on a stiff contact the force answers the commanded force within a sample, so each
    sample corrects a force error e by K_f Lambda_n e; K_f Lambda_n <= kappa (1: no sign change,
    no ringing at the Nyquist rate; 2 is the stability limit) gives w_n^2 <= kappa k_e / (Lambda_n + kappa m).
    (It also keeps w_n below the payload's own frequency on the contact, sqrt(k_e / m).)
When K_f m >= the payload-loop bound (0.8: the delayed inertial feedback z''_k = -K_f m z''_{k-1}
alternates, unstable at 1), the F/T reading is low-passed at ft_cutoff_hz (the seed's gains on its
foam needed 30 Hz, README "The seed's scenarios").

The same argument bounds the compliance c of the position-controlled tangential axes on a stuck
contact: c Lambda_t <= kappa, Lambda_t the largest apparent mass of Lambda_v in the table plane
(`compliance_bound`; the UR5's 4.9 kg turned c = 1 into a limit cycle that the torque-rate limit
clipped, and the normal force sagged to 2.9 N in the drag)."""

from __future__ import annotations

import collections
import dataclasses

import numpy as np
import pinocchio as pin

from hicgen.tasks.blocks import Hic, Hold, SpeedMove
from hicgen.tasks.phases import NEXT, Guard, Phase, retreat


@dataclasses.dataclass(frozen=True)
class LevelStiffness:
    k_e: float            # N/m, -(F_b - F_a) / (z_b - z_a) of the two levels' means
    rel_se: float         # its relative standard error (from the spread of z and F in each hold)
    dz: float             # m, z_b - z_a
    dF: float             # N, F_b - F_a
    samples: int
    resolved: bool        # dz < 0, dF > 0 and rel_se <= max_rel_se
    note: str


def level_stiffness(za, Fa, zb, Fb, max_rel_se: float = 0.2) -> LevelStiffness:
    """k_e from the means of two static levels. A fit through every sample would regress F on a noisy
    z (encoder noise: 1e-4 rad on the LWR4+'s joints is ~0.1 mm in z, the levels 0.1 mm apart), which
    biases the slope toward zero and flips its sign; the means' difference has no such bias, and its
    standard error says whether the press resolved the contact at all."""
    za, Fa, zb, Fb = (np.asarray(v, float) for v in (za, Fa, zb, Fb))
    if min(za.size, zb.size) < 5 or za.shape != Fa.shape or zb.shape != Fb.shape:
        raise ValueError(f"contact stiffness: need >= 5 paired samples of z and F per level, got "
                         f"{za.size}/{Fa.size} and {zb.size}/{Fb.size}")
    dz, dF = float(zb.mean() - za.mean()), float(Fb.mean() - Fa.mean())
    se_dz = float(np.sqrt(za.var(ddof=1) / za.size + zb.var(ddof=1) / zb.size))
    se_dF = float(np.sqrt(Fa.var(ddof=1) / Fa.size + Fb.var(ddof=1) / Fb.size))
    k_e = -dF / dz if dz != 0.0 else float("inf")
    rel = float(np.hypot(se_dz / abs(dz), se_dF / abs(dF))) if dz != 0.0 and dF != 0.0 else float("inf")
    ok = bool(dz < 0.0 and dF > 0.0 and np.isfinite(k_e) and rel <= max_rel_se)
    note = ("" if ok else f"press unresolved: dz = {dz * 1e3:+.4f} mm (+/- {se_dz * 1e3:.4f}), dF = {dF:+.3f} N "
            f"(+/- {se_dF:.3f}), k_e = {k_e:.4g} N/m +/- {100 * rel:.0f} % (> {100 * max_rel_se:.0f} %)")
    return LevelStiffness(float(k_e), rel, dz, dF, int(za.size + zb.size), ok, note)


def apparent_mass(model: pin.Model, frame: str, q, ws_R_b) -> np.ndarray:
    """Lambda_v = (J_v B^-1 J_v^T)^-1 (3x3, ws axes): the hand's translational apparent mass at the
    origin of `frame` with its rotation free (Khatib 1987), whole robot (payload included)."""
    data = model.createData()
    q = np.asarray(q, float)
    J = pin.computeFrameJacobian(model, data, q, model.getFrameId(frame), pin.LOCAL_WORLD_ALIGNED)[:3]
    J = np.asarray(ws_R_b, float) @ J
    B = pin.crba(model, data, q)
    B = np.triu(B) + np.triu(B, 1).T
    return np.linalg.inv(J @ np.linalg.solve(B, J.T))


def compliance_bound(Lambda_v: np.ndarray, kappa: float) -> float:
    """Largest compliance c (1/kg) of the tangential (x, y) position axes with c Lambda_t <= kappa."""
    return kappa / float(np.linalg.eigvalsh(np.asarray(Lambda_v)[:2, :2]).max())


@dataclasses.dataclass(frozen=True)
class DesignRule:
    """The rule's inputs ([task.contact] design_*)."""

    zeta: float = 0.7                 # target damping ratio of the force loop
    omega_max: float = 100.0          # rad/s, cap on w_n
    omega_dt: float = 0.15            # w_n dt bound (rad per control sample)
    transmission: float = 1.5         # kappa: K_f Lambda_n bound (stable below 2)
    payload_loop: float = 0.8         # K_f m at or above this: low-pass the F/T reading
    ft_cutoff_hz: float = 30.0        # the low-pass then

    def __post_init__(self):
        for name in ("zeta", "omega_max", "omega_dt", "transmission", "payload_loop", "ft_cutoff_hz"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"gain design: design_{name} = {v!r}, expected a finite value > 0")


@dataclasses.dataclass(frozen=True)
class ForceLoopDesign:
    k_e: float            # N/m (identified)
    m: float              # kg (calibrated payload)
    Lambda_n: float       # kg (apparent mass along the normal)
    dt: float             # s
    zeta: float
    omega_n: float        # rad/s
    omega_bounds: dict    # name -> rad/s: "max", "rate", "transmission"
    binding: str          # the bound that set omega_n
    K_f: float            # m/(N s^2)
    B_f: float            # 1/s
    ft_cutoff_hz: float | None   # None: the configured value is kept
    K_f_m: float          # payload-loop gain
    K_f_Lambda_n: float   # per-sample correction on a stiff contact


def design(k_e: float, m: float, Lambda_n: float, dt: float, rule: DesignRule = DesignRule()) -> ForceLoopDesign:
    """K_f, B_f (and the F/T cut-off) for the target zeta at the largest admissible w_n (module docstring)."""
    for name, v in (("k_e", k_e), ("dt", dt), ("Lambda_n", Lambda_n)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"gain design: {name} = {v!r}, expected a finite value > 0")
    if not (np.isfinite(m) and m >= 0):
        raise ValueError(f"gain design: payload mass m = {m!r} kg, expected finite and >= 0")
    kappa = rule.transmission
    bounds = {"max": rule.omega_max, "rate": rule.omega_dt / dt,
              "transmission": float(np.sqrt(kappa * k_e / (Lambda_n + kappa * m)))}
    binding = min(bounds, key=bounds.get)
    w = bounds[binding]
    K_f = w * w / (k_e - m * w * w)
    B_f = 2.0 * rule.zeta * w * (1.0 + K_f * m)
    cutoff = rule.ft_cutoff_hz if K_f * m >= rule.payload_loop else None
    return ForceLoopDesign(float(k_e), float(m), float(Lambda_n), float(dt), rule.zeta, float(w), bounds, binding,
                           float(K_f), float(B_f), cutoff, float(K_f * m), float(K_f * Lambda_n))


def predicted(K_f: float, B_f: float, k_e: float, m: float) -> tuple[float, float]:
    """(w_n, zeta) of (1 + K_f m) z'' + B_f z' + K_f k_e z = K_f F_des."""
    w = float(np.sqrt(K_f * k_e / (1.0 + K_f * m)))
    return w, B_f / (2.0 * w * (1.0 + K_f * m))


# --- at the touch: the identification press and the design applied (contact.touch_phases) ----------
def rule_of(p) -> DesignRule:
    """The DesignRule of a task's params ([task.contact] design_*)."""
    return DesignRule(p.design_zeta, p.design_omega_max, p.design_omega_dt, p.design_transmission,
                      p.design_payload_loop, p.design_ft_cutoff_hz)


def identification_phases(p, set_params) -> list[Phase]:
    """After the guarded touch, in position control: hold identify_hold (the touch transient dies out),
    then two static levels, each reached by pressing on at identify_speed until the measured force
    exceeds it (identify_force, then level one + identify_rise) and held identify_hold; measured z and
    force averaged over the second half of each hold; k_e = -dF/dz between the two levels' means
    (static, so the contact's damping does not bias it; `level_stiffness`). When the press does not
    resolve k_e (relative standard error above design_max_rel_se, e.g. under encoder noise) the
    configured K_f, B_f stay and the result says so. The designed K_f, B_f (z) are set before the force ramp
    (set_params(ctx, **changes)); the measured force is handed on as N_contact."""
    rule = rule_of(p)  # refuses a bad rule when the task is built, not at the touch
    if not (0 < p.identify_force and 0 < p.identify_rise and p.identify_force + p.identify_rise < p.F_des):
        raise ValueError(f"task params identify_force + identify_rise = {p.identify_force} + {p.identify_rise} N must "
                         f"be positive and below F_des = {p.F_des} N")
    travel, T = p.touch_overtravel, p.identify_hold

    def above(level):  # the mean of touch_samples readings, as the touch guard (one noisy sample does not fire)
        def make(ctx):
            N, last = float(level(ctx)), collections.deque(maxlen=max(1, p.touch_samples))

            def fire(t, m, c):
                last.append(c.normal_force())
                return len(last) == last.maxlen and sum(last) > N * last.maxlen
            return fire
        return make

    def collect(key):
        def tick(t, m, ctx):
            if t >= T / 2:
                ctx.vars.setdefault(key, []).append((float(ctx.d.x[2]), ctx.normal_force()))
        return tick

    def level(key):  # nan when its hold was cut short (then no force exceeds it: the press times out)
        return lambda ctx: float(np.mean(np.array(ctx.vars[key])[:, 1])) if len(ctx.vars.get(key, ())) else float("nan")

    def apply(ctx):
        a, b = (np.array(ctx.vars.get(k, []), float).reshape(-1, 2) for k in ("identify_a", "identify_b"))
        setup, rt = ctx.setup, ctx.rt
        if min(len(a), len(b)) < 5:  # a hold cut short (a fault's reaction ended it): nothing to design on
            ctx.vars["N_contact"] = ctx.normal_force()
            ctx.results["gain_design"] = dict(resolved=False, note=f"identification cut short: {len(a)} and {len(b)} "
                                              "samples of the two levels", k_e=float("nan"))
            return
        fit = level_stiffness(a[:, 0], a[:, 1], b[:, 0], b[:, 1], p.design_max_rel_se)
        Lambda_v = apparent_mass(setup.model, setup.cfg.frames.end_effector, ctx.m.q, setup.ws.ws_R_b)
        m = float(np.asarray(rt.params["theta_ft"]).reshape(-1)[0])
        ctx.vars["N_contact"] = ctx.normal_force()
        if not fit.resolved:  # noise buries the 0.1 mm between the levels: the configured z gains stay
            K_f, B_f = (float(np.asarray(rt.params[k], float)[2]) for k in ("K_f", "B_f"))
            ctx.results["gain_design"] = dict(
                resolved=False, note=fit.note, k_e=fit.k_e, k_e_rel_se=fit.rel_se, m=m, Lambda_n=float(Lambda_v[2, 2]),
                K_f=K_f, B_f=B_f, ft_cutoff_hz_used=float(np.asarray(rt.params["ft_cutoff_hz"]).reshape(-1)[0]))
            return
        d = design(fit.k_e, m, float(Lambda_v[2, 2]), ctx.dt, rule)
        K_f, B_f = np.array(rt.params["K_f"], float), np.array(rt.params["B_f"], float)
        K_f[2], B_f[2] = d.K_f, d.B_f
        changes = dict(K_f=K_f, B_f=B_f)
        if d.ft_cutoff_hz is not None:
            changes["ft_cutoff_hz"] = [d.ft_cutoff_hz]
        set_params(ctx, **changes)
        c = np.asarray(rt.params["c"], float)
        ctx.results["gain_design"] = dict(
            dataclasses.asdict(d), resolved=True, k_e_rel_se=fit.rel_se, k_e_samples=fit.samples, k_e_dz=fit.dz,
            levels_N=[float(a[:, 1].mean()), float(b[:, 1].mean())], Lambda_v=Lambda_v, c=c,
            c_Lambda=[float(np.linalg.eigvalsh(Lambda_v[:2, :2]).max() * c[:2].max()), float(Lambda_v[2, 2] * c[2])],
            ft_cutoff_hz_used=float(np.asarray(rt.params["ft_cutoff_hz"]).reshape(-1)[0]))

    def press(name, target):
        return Phase(name, Hic(SpeedMove(2, -travel, p.identify_speed)), travel / p.identify_speed, {"touch"},
                     guards=(Guard("identify_force", above(target), NEXT),), on_timeout=retreat("no_identification"))

    return [Phase("identify settle", Hic(Hold()), T, {"touch"}),
            press("identify press a", lambda ctx: p.identify_force),
            Phase("identify hold a", Hic(Hold()), T, {"touch"}, on_tick=(collect("identify_a"),)),
            press("identify press b", lambda ctx: level("identify_a")(ctx) + p.identify_rise),
            Phase("identify hold b", Hic(Hold()), T, {"touch"}, on_tick=(collect("identify_b"),), on_exit=(apply,))]
