"""`make demo`: drag_to_edge on the MuJoCo twin with the generated controller over several noise
seeds at 1 kHz, the same task at 300 Hz, and the wipe task; runs in parallel across the cores
(multiprocessing, fork), prints progress per run and phase, writes summary.json (which gates failed),
one log per run, plots and a picture to out/demo/ (drawn in the workers from the saved logs once every
run is done, so the runs pack on the cores). A failed run still writes its log and summary; `passed` is
false when any gate of any run fails (the CLI then exits non-zero).
The CLI renders the first seed's video after the runs, in parts over the cores (hicgen.sim.replay): rendered
in a worker during the runs (tried), it slowed the runs beside it from ~11x to ~3.7x real time and `make demo`
was no faster."""

from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

from hicgen.sim import twin
from hicgen.sim.plant import PlantParams
from hicgen.tasks.experiment import RunSpec, dumps, jsonable, run_one
from hicgen.tasks.geometry import scene_of_geometry
from hicgen.tasks.gates import combine
from hicgen.tasks.params import DragToEdgeParams, WipeParams
from hicgen.tasks.setup import Setup

# The seed's real-robot rate: physics at 3 kHz, the controller every 10th step with zero-order hold;
# the velocity observer's bandwidth is set in Hz, so the controller's configuration is unchanged.
PLANT_300HZ = PlantParams(control_hz=300.0, scene=twin.SceneParams(timestep=1.0 / 3000.0))
CONTROLLER_300HZ: dict = {}

_SETUP: Setup | None = None  # set before the worker pool forks

# What `hicgen demo` runs; None: the config's [task] table (drag, wipe) and its geometry's scene.
DEMO_PARAMS: DragToEdgeParams | None = None
DEMO_WIPE: WipeParams | None | str = "config"
DEMO_300HZ = True


@dataclasses.dataclass(frozen=True)
class Job:
    label: str            # log_<label>.npz
    group: str            # "seeds" (combined into the headline gates), "300hz", "wipe"
    spec: RunSpec
    plots: tuple[str, ...] = ()   # plots.PLOTS names drawn from this run's log, in the worker
    prefix: str = ""              # of the plot file names
    render: bool = False          # task.png from this run


def jobs(seeds, params, plant, controller, also_300hz: bool, wipe: WipeParams | None, plots: bool = True,
         render: bool = True) -> list[Job]:
    """The demo's runs; the first seed's and the wipe's draw their plots (and the picture) in their worker."""
    from hicgen.tasks.plots import PLOTS

    out = [Job(f"seed{s}", "seeds", RunSpec("drag_to_edge", params, plant, dict(controller), s),
               tuple(PLOTS) if plots and i == 0 else (), "", render and i == 0) for i, s in enumerate(seeds)]
    if also_300hz:
        plant_300 = dataclasses.replace(plant, control_hz=PLANT_300HZ.control_hz,
                                        scene=dataclasses.replace(plant.scene, timestep=PLANT_300HZ.scene.timestep))
        out.append(Job(f"seed{seeds[0]}_300hz", "300hz", RunSpec("drag_to_edge", params, plant_300,
                                                                  {**controller, **CONTROLLER_300HZ}, seeds[0])))
    if wipe is not None:
        out.append(Job(f"wipe_seed{seeds[0]}", "wipe", RunSpec("wipe", wipe, plant, dict(controller), seeds[0]),
                       ("force", "pose_errors") if plots else (), "wipe_"))
    return out


def _progress(label: str):
    def show(rec):
        if rec.name.startswith("calibration ") and rec.ended_by == "timeout":
            return  # one line per calibration pose is noise; the last one is reported with the approach
        print(f"[{label}] {rec.name}: {rec.ended_by} at {rec.t_end:.2f} s"
              + (f" -> {rec.outcome} ({rec.failure})" if rec.failure else ""), flush=True)
    return show


