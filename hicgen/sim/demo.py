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


def run_demo(cfg: RobotConfig, ctrl: Controller, out: Path, seeds=(0, 1, 2, 3, 4), task: TaskParams = TaskParams(),
             loop: LoopParams = LoopParams(), render: bool = True, plots: bool = True) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs, first = [], None
    for seed in seeds:
        t, metrics, gates, error = run_seed(cfg, ctrl, seed, task, loop)
        np.savez_compressed(out / f"log_seed{seed}.npz", **{k: v for k, v in t.sim.arrays().items() if k != "phase"},
                            phase=np.array(t.sim.arrays()["phase"], dtype=str))
        runs.append(dict(seed=seed, metrics=metrics, gates=gates))
        first = first or t
        print(f"seed {seed}: {sum(g['pass'] for g in gates.values())}/{len(gates)} gates pass, "
              f"{metrics['sim_time_s']:.1f} s simulated in {metrics['wall_time_s']:.1f} s"
              + (f"\n{error}" if error else ""))
    gates = combine([r["gates"] for r in runs])
    summary = dict(robot=cfg.name, seeds=list(seeds), control_hz=loop.control_hz, task=dataclasses.asdict(task),
                   controller_params={k: v.tolist() for k, v in first.sim.runtime.params.items()},
                   scene=dataclasses.asdict(loop.scene), sensor=dataclasses.asdict(loop.sensor),
                   phases=first.sim.phases, runs=runs, gates=gates,
                   passed=all(g["pass"] for g in gates.values()))
    if plots:
        from hicgen.sim.plots import write_plots

        summary["plots"] = write_plots(first, out)
    if render:
        from hicgen.sim.render import render_snapshots

        summary["pictures"] = render_snapshots(first, out)
    (out / "summary.json").write_text(json.dumps(_jsonable(summary), indent=2) + "\n")
    return summary


def print_summary(summary: dict) -> None:
    print(f"\n{'gate':34s} {'worst over seeds':>18s} {'limit':>10s}  result")
    for name, g in summary["gates"].items():
        rel = "<=" if g["bound"] == "max" else ">="
        print(f"{name:34s} {g['value']:18.4g} {rel} {g['limit']:7.4g}  {'PASS' if g['pass'] else 'FAIL'}")
    pics = summary.get("pictures", {})
    if pics.get("note"):
        print(pics["note"])
    print(f"\n{'ALL GATES PASS' if summary['passed'] else 'SOME GATES FAIL'} "
          f"({len(summary['seeds'])} seeds); see {os.fspath(Path('out/demo') / 'summary.json')}")
