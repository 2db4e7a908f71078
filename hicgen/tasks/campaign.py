"""`make campaign` (issue 10): drag_to_edge under randomized perturbations the controller is not told
about (hicgen.tasks.faults: ranges, draws, realization), seeds in parallel on the cores
(multiprocessing, fork, as tasks/demo.py), each run classified from ground truth (hicgen.tasks.outcome);
writes out/campaign/summary.json (per run: perturbation values, outcome, cause, gates; per kind: counts
per class and the success rate; totals), a table on stdout, and force plots of the worst runs (re-run
from their seeds with the log saved). Exit 1 if any run is UNSAFE, or a kind with >= 20 single runs
succeeds in fewer than 95 %.

Modes: `single` (one perturbation kind per run, runs_per_kind runs of each) and `mixed` (2..5 kinds at
once). The task starts calibrated: theta_ft is the configured (nominal) hand's true payload, so a
payload error is a true hand that differs from the calibrated one (the F/T calibration itself is
gated by `make demo`)."""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

from hicgen.sim.plant import PlantParams, TwinPlant
from hicgen.tasks import faults
from hicgen.tasks.experiment import RunSpec, dumps, jsonable, run_one
from hicgen.tasks.geometry import scene_of_geometry
from hicgen.tasks.outcome import CLASSES, classify
from hicgen.tasks.setup import Setup

SUCCESS_MIN, RUNS_FOR_CRITERION = 0.95, 20
SCALING = ("Runs are independent (a seed and its draws): throughput grows linearly with processes up to the "
           "core count (this machine: {cores}), and across machines by splitting the job list. Beyond that, a "
           "batch simulator (MuJoCo MJX / MuJoCo Warp) stepping hundreds of twins in lockstep with the generated "
           "controller called once per batch tick (a batched C step over an array of runtime states) would "
           "remove the per-run Python loop that costs most of the wall time now (~{rtf:.0f}x real time per process).")


@dataclasses.dataclass(frozen=True)
class Base:
    """What every run of a campaign shares: the task, the scene the geometry describes, the controller
    overrides (the calibrated payload), and the timing the draws need."""

    params: object
    plant: PlantParams
    controller: dict
    timing: faults.Timing


@dataclasses.dataclass(frozen=True)
class Job:
    label: str
    mode: str             # "single" | "mixed" | "nominal"
    draws: tuple          # of faults.draw dicts
    seed: int             # sensor noise and planning randomness
    save: bool = False    # keep the log (the worst runs' re-runs)


_SETUP: Setup | None = None  # set before the pool forks
_BASE: Base | None = None


def nominal_theta(cfg, scene) -> list[float]:
    """theta_ft of the configured hand (mass, mass x CoM, sensor bias): what a calibration of the
    nominal twin gives."""
    s = TwinPlant(cfg, PlantParams(scene=scene)).static_truth()
    return np.r_[s["payload_mass"], s["payload_mass"] * np.asarray(s["payload_com"]), s["sensor_bias"]].tolist()


def spec_of(job: Job, base: Base) -> tuple[RunSpec, list]:
    scene, hooks = faults.realize(list(job.draws))
    plant = dataclasses.replace(base.plant, scene=dataclasses.replace(base.plant.scene, **scene),
                                perturbations=tuple(hooks))
    return RunSpec("drag_to_edge", base.params, plant, dict(base.controller), job.seed), hooks


def run_job(job: Job, out: Path | None = None) -> dict:
    """One run: perturbations realized, the task run, its class from truth; a compact record."""
    spec, hooks = spec_of(job, _BASE)
    armed = [h for h in hooks if isinstance(h, faults.AfterPhase)]

    def progress(rec):
        for h in armed:
            h.arm(rec)

    o = run_one(_SETUP, spec, progress)
    c = classify(o.view, o.gates, o.result.error if o.result else None, _SETUP.ctrl.decode_status)
    log = None
    if job.save and out is not None and o.result is not None:
        log = o.save_log(out / f"log_{job.label}.npz").name
    m = o.metrics
    rec = dict(label=job.label, mode=job.mode, kinds=[d["kind"] for d in job.draws], draws=list(job.draws),
               seed=job.seed, outcome=c.outcome, cause=c.cause, unsafe=c.unsafe, failed_gates=c.failed_gates,
               latched=c.latched, peak_force_ratio=c.peak_force_ratio, status=m.get("status"),
               failure=m.get("failure"), ended_by={r.name: r.ended_by for r in o.result.records} if o.result else {},
               phases={r.name: [r.t_start, r.t_end] for r in o.result.records} if o.result else {},
               armed_at={h.inner.__class__.__name__: h.armed_at for h in armed},
               gates={k: dict(value=g["value"], limit=g["limit"], bound=g["bound"], **{"pass": g["pass"]})
                      for k, g in o.gates.items()},
               sim_time_s=m.get("sim_time_s"), wall_time_s=m.get("wall_time_total_s"), log=log)
    print(f"[{job.label}] {c.outcome}{': ' + c.cause if c.cause else ''} "
          f"({', '.join(faults.describe(d) for d in job.draws) or 'nominal'})", flush=True)
    return jsonable(rec)


