"""Phases as data (issue 13): a Phase is a name, a reference generator, guards over what the robot
measures, a timeout with its outcome, tags and hooks; a Task is a phase list with its reactions and
gates, checked when it is built (an unknown tag, a gate window no phase carries, a goto to nowhere
are errors, not silent passes)."""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import numpy as np

# Every tag a phase or a gate window may use (a typo is an error, not an empty window).
TAGS = frozenset({
    "calibration",  # static poses for the F/T payload estimate
    "approach",     # joint-space move to the hover pose
    "free",         # HIC in the air (position control on every axis)
    "retare",       # F/T re-tare hold in the air
    "descend",      # position-controlled descent to the pre-touch height
    "touch",        # guarded descent at bounded speed until the force threshold
    "contact",      # the hand presses on a surface (force control on z)
    "press_ramp",   # force ramp from the contact force to F_des
    "press",        # force hold at F_des
    "steady",       # force set-point constant: force error gates apply
    "drag",         # moving the object while pressing
    "wipe",         # moving along a path on the surface while pressing
    "step",         # force set-point step (judged by its step response)
    "unload",       # force ramp down before leaving the surface
    "lift",         # back to position control, up and away
    "reaction",     # a safe reaction after a failed guard (retreat, hold)
})


class TaskDefinitionError(ValueError):
    """A task's phases or gates are inconsistent; the message names the phase, gate and tag."""


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What ends a phase leads to: the next phase, a named phase, or a failure with a safe reaction."""

    kind: str                    # "next" | "goto" | "abort" | "retreat" | "hold"
    target: str | None = None    # phase name for "goto"
    failure: str | None = None   # named failure for "abort" / "retreat" / "hold"

    def __post_init__(self):
        if self.kind not in ("next", "goto", "abort", "retreat", "hold"):
            raise TaskDefinitionError(f"unknown outcome kind {self.kind!r}")
        if (self.kind == "goto") != (self.target is not None):
            raise TaskDefinitionError(f"outcome {self.kind!r}: a target phase is needed exactly for 'goto'")
        if (self.kind in ("abort", "retreat", "hold")) != (self.failure is not None):
            raise TaskDefinitionError(f"outcome {self.kind!r}: a failure name is needed exactly for abort/retreat/hold")


NEXT = Outcome("next")


def goto(phase: str) -> Outcome:
    return Outcome("goto", target=phase)


def abort(failure: str) -> Outcome:
    return Outcome("abort", failure=failure)


def retreat(failure: str) -> Outcome:
    return Outcome("retreat", failure=failure)


def hold(failure: str) -> Outcome:
    return Outcome("hold", failure=failure)


class Context:
    """Per-run state the phases share: the runtime, the last diagnostics (ctx.d), the last reference
    (ctx.ref), values handed from phase to phase (ctx.vars) and results for the summary."""

    def __init__(self, rt, stepper, dt: float, params: Any, setup: Any):
        self.rt, self.step, self.dt, self.params, self.setup = rt, stepper, dt, params, setup
        self.d = stepper.diag          # views: ws_F, x, qd, latched, ... (updated each tick)
        self.ref = stepper.ref          # the HIC reference buffer (x_des, xd_des, xdd_des, F_des, s): the
        self.ref[:] = np.nan            # blocks write it in place, the runtime reads it, anchors read the last
        self.vars: dict[str, Any] = {}
        self.results: dict[str, Any] = {}
        self.t = 0.0
        self.m = None                  # the latest Measurement

    def normal_force(self) -> float:
        """Measured (compensated) force the hand presses along -z_ws (N)."""
        return -float(self.d.ws_F[2])


# Reference: start(ctx) -> tick(t_phase, m, ctx, ref_out) for mode "hic" (writes the 24 reference
# values), or start(ctx) -> None for mode "joint" (the runtime's own quintic joint trajectory).
@dataclasses.dataclass(frozen=True)
class Guard:
    """name, a predicate factory over what the robot measures (diagnostics, Measurement; never
    Truth), and the outcome it leads to. make(ctx) is called at phase entry (fresh state)."""

    name: str
    make: Callable[[Context], Callable[[float, Any, Context], bool]]
    outcome: Outcome


Hook = Callable[[Context], None]
TickHook = Callable[[float, Any, Context], None]


@dataclasses.dataclass(frozen=True)
class Phase:
    name: str
    reference: Any                       # a block from hicgen.tasks.blocks (mode "hic" or "joint")
    timeout: float                       # s
    tags: frozenset[str]
    guards: tuple[Guard, ...] = ()
    on_timeout: Outcome = NEXT
    on_enter: tuple[Hook, ...] = ()
    on_tick: tuple[TickHook, ...] = ()
    on_exit: tuple[Hook, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "tags", frozenset(self.tags))
        unknown = sorted(self.tags - TAGS)
        if unknown:
            raise TaskDefinitionError(f"phase {self.name!r}: unknown tag(s) {unknown}; known: {sorted(TAGS)}")
        if not self.tags:
            raise TaskDefinitionError(f"phase {self.name!r} has no tag (gates select samples by tag)")
        if not (self.timeout > 0 and np.isfinite(self.timeout)):
            raise TaskDefinitionError(f"phase {self.name!r}: timeout must be > 0 s, got {self.timeout}")


@dataclasses.dataclass(frozen=True)
class Task:
    """A phase list, the reactions its outcomes may call for, its gates and guards active in
    every phase (e.g. a latched controller fault)."""

    name: str
    phases: tuple[Phase, ...]
    gates: tuple = ()
    reactions: dict[str, tuple[Phase, ...]] = dataclasses.field(default_factory=dict)
    always: tuple[Guard, ...] = ()
    vars: dict[str, Any] = dataclasses.field(default_factory=dict)  # initial ctx.vars (e.g. the attitude)

    def __post_init__(self):
        validate(self)

    @property
    def all_phases(self) -> tuple[Phase, ...]:
        """Phases then reaction phases: the log's phase index points into this tuple."""
        return self.phases + tuple(p for k in sorted(self.reactions) for p in self.reactions[k])

    def index(self, name: str) -> int:
        return next(i for i, p in enumerate(self.all_phases) if p.name == name)


