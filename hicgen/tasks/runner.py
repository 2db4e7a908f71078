"""The runner: steps a Plant and the controller runtime through a Task's phases, logs every tick
(measurement, controller output and diagnostics, reference, Truth) and records why each phase ended
(a guard's name or "timeout") and when. A failure (guard outcome, exception) ends the run with its
name; retreat/hold outcomes first run the task's reaction phases."""

from __future__ import annotations

import dataclasses
import time
import traceback
from typing import Callable

import numpy as np

from hicgen.tasks.phases import Context, Phase, Task
from hicgen.tasks.runlog import RunLog
from hicgen.tasks.stepper import Stepper

STATUS_OF = {"abort": "aborted", "retreat": "retreated", "hold": "held"}


@dataclasses.dataclass
class PhaseRecord:
    name: str
    index: int              # into task.all_phases (the log's phase column)
    tags: list[str]
    t_start: float
    t_end: float
    ended_by: str           # guard name, "timeout" or "exception"
    outcome: str            # next | goto | abort | retreat | hold | error
    failure: str | None = None


@dataclasses.dataclass
class RunResult:
    task: str
    status: str                     # completed | aborted | retreated | held | error
    failure: str | None             # the named failure (guard/timeout outcome), "exception", or None
    error: str | None               # traceback of an exception
    records: list[PhaseRecord]
    results: dict                   # what the phases measured (calibration estimate, plan values, ...)
    log: RunLog
    snapshots: dict[str, np.ndarray]
    sim_time: float
    wall_time: float

    @property
    def realtime_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("nan")


class Runner:
    def __init__(self, plant, rt, task: Task, params, setup=None,
                 progress: Callable[["PhaseRecord"], None] | None = None):
        self.plant, self.rt, self.task, self.progress = plant, rt, task, progress
        self.dt = plant.control_dt
        self.step = Stepper(rt)
        self.ctx = Context(rt, self.step, self.dt, params, setup)
        self.phases = task.all_phases
        self.records: list[PhaseRecord] = []
        self.snapshots: dict[str, np.ndarray] = {}
        self.k = 0

    def run(self, q0, max_phases: int = 10_000) -> RunResult:
        wall = time.perf_counter()
        plant, ctx = self.plant, self.ctx
        plant.reset(q0)
        # room for every phase running to its timeout once (np.zeros: pages never written cost nothing), so
        # the log does not grow by copies in the loop; a goto loop past it still doubles the log
        ticks = sum(max(1, int(round(p.timeout / self.dt))) for p in self.phases)
        self.log = RunLog(len(np.asarray(q0)), tuple(plant.truth().b_p_bodies), capacity=min(max(4096, ticks + 1), 1 << 18))
        ctx.vars.update(getattr(self.task, "vars", {}) or {})
        self.step.read()
        status, failure, error = "completed", None, None
        try:
            i, count = 0, 0
            while i < len(self.task.phases):
                count += 1
                if count > max_phases:
                    raise RuntimeError(f"task {self.task.name!r}: more than {max_phases} phases (a goto loop?)")
                rec = self._run_phase(self.phases[i], i)
                kind = rec.outcome
                if kind == "next":
                    i += 1
                elif kind == "goto":
                    i = self.task.index(self._goto)
                else:
                    status, failure = STATUS_OF[kind], rec.failure
                    if kind in self.task.reactions:
                        for p in self.task.reactions[kind]:
                            if self._run_phase(p, self.task.index(p.name)).outcome == "abort":
                                break
                    break
        except Exception:
            status, failure, error = "error", "exception", traceback.format_exc(limit=4)
            if self._current is not None:
                self.records.append(dataclasses.replace(self._current, t_end=self.k * self.dt,
                                                        ended_by="exception", outcome="error"))
        return RunResult(self.task.name, status, failure, error, self.records, ctx.results, self.log,
                         self.snapshots, self.k * self.dt, time.perf_counter() - wall)

    _current: PhaseRecord | None = None
    _goto: str | None = None

    def _run_phase(self, phase: Phase, index: int) -> PhaseRecord:
        plant, ctx, step, log, dt = self.plant, self.ctx, self.step, self.log, self.dt
        k0 = self.k
        self._current = PhaseRecord(phase.name, index, sorted(phase.tags), k0 * dt, k0 * dt, "", "")
        for hook in phase.on_enter:
            hook(ctx)
        guards = [(g, g.make(ctx)) for g in phase.guards + self.task.always]
        n_max = max(1, int(round(phase.timeout / dt)))
        hic = phase.reference.mode == "hic"
        ref = ctx.ref  # the reference buffer: the block writes it in place, anchors read the last one
        if not hic:
            ref[:] = np.nan
        on_tick = phase.on_tick
        read, apply, advance = plant.read, plant.apply, plant.step
        d = step.diag
        ws_F, x = d.ws_F, d.x  # live views of the diagnostics (refreshed by step.read)
        if getattr(plant, "c_truth", False):  # the truth's head written by C into the row (hicgen/sim/cplant.c)
            rec, truth = log.record_plant_c, None
        elif hasattr(plant, "truth_parts"):  # the plant gives its truth as the log row takes it (no Truth per tick)
            rec, truth = log.record_plant, None
        else:
            rec, truth = log.record, plant.truth
        fired = None
        k = 0
        m = read()
        ctx.t, ctx.m = k0 * dt, m
        tick = phase.reference.start(ctx, m)
        # the same tick with its controller step to its physics steps in one C call (TwinPlant.fused_tick), where
        # the plant has it and the reference is the runtime's own buffer (the C reads it there)
        fused = plant.fused_tick(step, log) if hasattr(plant, "fused_tick") and ref is step.fast.ref else None
        fq, fw = step.fast.q, step.fast.w
        while True:
            t = k * dt
            if fused is not None:
                if hic:
                    tick(t, m, ctx, ref)
                    fw[:] = m.w_meas
                fq[:] = m.q
                fused(hic, index)
            else:
                if hic:
                    tick(t, m, ctx, ref)
                    tau, st = step.hic(m.q, m.w_meas, ref)
                else:
                    tau, st = step.approach(m.q)
                step.read()
                apply(tau)
                if truth is None:
                    rec(index, m, tau, st, d.latched, ws_F, x, ref, plant)
                else:
                    rec(index, m, tau, st, d, ref, truth())
                advance()
            for h in on_tick:
                h(t, m, ctx)
            k += 1
            for g, pred in guards:
                if pred(t, m, ctx):
                    fired = g
                    break
            if fired is not None or k >= n_max:
                break
            m = read()
            ctx.t, ctx.m = (k0 + k) * dt, m
        self.k = k0 + k
        outcome = fired.outcome if fired else phase.on_timeout
        self._goto = outcome.target
        for hook in phase.on_exit:
            hook(ctx)
        rec = dataclasses.replace(self._current, t_end=self.k * dt, ended_by=fired.name if fired else "timeout",
                                  outcome=outcome.kind, failure=outcome.failure)
        self.records.append(rec)
        self._current = None
        if hasattr(plant, "snapshot"):
            self.snapshots[phase.name] = plant.snapshot()
        if self.progress:
            self.progress(rec)
        return rec