def _worker(args):
    return run_job(*args)


def run_jobs(job_list: list[Job], out: Path | None, workers: int) -> list[dict]:
    workers = max(1, min(len(job_list), workers))
    if workers <= 1 or "fork" not in mp.get_all_start_methods():
        return [run_job(j, out) for j in job_list]
    with mp.get_context("fork").Pool(workers) as pool:
        return pool.map(_worker, [(j, out) for j in job_list], chunksize=1)


def jobs(kinds, runs_per_kind: int, mixed: int, seed: int, timing: faults.Timing,
         ranges: faults.Ranges = faults.Ranges()) -> list[Job]:
    """single: runs_per_kind runs of each kind; mixed: `mixed` runs of 2..5 kinds; draws seeded by
    (seed, kind, run), sensor noise by the run's index."""
    out = []
    for ki, kind in enumerate(kinds):
        for i in range(runs_per_kind):
            rng = np.random.default_rng([seed, faults.KINDS.index(kind), i])
            out.append(Job(f"{kind}_{i}", "single", (faults.draw(kind, rng, timing, ranges),), 0))
    for i in range(mixed):
        rng = np.random.default_rng([seed, 1000, i])
        out.append(Job(f"mixed_{i}", "mixed", tuple(faults.draw_mixed(rng, timing, ranges)), 0))
    return [dataclasses.replace(j, seed=seed * 100_000 + n) for n, j in enumerate(out)]


def severity(r: dict) -> tuple:
    """Worst first: class (UNSAFE, safe stop, degraded, success), then the peak force ratio."""
    ratio = r["peak_force_ratio"] if r["peak_force_ratio"] is not None else 0.0
    return (-CLASSES.index(r["outcome"]), -ratio)


def tally(rows: list[dict]) -> dict:
    counts = {c: sum(r["outcome"] == c for r in rows) for c in CLASSES}
    ratios = [r["peak_force_ratio"] for r in rows if r["peak_force_ratio"] is not None]
    return dict(runs=len(rows), **counts, success_rate=counts["success"] / len(rows) if rows else None,
                peak_force_ratio_max=max(ratios) if ratios else None)


def summarize(runs: list[dict], nominal: dict, kinds, base: Base, wall: float, workers: int, seed: int) -> dict:
    single = [r for r in runs if r["mode"] == "single"]
    mixed = [r for r in runs if r["mode"] == "mixed"]
    per_kind = {k: tally([r for r in single if r["kinds"] == [k]]) for k in kinds}
    per_kind = {k: v for k, v in per_kind.items() if v["runs"]}
    mixed_by_kind = {k: tally([r for r in mixed if k in r["kinds"]]) for k in faults.KINDS}
    short = {k: v["success_rate"] for k, v in per_kind.items()
             if v["runs"] >= RUNS_FOR_CRITERION and v["success_rate"] < SUCCESS_MIN}
    unnamed = [r["label"] for r in runs if r["outcome"] != "success" and not r["cause"]]
    totals = tally(runs)
    sim = sum(r["sim_time_s"] or 0.0 for r in runs)
    per_run = [r["wall_time_s"] for r in runs if r["wall_time_s"]]
    criteria = dict(runs=totals["runs"], unsafe=totals["UNSAFE"],
                    single_success_rate_min=min((v["success_rate"] for v in per_kind.values()), default=None),
                    kinds_below_95pct=short, non_success_unnamed=unnamed,
                    passed=totals["UNSAFE"] == 0 and not short and not unnamed)
    rtf = sim / max(sum(per_run), 1e-9)
    return dict(task="drag_to_edge", seed=seed, ranges=faults.Ranges(), params=base.params, scene=base.plant.scene,
                controller_overrides=base.controller, timing_of_draws=base.timing, nominal=nominal,
                per_kind=per_kind, mixed=tally(mixed) if mixed else None, mixed_by_kind=mixed_by_kind if mixed else None,
                totals=totals, criteria=criteria,
                non_success=[dict(label=r["label"], outcome=r["outcome"], cause=r["cause"],
                                  draws=[faults.describe(d) for d in r["draws"]]) for r in sorted(runs, key=severity)
                             if r["outcome"] != "success"],
                timing=dict(wall_s=wall, processes=workers, runs=len(runs), simulated_s=sim,
                            wall_per_run_s=float(np.mean(per_run)) if per_run else None,
                            runs_per_minute=60.0 * len(runs) / wall, realtime_factor_per_process=rtf),
                scaling=SCALING.format(cores=os.cpu_count(), rtf=rtf), runs=runs)


