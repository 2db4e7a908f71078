"""What makes a contact task tolerate the real world (issue 10), applied to its phase list: the re-tare
with a drift estimate (bias_drift), every phase after it following the drift, an integral trim on
every force-controlled phase (force_trim), and the runtime's contact-force reflex lowered from the
touch on to force_reflex_factor x the largest set force (under the damage limit), so an overshoot
becomes a RETRACT, not a damaged object."""

from __future__ import annotations

import dataclasses

from hicgen.tasks import bias_drift, force_trim
from hicgen.tasks.contact import set_params


def reflex(p):
    """on_enter hook: F_contact_max = force_reflex_factor x max(F_des, F_step)."""
    limit = p.force_reflex_factor * max(p.F_des, p.F_step or 0.0)
    return lambda ctx: set_params(ctx, F_contact_max=[limit])


def harden(phases: list, p) -> list:
    """phases with the re-tare replaced by bias_drift's, drift following after it, the trim on the
    force-controlled ones and the reflex armed at the descent (the first phase after the re-tare)."""
    out, after = [], False
    for ph in phases:
        if ph.name == "retare":
            out.append(bias_drift.retare_phase(p, p.drift_sigmas))
            after = True
            continue
        if after:
            if out[-1].name == "retare":
                ph = dataclasses.replace(ph, on_enter=(reflex(p),) + ph.on_enter)
            ph = force_trim.trim(bias_drift.follows(ph), p.force_trim_rate, p.force_trim_max * p.F_des,
                                 p.contact_lost_fraction * p.F_des)
        out.append(ph)
    return out
