"""`make demo`: the whole task (calibration -> approach -> touch -> press -> drag -> lift) on the MuJoCo
twin with the generated controller, over several sensor-noise seeds; writes summary.json, plots and a
picture to out/demo/. A failed run still writes its log and the gates it reached."""

from __future__ import annotations

import dataclasses
import json
import os
import time
import traceback
from pathlib import Path

import numpy as np

from hicgen.config import RobotConfig
from hicgen.controller import Controller
from hicgen.sim import twin
from hicgen.sim.loop import LoopParams
from hicgen.sim.metrics import combine, task_metrics
from hicgen.sim.scenarios import Task, TaskParams


def run_seed(cfg: RobotConfig, ctrl: Controller, seed: int, task: TaskParams, loop: LoopParams,
             calibrate: bool = True) -> tuple[Task, dict, dict, str | None]:
    """One run; returns (task, metrics, gates, error) and never raises for a failure of the run itself."""
    t = Task(cfg, ctrl, task, dataclasses.replace(loop, seed=seed))
    error = None
    wall = time.perf_counter()
    try:
        t.run(calibrate=calibrate)
    except Exception:  # the log so far is kept; the gates say what was not reached
        error = traceback.format_exc(limit=3)
    wall = time.perf_counter() - wall
    metrics, gates = task_metrics(t.sim, task, t.results)
    metrics["sim_time_s"], metrics["wall_time_s"] = t.sim.t, wall
    metrics["realtime_factor"] = t.sim.t / wall if wall > 0 else float("nan")
    if error:
        gates["no_exception"] = {"value": 1.0, "limit": 0.0, "bound": "max", "pass": False}
        metrics["error"] = error
    return t, metrics, gates, error


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return x


# The seed's real-robot rate: physics at 3 kHz, the controller every 10th step with zero-order hold;
# the velocity filter keeps its ~3-4 ms time constant dt (1 - alpha) / alpha.
LOOP_300HZ = LoopParams(control_hz=300.0, scene=twin.SceneParams(timestep=1.0 / 3000.0))


def run_demo(cfg: RobotConfig, ctrl: Controller, out: Path, seeds=(0, 1, 2, 3, 4), task: TaskParams = TaskParams(),
             loop: LoopParams = LoopParams(), render: bool = True, plots: bool = True,
             also_300hz: bool = False, params: dict | None = None) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs, first = [], None
    if params is not None:
        loop = dataclasses.replace(loop, base_params=params)
    for seed in seeds:
        t, metrics, gates, error = run_seed(cfg, ctrl, seed, task, loop)
        arrays = t.sim.arrays()
        np.savez_compressed(out / f"log_seed{seed}.npz", **{k: v for k, v in arrays.items() if k != "phase"},
                            phase=np.array(arrays["phase"], dtype=str))
        runs.append(dict(seed=seed, metrics=metrics, gates=gates))
        first = first or t
        print(f"seed {seed}: {sum(g['pass'] for g in gates.values())}/{len(gates)} gates pass, "
              f"{metrics['sim_time_s']:.1f} s simulated in {metrics['wall_time_s']:.1f} s"
              + (f"\n{error}" if error else ""))
    gates = combine([r["gates"] for r in runs])
    rate_300 = None
    if also_300hz:
        t300, m300, g300, err300 = run_seed(cfg, ctrl, seeds[0], task,
                                            dataclasses.replace(LOOP_300HZ, base_params=loop.base_params))
        rate_300 = dict(seed=seeds[0], control_hz=300.0, metrics=m300, gates=g300)
        print(f"300 Hz, seed {seeds[0]}: {sum(g['pass'] for g in g300.values())}/{len(g300)} gates pass"
              + (f"\n{err300}" if err300 else ""))
    summary = dict(robot=cfg.name, seeds=list(seeds), control_hz=loop.control_hz, task=dataclasses.asdict(task),
                   controller_params={k: v.tolist() for k, v in first.sim.runtime.params.items()},
                   scene=dataclasses.asdict(loop.scene), sensor=dataclasses.asdict(loop.sensor),
                   phases=first.sim.phases, runs=runs, gates=gates, run_300hz=rate_300,
                   passed=all(g["pass"] for g in gates.values())
                   and (rate_300 is None or all(g["pass"] for g in rate_300["gates"].values())))
    if plots:
        from hicgen.sim.plots import write_plots

        summary["plots"] = write_plots(first, out)
    if render:
        from hicgen.sim.render import render_snapshots

        summary["pictures"] = render_snapshots(first, out)
    (out / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    return summary


def print_summary(summary: dict, out: Path = Path("out/demo")) -> None:
    print(f"\n{'gate':34s} {'worst over seeds':>18s} {'limit':>10s}  result")
    for name, g in summary["gates"].items():
        rel = "<=" if g["bound"] == "max" else ">="
        print(f"{name:34s} {g['value']:18.4g} {rel} {g['limit']:7.4g}  {'PASS' if g['pass'] else 'FAIL'}")
    if summary.get("run_300hz"):
        failed = [k for k, g in summary["run_300hz"]["gates"].items() if not g["pass"]]
        print(f"{'same task at 300 Hz (zero-order hold)':34s} {'all gates pass' if not failed else 'FAIL: ' + ', '.join(failed)}")
    pics = summary.get("pictures", {})
    if pics.get("note"):
        print(pics["note"])
    print(f"\n{'ALL GATES PASS' if summary['passed'] else 'SOME GATES FAIL'} "
          f"({len(summary['seeds'])} seeds); see {os.fspath(Path(out) / 'summary.json')}")