def plot_worst(runs: list[dict], out: Path, workers: int, n: int) -> list[dict]:
    """Re-run the n worst runs from their seeds with the log saved, and draw their force (true force,
    the damage limit) with the perturbation in the title; the re-run's class is checked against the first."""
    from hicgen.tasks.plots import force_plot
    from hicgen.tasks.runlog import RunLog

    worst = sorted(runs, key=severity)[:n]
    again = run_jobs([Job(r["label"], r["mode"], tuple(r["draws"]), r["seed"], save=True) for r in worst], out, workers)
    files = []
    for i, (r, r2) in enumerate(zip(worst, again)):
        if not r2["log"]:
            continue
        d = RunLog.load(out / r2["log"])
        meta = dict(d.meta, task=f"{r['label']}: {r['outcome']}, {'; '.join(faults.describe(x) for x in r['draws'])}")
        name = force_plot(d, meta, out / f"worst{i}_{r['label']}_force.png")
        files.append(dict(label=r["label"], outcome=r["outcome"], plot=name, log=r2["log"],
                          reproduced=r2["outcome"] == r["outcome"] and r2["cause"] == r["cause"]))
    return files


def run_campaign(cfg, ctrl, out, kinds=faults.KINDS, runs_per_kind: int = 20, mixed: int = 60, seed: int = 0,
                 workers: int | None = None, params=None, plots: int = 4, controller: dict | None = None) -> dict:
    """Every run, the worst runs' plots, summary.json; returns the summary."""
    global _SETUP, _BASE
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    workers = workers or os.cpu_count() or 1
    params = params or cfg.task.drag
    params = dataclasses.replace(params, calibration=dataclasses.replace(params.calibration, enabled=False))
    scene = scene_of_geometry(cfg.task.geometry)
    _SETUP = Setup.build(cfg, ctrl)
    controller = {"theta_ft": nominal_theta(cfg, scene), **(controller or {})}
    _BASE = Base(params, PlantParams(scene=scene), controller, faults.Timing(0.0, {}, len(cfg.q_home)))
    nominal = run_job(Job("nominal", "nominal", (), seed * 100_000 + 99_999))  # its duration: the drift's "run"
    timing = faults.Timing(nominal["sim_time_s"], _phase_spans(params), len(cfg.q_home))
    _BASE = dataclasses.replace(_BASE, timing=timing)
    job_list = jobs(tuple(kinds), runs_per_kind, mixed, seed, timing)
    print(f"{len(job_list)} runs on {min(len(job_list), workers)} processes "
          f"({len(kinds)} kinds x {runs_per_kind} single, {mixed} mixed)", flush=True)
    runs = run_jobs(job_list, None, workers)
    t_runs = time.perf_counter() - wall
    summary = summarize(runs, nominal, kinds, _BASE, t_runs, min(len(job_list), workers), seed)
    summary["worst_plots"] = plot_worst(runs, out, workers, plots) if plots else []
    summary["timing"]["wall_with_plots_s"] = time.perf_counter() - wall
    (out / "summary.json").write_text(dumps(summary))
    return summary


def _phase_spans(params) -> dict:
    """Durations of the phases a dropout may fall in (their timeouts: press hold, drag and its settle)."""
    return {"press": params.hold_time, "drag": params.drag_time + params.drag_settle}