def run_job(job: Job, out: Path) -> dict:
    """One run in a worker: log saved, a small result returned (the log stays on disk); drawn later."""
    t0 = time.monotonic()  # system-wide: comparable between the workers
    o = run_one(_SETUP, job.spec, _progress(job.label))
    path = o.save_log(out / f"log_{job.label}.npz")
    m = o.metrics
    m["run_start_s"], m["run_end_s"] = t0, time.monotonic()
    print(f"[{job.label}] {m.get('status')}{' (' + str(m.get('failure')) + ')' if m.get('failure') else ''}: "
          f"{sum(g['pass'] for g in o.gates.values())}/{len(o.gates)} gates pass, "
          f"{m.get('sim_time_s') or 0:.1f} s simulated in {m.get('wall_time_s') or 0:.1f} s "
          f"({m.get('realtime_factor') or 0:.1f}x real time)"
          + (f"\n{m['error']}" if m.get("error") else ""), flush=True)
    return jsonable(dict(label=job.label, group=job.group, task=job.spec.task, seed=job.spec.seed,
                         control_hz=job.spec.plant.control_hz, log=path.name if path else None,
                         status=m.get("status"), failure=m.get("failure"), gates=o.gates,
                         failed_gates=o.failed_gates, metrics=m, plots=[], pictures=None,
                         gain_design=o.result.results.get("gain_design") if o.result else None))


def draw_job(job: Job, what: str, out: Path) -> dict:
    """The plots ("plots") or the picture ("picture") of a saved run: {"plots"/"pictures", "plot_error", "drawing_s"}."""
    t0 = time.monotonic()
    path = out / f"log_{job.label}.npz"
    res: dict = {}
    if what == "plots":
        from hicgen.tasks.plots import write_plots

        try:
            res["plots"] = write_plots(path, out, prefix=job.prefix, which=job.plots)
        except Exception as exc:  # a plot bug must not lose the runs' summary; it is reported
            print(f"[{job.label}] plots failed: {exc!r}", flush=True)
            res["plot_error"] = repr(exc)
    else:
        res["pictures"] = render_log(_SETUP.cfg, path, out)
    res["drawing_s"] = time.monotonic() - t0
    return jsonable(res)


def _worker(args):
    return run_job(*args)


def _drawer(args):
    return draw_job(*args)


def processes(n_jobs: int, cores: int | None = None) -> int:
    """Worker processes for n_jobs runs of about the same length on `cores` cores: the fewest (at least one a
    core) whose last wave of runs still has a run for every core. 7 runs on 2 cores: 4 processes, waves of 4
    and 3 runs sharing the 2 cores, done in the time of 3.5 runs; 2 processes would leave one core idle
    for the 7th run (4 runs' time)."""
    cores = max(1, cores or os.cpu_count() or 1)
    if n_jobs <= cores:
        return max(1, n_jobs)
    return next(p for p in range(cores, n_jobs + 1) if n_jobs % p == 0 or n_jobs % p >= cores)


def dispatch_order(job_list: list[Job]) -> list[Job]:
    """The runs as handed to the workers: the 300 Hz and wipe runs (the longest per simulated second) first,
    then the seeds, so the last to start are the short ones."""
    return sorted(job_list, key=lambda j: j.group == "seeds")


def run_jobs(setup: Setup, job_list: list[Job], out: Path, workers: int | None = None) -> list[dict]:
    """Every job, in parallel over the cores (fork: the setup is inherited, never pickled): the runs first
    (they pack on the cores: processes(), dispatch_order()), then their plots and pictures (drawn from the
    saved logs). workers: the number of processes (default processes(len(job_list)))."""
    global _SETUP
    _SETUP = setup
    workers = min(len(job_list), workers or processes(len(job_list)))
    def drawings(done):
        return [(j, what, out) for j, r in zip(job_list, done) if r["log"]
                for what, wanted in (("plots", j.plots), ("picture", j.render)) if wanted]

    if workers <= 1 or "fork" not in mp.get_all_start_methods():
        done = [run_job(j, out) for j in job_list]
        draws = drawings(done)
        drawn = [draw_job(*d) for d in draws]
    else:
        with mp.get_context("fork").Pool(workers) as pool:
            order = dispatch_order(job_list)
            by_job = dict(zip((j.label for j in order), pool.map(_worker, [(j, out) for j in order], chunksize=1)))
            done = [by_job[j.label] for j in job_list]
            draws = drawings(done)
            drawn = pool.map(_drawer, draws, chunksize=1)
    by_label = {r["label"]: r for r in done}
    for (j, _, _), res in zip(draws, drawn):
        r = by_label[j.label]
        r["plots"] += res.get("plots", [])
        r["pictures"] = res.get("pictures", r["pictures"])
        if "plot_error" in res:
            r["metrics"]["plot_error"] = res["plot_error"]
        r["metrics"]["drawing_s"] = r["metrics"].get("drawing_s", 0.0) + res["drawing_s"]
    return done


