"""The demo loop's cost per run: every job of `make demo` (hicgen.tasks.demo.jobs: the seeds at 1 kHz, the
300 Hz run, the wipe) run in this one process in turn, CPU and wall time per run and the real-time factors;
optionally every log compared column by column with the logs of another run (same gate values: identical logs;
"bytes identical": every array's dtype, shape and bytes, so -0.0 against 0.0 counts too).

    .venv/bin/python bench/demo_loop.py --out out/bench/demo_loop [--compare out/demo] [--opt "-O2 -march=x86-64-v3"]
    .venv/bin/python bench/demo_loop.py --tree /path/to/an/older/checkout --out /tmp/old   # the same jobs, older code

One process, no plots, no pictures: the loop only (what issue 11's "demo loop" and issue 13's per-tick logging
are about). CPU time is the figure a shared machine moves least; wall time is printed beside it.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="hicgen/robots/lwr4plus/robot.toml")
    ap.add_argument("--out", default="out/bench/demo_loop", help="logs of the runs (log_<label>.npz)")
    ap.add_argument("--compare", default=None, help="a folder of logs of the same jobs: columns compared")
    ap.add_argument("--opt", default=None, help="compile flags of the controller library (default: build.py's)")
    ap.add_argument("--only", default=None, help="comma-separated job labels (seed0, seed0_300hz, wipe_seed0, ...)")
    ap.add_argument("--tree", default=None, help="import hicgen from this checkout instead (before/after)")
    args = ap.parse_args(argv)
    tree = Path(args.tree).resolve() if args.tree else ROOT
    sys.path.insert(0, str(tree))
    os.environ.setdefault("HICGEN_BUILD_DIR", str(ROOT / "build"))  # an older tree reuses this build folder
    import numpy as np

    from hicgen.controller import load_controller
    from hicgen.sim.plant import PlantParams
    from hicgen.tasks import demo
    from hicgen.tasks.experiment import run_one
    from hicgen.tasks.geometry import scene_of_geometry
    from hicgen.tasks.setup import Setup

    config = Path(args.config) if Path(args.config).is_absolute() else tree / args.config
    from hicgen.robot import Robot

    cfg = Robot.load(config).cfg
    kw = {"opt": tuple(args.opt.split())} if args.opt else {}
    ctrl = load_controller(tree / "generated" / cfg.name, config=config, **kw)
    setup = Setup.build(cfg, ctrl)
    jobs = demo.jobs((0, 1, 2, 3, 4), cfg.task.drag, PlantParams(scene=scene_of_geometry(cfg.task.geometry)), {},
                     True, cfg.task.wipe, plots=False, render=False)
    out = Path(args.out) if Path(args.out).is_absolute() else ROOT / args.out
    out.mkdir(parents=True, exist_ok=True)
    only = set(args.only.split(",")) if args.only else None
    rows = []
    print(f"hicgen from {tree}; load average {os.getloadavg()[0]:.2f}; library flags {args.opt or 'default'}", flush=True)
    for job in jobs:
        if only and job.label not in only:
            continue
        c, t = time.process_time(), time.perf_counter()
        o = run_one(setup, job.spec)
        cpu, wall = time.process_time() - c, time.perf_counter() - t
        t = time.perf_counter()
        path = o.save_log(out / f"log_{job.label}.npz")
        save = time.perf_counter() - t  # inside the demo's run interval too (hicgen.tasks.demo.run_job)
        row = dict(label=job.label, sim_s=o.result.sim_time, cpu_s=cpu, wall_s=wall, run_wall_s=o.result.wall_time,
                   save_s=save, job_s=wall + save, realtime_per_cpu_s=o.result.sim_time / cpu,
                   realtime=o.result.realtime_factor, realtime_job=o.result.sim_time / (wall + save), passed=o.passed)
        if args.compare:
            a, b = np.load(path), np.load(Path(args.compare) / f"log_{job.label}.npz")
            row["columns_differing"] = [k for k in b.files if k != "meta" and (
                k not in a.files or not np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"))]
            row["meta_equal"] = json.loads(str(a["meta"])) == json.loads(str(b["meta"]))
            # bit for bit: same names in the same order, dtype, shape and bytes (-0.0 vs 0.0, NaN payloads)
            row["bytes_identical"] = a.files == b.files and all(
                a[k].dtype == b[k].dtype and a[k].shape == b[k].shape and a[k].tobytes() == b[k].tobytes() for k in b.files)
        rows.append(row)
        print(f"{job.label:12s} {row['sim_s']:5.2f} s simulated: CPU {cpu:5.2f} s ({row['realtime_per_cpu_s']:4.1f}x), "
              f"run wall {row['run_wall_s']:5.2f} s ({row['realtime']:4.1f}x real time), job wall with the plan, gates "
              f"and the log saved {row['job_s']:5.2f} s ({row['realtime_job']:4.1f}x; save {save:4.2f} s), gates pass {o.passed}"
              + (f", columns differing from {args.compare}: {row['columns_differing']}, meta equal {row['meta_equal']}, "
                 f"bytes identical {row['bytes_identical']}" if args.compare else ""), flush=True)
    if rows:
        sim, job = sum(r["sim_s"] for r in rows), sum(r["job_s"] for r in rows)
        print(f"total {sim:.1f} s simulated in {job:.1f} s of jobs ({sim / job:.1f}x in one process)", flush=True)
    (out / "demo_loop.json").write_text(json.dumps(dict(tree=str(tree), opt=args.opt, runs=rows), indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
