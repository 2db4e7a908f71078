"""The force loop's damping from the force sensor instead of the encoders (issue 10, q noise).

On the force-controlled normal axis the HIC law damps with the arm's velocity (docs/law.md, outer
loop: a = K_f (N - N_cmd) - B_f z', z up, N the pressing force), and z' comes from the joint encoders
through the runtime's alpha-beta observer (noise gain ~114 /s at 60 Hz). At 7e-5 rad of encoder
noise B_f z' is 1.5 Nm of torque noise per sample on the LWR4+'s shoulder, and the stiff contact
(hand on pad ~8 Hz) turns it into 0.2-0.6 N of true force noise: the reflex trips, the force gate
fails (docs/campaign.md). On a contact of stiffness k_e the sensor measures the same velocity far more
quietly: N = k_e (z_c - z), so z' = -N' / k_e (the Mini45's 0.05 N of noise is 3 um of z).

So in every force-controlled phase the runtime keeps (1 - f) B_f of the z damping and the task puts
the rest into the normal-force reference as a lead on the measured force:

    N_cmd <- N_cmd - (f B_f / (K_f k_e)) N'_hat,   K_f (N - N_cmd) gains -f B_f z'  (z' = -N'/k_e),

N'_hat from a critically damped alpha-beta filter on the measured force at ft_damping_cutoff_hz
(20 Hz: the force rate's own noise through f B_f / (K_f k_e) stays ~0.03 N, and the 8 Hz contact
mode is still damped). k_e is the identification's (hicgen.tasks.gain_design) when it resolved, else
k_e_nominal (the stiffness the configured K_f, B_f assume), else the encoders keep all the damping.
On leaving the phase the runtime gets its whole B_f back (a reaction, the lift's selection ramp).

f weighs the two velocity estimates by their noise (minimum variance of the blend): the re-tare hold
measures the encoder noise sigma_q and the normal force's noise sigma_N; the encoders' z' noise is
|n^T J_v diag(sigma_q)| times the observer's noise gain, the force rate's is sigma_N times its
filter's noise gain over k_e, and f = ft_damping sigma_enc^2 / (sigma_enc^2 + sigma_ft^2). Ideal
encoders give f = 0 (the law as it is); at 1e-4 rad f ~ 1; at 5x the F/T noise and clean encoders
f ~ 0 (the force rate would be the noisier one).

The impedance's D x' on the tangential axes and the attitude still differentiates the encoders:
above 1.3e-4 rad of noise it moved the dragged hand past the compliance gate. So when the largest
joint noise the re-tare measured (`probe`) exceeds q_noise_high, the force-controlled phases run the
runtime's velocity observer at velocity_cutoff_contact_hz (30 Hz: noise gain 40 /s instead of 114 /s
at 60 Hz) and give it back on leaving. Only then: at 30 Hz everywhere, 1-2 samples of extra latency
made 9 of 20 campaign runs unstable (the mixed runs that combine noise and latency: none unsafe)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin

from hicgen.tasks.blocks import FORCE_Z, Hic
from hicgen.tasks.contact import set_params

KEY = "N_lead"      # ctx.vars: the lead (N) the trimmed force block subtracts from the pressing force
STATE = "ft_damping"  # ctx.vars: gain, the runtime's whole B_f, the filter state, and why when off


def contact_stiffness(ctx, p) -> tuple[float | None, str]:
    """(k_e in N/m or None, where it came from)."""
    d = ctx.results.get("gain_design") or {}
    if d.get("resolved") and np.isfinite(d.get("k_e", np.nan)) and d["k_e"] > 0:
        return float(d["k_e"]), "identified"
    if p.k_e_nominal > 0:
        return float(p.k_e_nominal), "k_e_nominal"
    return None, "no k_e (identification unresolved or off, k_e_nominal = 0)"


NOISE = "q_noise"  # ctx.vars: the encoder noise the re-tare hold measured (rad, per joint)
FT_NOISE = "N_noise"  # ctx.vars: the measured normal force's noise there (N)


def ab_gains(f_hz: float, dt: float) -> tuple[float, float]:
    """(g, h) of the critically damped alpha-beta filter with both poles at exp(-2 pi f dt), the
    runtime's observer (templates/runtime.c.j2, derive)."""
    th = math.exp(-2.0 * math.pi * f_hz * dt)
    return 1.0 - th * th, (1.0 - th) ** 2


def ab_velocity_noise_gain(f_hz: float, dt: float) -> float:
    """sigma(velocity estimate) / sigma(white measurement noise) of that filter, in 1/s."""
    g, h = ab_gains(f_hz, dt)
    return math.sqrt(2.0 * h * h / (g * (4.0 - 2.0 * g - h))) / dt


def normal_height_noise(ctx, sigma_q) -> float:
    """sigma of E's height along the table normal from independent joint noise sigma_q (rad), at the
    measured q: sqrt(sum_j (n^T J_v,j sigma_q,j)^2)."""
    setup = ctx.setup
    model, data = setup.model, setup.model.createData()
    fid = model.getFrameId(setup.cfg.frames.end_effector)
    J = pin.computeFrameJacobian(model, data, np.asarray(ctx.m.q, float), fid, pin.LOCAL_WORLD_ALIGNED)
    n_b = np.asarray(setup.ws.ws_R_b, float)[2]  # the table normal in base axes
    return float(np.sqrt(np.sum((n_b @ J[:3] * np.asarray(sigma_q, float)) ** 2)))