def print_summary(s: dict, out: Path, file=sys.stdout) -> None:
    p = lambda *a: print(*a, file=file)  # noqa: E731
    head = f"{'perturbation (single)':22s} {'runs':>5s} {'success':>8s} {'degraded':>9s} {'safe stop':>10s} " \
           f"{'UNSAFE':>7s} {'rate':>6s} {'peak F/limit':>13s}"
    p("\n" + head)

    def row(name, v):
        rate = "—" if v["success_rate"] is None else f"{100 * v['success_rate']:.0f}%"
        peak = "—" if v["peak_force_ratio_max"] is None else f"{v['peak_force_ratio_max']:.2f}"
        p(f"{name:22s} {v['runs']:5d} {v['success']:8d} {v['degraded']:9d} {v['safe_stop']:10d} {v['UNSAFE']:7d} "
          f"{rate:>6s} {peak:>13s}")

    for k, v in s["per_kind"].items():
        row(k, v)
    if s["mixed"]:
        row("mixed (2-5 kinds)", s["mixed"])
    row("total", s["totals"])
    n = s["nominal"]
    p(f"\nnominal run: {n['outcome']}{': ' + n['cause'] if n['cause'] else ''}")
    if s["non_success"]:
        p(f"\nnot a success ({len(s['non_success'])}):")
        for r in s["non_success"]:
            p(f"  {r['label']:16s} {r['outcome']:9s} {'; '.join(r['draws'])}: {r['cause']}")
    t, c = s["timing"], s["criteria"]
    p(f"\n{t['runs']} runs in {t['wall_s']:.0f} s on {t['processes']} processes ({t['runs_per_minute']:.1f} runs/min, "
      f"{t['realtime_factor_per_process']:.1f}x real time per process); worst runs plotted: "
      + ", ".join(w["plot"] for w in s["worst_plots"]))
    p(f"criteria: {c['runs']} runs, {c['unsafe']} UNSAFE, lowest single-kind success "
      + ("—" if c["single_success_rate_min"] is None else f"{100 * c['single_success_rate_min']:.0f}%")
      + f" (>= {100 * SUCCESS_MIN:.0f}% required of kinds with >= {RUNS_FOR_CRITERION} runs)"
      + (f", below: {', '.join(f'{k} {100 * v:.0f}%' for k, v in c['kinds_below_95pct'].items())}"
         if c["kinds_below_95pct"] else "")
      + f" -> {'PASS' if c['passed'] else 'FAIL'}; see {os.fspath(Path(out) / 'summary.json')}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hicgen.tasks.campaign", description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default=str(Path(__file__).resolve().parents[1] / "robots/lwr4plus/robot.toml"))
    ap.add_argument("--generated", default=None, help="generated folder (default generated/<robot>)")
    ap.add_argument("--out", default="out/campaign")
    ap.add_argument("--mode", choices=("both", "single", "mixed"), default="both")
    ap.add_argument("--runs-per-kind", type=int, default=RUNS_FOR_CRITERION)
    ap.add_argument("--mixed", type=int, default=60, help="mixed runs")
    ap.add_argument("--kinds", default=",".join(faults.KINDS), help="comma-separated kinds of the single mode")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--plots", type=int, default=4, help="worst runs re-run and plotted")
    ap.add_argument("--set", action="append", default=[], metavar="PARAM=V[,V...]",
                    help="a runtime parameter for every run (e.g. F_contact_max=25): what-if campaigns")
    a = ap.parse_args(argv)
    from hicgen.config import ConfigError, load_robot_config
    from hicgen.controller import load_controller

    try:
        cfg = load_robot_config(a.config)
        gen = Path(a.generated) if a.generated else Path(__file__).resolve().parents[2] / "generated" / cfg.name
        ctrl = load_controller(gen, config=cfg.path)
        kinds = tuple(k for k in a.kinds.split(",") if k)
        overrides = {}
        for item in a.set:
            name, _, values = item.partition("=")
            if not values:
                raise ValueError(f"--set {item!r}: expected PARAM=V[,V...]")
            overrides[name.strip()] = [float(x) for x in values.split(",")]
        for k in kinds:
            if k not in faults.KINDS:
                raise ConfigError(f"--kinds: unknown perturbation kind {k!r}; known: {', '.join(faults.KINDS)}")
    except (ConfigError, FileNotFoundError, ValueError) as exc:
        print(f"hicgen campaign: {exc}", file=sys.stderr)
        return 2
    s = run_campaign(cfg, ctrl, a.out, kinds if a.mode != "mixed" else (),
                     a.runs_per_kind if a.mode != "mixed" else 0, a.mixed if a.mode != "single" else 0,
                     a.seed, a.workers, plots=a.plots, controller=overrides)
    print_summary(s, Path(a.out))
    return 0 if s["criteria"]["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