def run_demo(cfg, ctrl, out, seeds=(0, 1, 2, 3, 4), params: DragToEdgeParams | None = None,
             plant: PlantParams | None = None, controller: dict | None = None, also_300hz: bool | None = None,
             wipe: WipeParams | None | str = "default", render: bool = True, plots: bool = True,
             workers: int | None = None) -> dict:
    """Every run, then summary.json; params/also_300hz/wipe default to DEMO_PARAMS/DEMO_300HZ/DEMO_WIPE
    (wipe=None: no wipe run)."""
    params = (DEMO_PARAMS or cfg.task.drag) if params is None else params
    also_300hz = DEMO_300HZ if also_300hz is None else also_300hz
    wipe = DEMO_WIPE if wipe == "default" else wipe
    wipe = cfg.task.wipe if wipe == "config" else wipe
    plant = PlantParams(scene=scene_of_geometry(cfg.task.geometry)) if plant is None else plant
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    wall = time.perf_counter()
    setup = Setup.build(cfg, ctrl)
    job_list = jobs(tuple(seeds), params, plant, controller or {}, also_300hz, wipe, plots, render)
    n_proc = min(len(job_list), workers or processes(len(job_list)))
    print(f"{len(job_list)} runs on {n_proc} processes ({os.cpu_count()} cores): "
          + ", ".join(j.label for j in dispatch_order(job_list)), flush=True)
    runs = run_jobs(setup, job_list, out, workers)
    wall = time.perf_counter() - wall  # runs, their plots and the picture
    by_group = {g: [r for r in runs if r["group"] == g] for g in ("seeds", "300hz", "wipe")}
    gates = combine([r["gates"] for r in by_group["seeds"]])
    groups = {g: dict(gates=combine([r["gates"] for r in rs]), passed=all(not r["failed_gates"] for r in rs))
              for g, rs in by_group.items() if rs}
    failed = sorted({f"{r['label']}: {k}" for r in runs for k in r["failed_gates"]})
    sim = sum(r["metrics"].get("sim_time_s") or 0.0 for r in runs)
    starts = [r["metrics"]["run_start_s"] for r in runs if r["metrics"].get("run_start_s") is not None]
    ends = [r["metrics"]["run_end_s"] for r in runs if r["metrics"].get("run_end_s") is not None]
    loop = max(ends) - min(starts) if starts and ends else wall  # the runs: first start to last end
    summary = dict(
        robot=cfg.name, task="drag_to_edge", seeds=list(seeds), control_hz=plant.control_hz,
        params=params, wipe_params=wipe, scene=plant.scene, sensor=plant.sensor, controller_overrides=controller or {},
        gates=gates, groups=groups, failed_gates=failed, passed=not failed,
        runs=runs,
        timing=dict(wall_s=wall, simulated_s=sim, realtime_factor_overall=sim / wall,
                    loop_wall_s=loop, realtime_factor_loop=sim / loop if loop > 0 else None,
                    drawing_s={r["label"]: r["metrics"].get("drawing_s") for r in runs if r["metrics"].get("drawing_s")},
                    realtime_factor_per_run={r["label"]: r["metrics"].get("realtime_factor") for r in runs},
                    processes=n_proc, cores=os.cpu_count()))
    summary["plots"] = [f for r in runs for f in r.pop("plots")]
    summary["pictures"] = next((r["pictures"] for r in runs if r["pictures"]), {})
    for r in runs:
        r.pop("pictures")
    (out / "summary.json").write_text(dumps(summary))
    return summary


