"""Guards: predicates over what the robot measures (the controller's diagnostics ctx.d and the
Measurement), never over simulator truth; each has a name and the outcome it leads to."""

from __future__ import annotations

import collections

from hicgen.tasks.blocks import value
from hicgen.tasks.phases import Guard, Outcome


def force_above(threshold: float, outcome: Outcome, name: str = "force_above", samples: int = 1) -> Guard:
    """Measured (compensated) normal force along -z_ws above `threshold` (N), as the mean of the last
    `samples` samples (a single noisy sample does not fire: at 5x the Mini45's noise, 0.25 N, a 4-sigma
    sample crosses 1 N every few seconds; the mean of 4 halves the noise for 1.5 samples of delay)."""
    if samples == 1:
        return Guard(name, lambda ctx: lambda t, m, c: c.normal_force() > threshold, outcome)

    def make(ctx):
        last = collections.deque(maxlen=samples)

        def above(t, m, c):
            last.append(c.normal_force())
            return len(last) == samples and sum(last) > threshold * samples
        return above
    return Guard(name, make, outcome)


def contact_lost(N_ref, fraction: float, duration: float, outcome: Outcome, name: str = "contact_lost") -> Guard:
    """Measured normal force under fraction * N_ref (N) for `duration` seconds in a row."""

    def make(ctx):
        limit, n_need, state = fraction * float(value(N_ref, ctx)), max(1, round(duration / ctx.dt)), [0]

        def below(t, m, c):
            state[0] = state[0] + 1 if c.normal_force() < limit else 0
            return state[0] >= n_need
        return below
    return Guard(name, make, outcome)


def reached(axis: int, target, tol: float, outcome: Outcome, name: str = "reached") -> Guard:
    """Measured x[axis] (the controller's estimate) within tol of target (a value or f(ctx))."""

    def make(ctx):
        goal = float(value(target, ctx))
        return lambda t, m, c: abs(c.d.x[axis] - goal) < tol
    return Guard(name, make, outcome)


def after(seconds: float, outcome: Outcome, name: str = "after") -> Guard:
    """Phase time at or past `seconds`."""
    return Guard(name, lambda ctx: lambda t, m, c: t >= seconds - 1e-12, outcome)


def fault_latched(outcome: Outcome, name: str = "controller_fault") -> Guard:
    """The runtime latched a fault (it brakes until clear_faults)."""
    return Guard(name, lambda ctx: lambda t, m, c: c.d.latched != 0, outcome)


def fault_new(outcome: Outcome, name: str = "controller_fault") -> Guard:
    """The runtime latched a fault that was not latched when the phase began: a reaction phase entered
    with a fault latched runs on while the runtime's own reaction (hold, retract, brake) acts."""

    def make(ctx):
        before = int(ctx.d.latched)
        return lambda t, m, c: (c.d.latched & ~before) != 0
    return Guard(name, make, outcome)
