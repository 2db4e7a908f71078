"""Trim of the normal-force reference from a disturbance estimate (issue 10, "a contact task that
tolerates the real world").

The HIC law's direct force control is proportional (docs/law.md, outer loop): along the surface normal
z (up), a_force = -B_f z' + K_f (N - N_cmd) with N the measured pressing force. A force d on the arm
the model does not know (a hand heavier than the robot's load data, joint friction) adds d_acc to the
commanded acceleration, z'' = a_cmd + d_acc, and in contact (z'' ~ 0) the force settles at
N = N_cmd + d_acc / K_f: with K_f = 0.07 a 10 % heavier hand (0.8 N, d_acc ~ 0.23 m/s^2) gives +3.2 N.
In contact d_acc = -a_cmd (whatever the selection s: the runtime's blended command), so the task
low-passes the estimate d_acc / K_f = -a_cmd,z / K_f into the reference: N_cmd = N_ref + I,

    dI/dt = k_i s_z (-a_cmd,z / K_f - I),

which at s = 1 is the integral of (N_ref - N) + (B_f / K_f) z' (a force ramp's lag on a soft surface,
(B_f / K_f k_e) N', is not taken for a disturbance). a_cmd and N as the controller reports them;
only while the contact is there (N >= lost); |I| <= limit; no trim without a force gain (K_f = 0)."""

from __future__ import annotations

import dataclasses

from hicgen.tasks.blocks import FORCE_Z, Hic

KEY = "F_trim"  # ctx.vars: the trim I (N, along the pressing direction)


@dataclasses.dataclass(frozen=True)
class Trimmed:
    """A normal-force block (Press, PressRamp) plus the trim: N_cmd = N_ref + I (minus the force-rate
    lead of hicgen.tasks.ft_damping when it is on); writes N_ref to ctx.vars for the integrator."""

    force: object

    def start(self, ctx):
        f, v = self.force.start(ctx), ctx.vars
        v.setdefault(KEY, 0.0)

        def tick(t):
            n_ref = -f(t)
            v["N_ref"] = n_ref
            return -(n_ref + v[KEY] - v.get("N_lead", 0.0))  # N_lead: hicgen.tasks.ft_damping
        return tick


def integrator(k_i: float, limit: float, lost: float):
    """on_tick hook: dI/dt = k_i s_z (-a_cmd,z / K_f - I) while N >= lost (N); |I| <= limit (N). The
    rate is weighted by the runtime's ramped selection s_z: right after the touch (s_z ~ 0) the hand
    still decelerates (z'' != 0, no disturbance); K_f read once per run (params is a copy)."""

    def tick(t, m, ctx):
        v, d = ctx.vars, ctx.d
        s_z = float(d.s[2])
        if s_z > 0.0 and ctx.normal_force() >= lost and "N_ref" in v:
            K_f = v.get("K_f_z")
            if K_f is None:
                K_f = v["K_f_z"] = float(ctx.rt.params["K_f"][2])
            if K_f > 0.0:
                target = -float(d.a_cmd[2]) / K_f
                v[KEY] = min(limit, max(-limit, v[KEY] + k_i * s_z * ctx.dt * (target - v[KEY])))
    return tick


def trim(phase, k_i: float, limit: float, lost: float):
    """The phase with its force block trimmed and the integrator ticking, if it force-controls z."""
    ref = phase.reference
    if not isinstance(ref, Hic) or tuple(ref.select) != FORCE_Z:
        return phase
    return dataclasses.replace(phase, reference=dataclasses.replace(ref, force=Trimmed(ref.force)),
                               on_tick=phase.on_tick + (integrator(k_i, limit, lost),))