def probe(phase):
    """The re-tare hold with the encoder noise measured per joint: sigma_q = std(d3 q) / sqrt(20), d3 the
    third difference of the measured q (white noise: var(d3) = 20 sigma^2; the held arm's own motion,
    such as the light wrist's jitter under the F/T's torque noise, is smooth and leaves d3 ~ jerk dt^3,
    where a first difference took it for encoder noise)."""
    def tick(t, m, ctx):
        ctx.vars.setdefault("_q_probe", []).append(np.array(m.q, float))
        ctx.vars.setdefault("_N_probe", []).append(ctx.normal_force())

    def done(ctx):
        q = np.array(ctx.vars.pop("_q_probe", []))
        d3 = np.diff(q, n=3, axis=0) if len(q) > 10 else np.zeros((1, q.shape[1] if q.ndim == 2 else 1))
        d3 = d3[np.all(np.abs(d3) < 1e-2, axis=1)] if len(d3) else d3  # a glitched sample is no noise
        ctx.vars[NOISE] = (d3.std(axis=0) / math.sqrt(20.0)) if len(d3) > 1 else np.zeros(d3.shape[1])
        ctx.results["encoder_noise_rad"] = [float(x) for x in ctx.vars[NOISE]]
        N = np.array(ctx.vars.pop("_N_probe", []), float)
        dN = np.diff(N[np.isfinite(N)]) if len(N) > 10 else np.zeros(1)
        ctx.vars[FT_NOISE] = float(dN.std() / math.sqrt(2.0)) if len(dN) > 1 else 0.0
        ctx.results["normal_force_noise_N"] = ctx.vars[FT_NOISE]
    return dataclasses.replace(phase, on_tick=phase.on_tick + (tick,), on_exit=phase.on_exit + (done,))


def _enter(p):
    def enter(ctx):
        v = ctx.vars
        st = v.get(STATE)
        if st is None:  # the first force-controlled phase: after the gain design set K_f, B_f
            noise = float(np.max(v.get(NOISE, [0.0])))
            cut = float(np.asarray(ctx.rt.params["velocity_cutoff_hz"], float).reshape(-1)[0])
            slow = noise > p.q_noise_high and p.velocity_cutoff_contact_hz < cut
            B_f = np.array(ctx.rt.params["B_f"], float)
            K_f = float(np.asarray(ctx.rt.params["K_f"], float)[2])
            k_e, source = contact_stiffness(ctx, p)
            # the two estimates of the normal velocity and their noise: the encoders' through the
            # observer, the force rate's through its filter on the identified contact
            sig_enc = normal_height_noise(ctx, v.get(NOISE, np.zeros(len(ctx.m.q)))) * ab_velocity_noise_gain(
                p.velocity_cutoff_contact_hz if slow else cut, ctx.dt)
            sig_ft = (v.get(FT_NOISE, 0.0) * ab_velocity_noise_gain(p.ft_damping_cutoff_hz, ctx.dt) / k_e
                      if k_e else float("inf"))
            f = p.ft_damping * (sig_enc ** 2 / (sig_enc ** 2 + sig_ft ** 2) if sig_enc > 0 else 0.0)
            on = f >= 0.01 and k_e is not None and K_f > 0  # under 1 %: the law as it is
            g, h = ab_gains(p.ft_damping_cutoff_hz, ctx.dt)
            st = v[STATE] = dict(on=on, f=f, B_f=B_f, k_e=k_e, source=source, n=None, nd=0.0, cut=cut, slow=slow,
                                 gain=f * B_f[2] / (K_f * k_e) if on else 0.0,
                                 g=g, h=h)
            ctx.results["ft_damping"] = dict(on=on, fraction=f if on else 0.0, k_e=k_e, k_e_source=source,
                                             velocity_noise_encoders=sig_enc, velocity_noise_force_rate=sig_ft,
                                             cutoff_hz=p.ft_damping_cutoff_hz, lead_gain_s=st["gain"],
                                             encoder_noise_rad=noise,
                                             velocity_cutoff_hz_in_contact=p.velocity_cutoff_contact_hz if slow else cut)
        st["n"], st["nd"] = None, 0.0  # the force-rate filter starts afresh in each phase
        changes = {}
        if st["on"]:
            B = st["B_f"].copy()
            B[2] *= 1.0 - st["f"]
            changes["B_f"] = B
        if st["slow"]:
            changes["velocity_cutoff_hz"] = [p.velocity_cutoff_contact_hz]
        if changes:
            set_params(ctx, **changes)
    return enter


def _tick(t, m, ctx):
    st = ctx.vars[STATE]
    if not st["on"]:
        return
    N = ctx.normal_force()
    if st["n"] is None:
        st["n"], st["nd"] = N, 0.0
    else:
        pred = st["n"] + st["nd"] * ctx.dt
        r = N - pred
        st["n"], st["nd"] = pred + st["g"] * r, st["nd"] + st["h"] / ctx.dt * r
    ctx.vars[KEY] = st["gain"] * st["nd"]


def _exit(ctx):
    st = ctx.vars.get(STATE)
    ctx.vars[KEY] = 0.0
    changes = {}
    if st and st["on"]:
        changes["B_f"] = st["B_f"]
    if st and st["slow"]:
        changes["velocity_cutoff_hz"] = [st["cut"]]
    if changes:
        set_params(ctx, **changes)


def damp(phase, p):
    """The phase with its z damping taken from the force rate, if it force-controls z."""
    ref = phase.reference
    if not isinstance(ref, Hic) or tuple(ref.select) != FORCE_Z:
        return phase
    return dataclasses.replace(phase, on_enter=phase.on_enter + (_enter(p),), on_tick=phase.on_tick + (_tick,),
                               on_exit=(_exit,) + phase.on_exit)
