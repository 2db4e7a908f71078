"""Integral trim of the normal-force reference (issue 10, "a contact task that tolerates the real world").

The HIC law's direct force control is proportional (docs/law.md, outer loop): along the surface normal
z (up), a_z = -B_f z' + K_f (N - N_cmd) with N the measured pressing force, and in contact (z'' ~ 0)
a force d on the arm the model does not know (a hand heavier than the robot's load data, joint
friction) is balanced at N = N_cmd + d / (Lambda_z K_f): with K_f = 0.07 and Lambda_z ~ 3.5 kg it is
amplified ~4x (a 10 % heavier hand, 0.8 N, gives +3.2 N). The task estimates what the command lacks
and integrates it into the reference: N_cmd = N_ref + I,

    dI/dt = k_i ((N_ref - N) + (B_f / K_f) z'),

the error of the set force corrected by the loop's own velocity term, so a force ramp's lag on a soft
surface (N_ref - N = (B_f / K_f k_e) N') is not integrated as a disturbance (a disturbance observer
of the z row; z' and N as the controller measures them). Integrated only while the runtime's ramped
selection s_z is 1 and the contact is there (N >= lost); |I| <= limit."""

from __future__ import annotations

import dataclasses

from hicgen.tasks.blocks import FORCE_Z, Hic

KEY = "F_trim"  # ctx.vars: the trim I (N, along the pressing direction)


@dataclasses.dataclass(frozen=True)
class Trimmed:
    """A normal-force block (Press, PressRamp) plus the trim: N_cmd = N_ref + I; writes N_ref to
    ctx.vars for the integrator."""

    force: object

    def start(self, ctx):
        f, v = self.force.start(ctx), ctx.vars
        v.setdefault(KEY, 0.0)

        def tick(t):
            n_ref = -f(t)
            v["N_ref"] = n_ref
            return -(n_ref + v[KEY])
        return tick


def integrator(k_i: float, limit: float, lost: float):
    """on_tick hook: dI/dt = k_i ((N_ref - N) + (B_f / K_f) z') while s_z >= 1 and N >= lost (N);
    |I| <= limit (N). No trim without a force gain (K_f = 0)."""

    def tick(t, m, ctx):
        v, d = ctx.vars, ctx.d
        n = ctx.normal_force()
        if d.s[2] >= 1.0 - 1e-9 and n >= lost and "N_ref" in v:
            K_f, B_f = float(ctx.rt.params["K_f"][2]), float(ctx.rt.params["B_f"][2])
            if K_f > 0.0:
                e = v["N_ref"] - n + B_f / K_f * float(d.xd[2])
                v[KEY] = min(limit, max(-limit, v[KEY] + k_i * ctx.dt * e))
    return tick


def trim(phase, k_i: float, limit: float, lost: float):
    """The phase with its force block trimmed and the integrator ticking, if it force-controls z."""
    ref = phase.reference
    if not isinstance(ref, Hic) or tuple(ref.select) != FORCE_Z:
        return phase
    return dataclasses.replace(phase, reference=dataclasses.replace(ref, force=Trimmed(ref.force)),
                               on_tick=phase.on_tick + (integrator(k_i, limit, lost),))