def render_log(cfg, log_path: Path, out: Path, phases=("approach", "press", "drag", "lift")) -> dict:
    """task.png from the phase-end snapshots of a saved run (hicgen.sim.render.task_picture)."""
    from hicgen.sim.render import task_picture
    from hicgen.tasks.runlog import RunLog

    meta = RunLog.load(log_path).meta
    scene = twin.SceneParams(**{k: tuple(v) if isinstance(v, list) else v for k, v in meta["scene"].items()})
    shots = [(f"end of {p}", np.asarray(meta["snapshots"][p])) for p in phases if p in meta["snapshots"]]
    if not shots:
        return {"files": [], "note": "no picture: the run ended before the approach"}
    try:
        model = twin.build_model(cfg, scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
        path = task_picture(model, shots, Path(out) / "task.png",
                            title=f"{cfg.name}: drag to the table edge, seed {meta['seed']}, {meta['control_hz']:g} Hz control")
        return {"files": [Path(path).name]}
    except Exception as exc:  # a picture is not worth failing the demo (no GL backend, ...)
        return {"files": [], "note": f"no picture: {exc!r}"}


def print_summary(summary: dict, out: Path = Path("out/demo"), file=sys.stdout) -> None:
    p = lambda *a: print(*a, file=file)  # noqa: E731
    p(f"\n{'gate (drag_to_edge, 1 kHz)':38s} {'worst over seeds':>16s} {'limit':>11s}  result")
    for name, g in summary["gates"].items():
        rel = "<=" if g["bound"] == "max" else ">="
        val = "—" if g["value"] is None else f"{g['value']:.4g}"
        p(f"{name:38s} {val:>16s} {rel} {g['limit']:8.4g}  {'PASS' if g['pass'] else 'FAIL'}")
    for group, title in (("300hz", "same task at 300 Hz (zero-order hold)"), ("wipe", "wipe task")):
        if group in summary["groups"]:
            bad = [k for k, g in summary["groups"][group]["gates"].items() if not g["pass"]]
            p(f"{title:38s} {'all gates pass' if not bad else 'FAIL: ' + ', '.join(bad)}")
    designs = [(r["label"], r["gain_design"]) for r in summary["runs"] if r.get("gain_design")]
    if designs:  # the force-loop design at the touch (hicgen.tasks.gain_design), per run
        p("\ngain design at the touch: k_e (N/m), m (kg), Lambda_n (kg) -> w_n (rad/s, bound), zeta, K_f, B_f, F/T cut-off")
        for label, d in designs:
            if not d.get("resolved", True):
                p(f"  {label:14s} not designed: {d.get('note', 'identification unresolved')} (configured gains kept)")
                continue
            cut = d["ft_cutoff_hz_used"] or "off"
            p(f"  {label:14s} k_e {d['k_e']:8.0f}  m {d['m']:.3f}  Lambda_n {d['Lambda_n']:5.2f} -> w_n {d['omega_n']:5.1f} "
              f"({d['binding']}), zeta {d['zeta']:.2f}, K_f {d['K_f']:.4f}, B_f {d['B_f']:.1f}, cut-off {cut}")
    t = summary["timing"]
    p(f"\n{t['simulated_s']:.0f} s simulated by runs on {t['processes']} processes in {t['loop_wall_s']:.1f} s "
      f"(first run start to last run end): {t['realtime_factor_loop']:.1f}x real time; per run "
      + ", ".join(f"{k} {v:.1f}x" for k, v in t["realtime_factor_per_run"].items() if v)
      + f". With the plots and the picture drawn in the workers: {t['wall_s']:.1f} s "
      f"({t['realtime_factor_overall']:.1f}x)"
      + (f"; drawing {', '.join(f'{k} {v:.1f} s' for k, v in t['drawing_s'].items())}" if t.get("drawing_s") else "") + ".")
    pics = summary.get("pictures", {})
    if pics.get("note"):
        p(pics["note"])
    if summary["failed_gates"]:
        p("FAILED: " + "; ".join(summary["failed_gates"]))
    p(f"{'ALL GATES PASS' if summary['passed'] else 'SOME GATES FAIL'} ({len(summary['seeds'])} seeds); "
      f"see {os.fspath(Path(out) / 'summary.json')}")