def validate(task: Task) -> None:
    """Raise TaskDefinitionError unless names are unique, every goto and reaction exists and every
    gate window holds a known tag that some phase carries."""
    names = [p.name for p in task.all_phases]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise TaskDefinitionError(f"task {task.name!r}: duplicate phase names {dup}")
    outcomes = [(p.name, g.name, g.outcome) for p in task.all_phases for g in p.guards]
    outcomes += [(p.name, "timeout", p.on_timeout) for p in task.all_phases]
    outcomes += [("(every phase)", g.name, g.outcome) for g in task.always]
    for phase, guard, o in outcomes:
        if o.kind == "goto" and o.target not in names:
            raise TaskDefinitionError(f"task {task.name!r}, phase {phase!r}, {guard}: goto {o.target!r}: no such phase")
        if o.kind in ("retreat", "hold") and o.kind not in task.reactions:
            raise TaskDefinitionError(f"task {task.name!r}, phase {phase!r}, {guard}: outcome {o.kind!r} "
                                      f"but the task defines no {o.kind!r} reaction")
    carried = set().union(*(p.tags for p in task.all_phases))
    for gate in task.gates:
        window = frozenset(gate.window)
        if not window:
            raise TaskDefinitionError(f"task {task.name!r}, gate {gate.name!r}: empty window")
        unknown = sorted(window - TAGS)
        if unknown:
            raise TaskDefinitionError(f"task {task.name!r}, gate {gate.name!r}: unknown tag(s) {unknown}")
        missing = sorted(window - carried)
        if missing:
            raise TaskDefinitionError(f"task {task.name!r}, gate {gate.name!r}: tag(s) {missing} of its window "
                                      f"are carried by no phase (renamed or untagged phase?)")
