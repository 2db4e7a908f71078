"""What makes a contact task tolerate the real world (issue 10), applied to its phase list: the re-tare
with a drift estimate (bias_drift), every phase after it following the drift, an integral trim on
every force-controlled phase (force_trim), and the runtime's contact-force reflex armed from the
descent on at force_reflex_factor x the largest set force (under the damage limit), so an overshoot
becomes a RETRACT, not a damaged object. The runtime's reflex acts on the norm of the measured force;
the task keeps F_contact_max = sqrt(N_lim^2 + T^2) with T the measured tangential force, so the
friction of a drag or a wipe (2-3.4 N measured) does not trip it and the normal force does at N_lim."""

from __future__ import annotations

import dataclasses
import math

from hicgen.tasks import bias_drift, force_trim, ft_damping
from hicgen.tasks.contact import set_params

KEY = "F_contact_max"  # ctx.vars: the reflex threshold last set (N)


def reflex_limit(p) -> float:
    """Normal force (N) at which the reflex retracts: force_reflex_factor x max(F_des, F_step)."""
    return p.force_reflex_factor * max(p.F_des, p.F_step or 0.0)


def reflex(p):
    """on_enter hook: F_contact_max = the reflex limit."""
    limit = reflex_limit(p)

    def arm(ctx):
        set_params(ctx, F_contact_max=[limit])
        ctx.vars[KEY] = limit
    return arm


def reflex_follow(p, step: float = 0.1):
    """on_tick hook: F_contact_max = sqrt(N_lim^2 + F_x^2 + F_y^2) (measured, ws), set when it moved by
    more than `step` N (set_params costs ~60 us)."""
    n_lim = reflex_limit(p)

    def tick(t, m, ctx):
        F = ctx.d.ws_F
        limit = math.sqrt(n_lim * n_lim + F[0] * F[0] + F[1] * F[1])
        if abs(limit - ctx.vars.get(KEY, n_lim)) > step:
            set_params(ctx, F_contact_max=[limit])
            ctx.vars[KEY] = limit
    return tick


def harden(phases: list, p) -> list:
    """phases with the re-tare replaced by bias_drift's; after it: the drift followed, the reflex
    armed at the descent and following the tangential force, the trim on the force-controlled ones."""
    out, after = [], False
    for ph in phases:
        if ph.name == "retare":
            out.append(ft_damping.probe(bias_drift.retare_phase(p, p.drift_sigmas)))
            after = True
            continue
        if after:
            if out[-1].name == "retare":
                ph = dataclasses.replace(ph, on_enter=(reflex(p),) + ph.on_enter)
            ph = bias_drift.follows(ph)
            ph = dataclasses.replace(ph, on_tick=ph.on_tick + (reflex_follow(p),))
            ph = force_trim.trim(ph, p.force_trim_rate, p.force_trim_max * p.F_des, p.contact_lost_fraction * p.F_des)
            ph = ft_damping.damp(ph, p)
        out.append(ph)
    return out
