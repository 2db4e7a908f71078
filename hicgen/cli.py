"""hicgen command line: export, generate, inspect, demo, scenarios, replay, view.

Every error is one line naming the file, field, frame or parameter (exit code 2); a run whose gates
fail exits with 1. Default paths are relative to the repository, not the current directory."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hicgen.config import ConfigError

ROOT = Path(__file__).resolve().parents[1]
EXPORTER = ROOT / "build/exporter/hicgen-export"


def _robot(args):
    from hicgen.robot import Robot

    return Robot.load(args.config)


def _export(args) -> int:
    from hicgen.artifacts import ensure_primitives

    robot = _robot(args)
    out, key = ensure_primitives(robot, Path(args.exporter))
    print(f"primitives of {robot.cfg.name}: {out} (content key {key})")
    return 0


def _generate(args) -> int:
    from hicgen.artifacts import ensure_primitives
    from hicgen.codegen.generate import generate

    robot = _robot(args)
    prims, key = ensure_primitives(robot, Path(args.exporter))
    out = Path(args.out) if args.out else ROOT / "generated" / robot.cfg.name
    manifest = generate(robot, prims, out, key)
    counts = ", ".join(f"{k} {v['n_instructions']}" for k, v in manifest["functions"].items())
    print(f"generated {out} ({len(manifest['files']) + 1} files, build id {manifest['build_id']}); "
          f"SX instructions: {counts}")
    return 0


def _home(args) -> int:
    """A tool-down posture above the configured object, by IK within the joint limits: a q_home line."""
    import numpy as np

    from hicgen.ik import IKSolver
    from hicgen.tasks.geometry import Rz

    robot = _robot(args)
    g = robot.cfg.task.geometry
    ik = IKSolver(robot.model, robot.cfg.frames.end_effector, robot.ws)
    start = robot.q_home if robot.cfg.q_home is not None else 0.5 * (robot.q_lower + robot.q_upper)
    q = ik.solve(np.r_[g.object_xy_ws, args.height], Rz(g.tool_yaw), start, np.random.default_rng(0), n_seeds=64,
                 margin=0.2)
    print(f"# tool down {args.height} m above the object at ws {tuple(g.object_xy_ws)}, yaw {g.tool_yaw} rad, "
          f">= 0.2 rad inside the joint limits")
    print("q_home = [" + ", ".join(f"{v:.4f}" for v in q) + "]")
    return 0


def _inspect(args) -> int:
    from hicgen.artifacts import ensure_primitives
    from hicgen.inspect import block_table, report

    robot = _robot(args)
    prims, _ = ensure_primitives(robot, Path(args.exporter))
    print(f"{'block':16s} {'shape':>6s} {'nnz':>5s} {'SX before':>10s} {'after cse':>10s}  inputs")
    for r in block_table(robot, prims):
        print(f"{r['block']:16s} {r['shape']:>6s} {r['nnz']:5d} {r['n_before']:10d} {r['n_after']:10d}  {', '.join(r['inputs'])}")
    report(robot, prims, Path(args.report))
    print(f"derivation report: {args.report}")
    return 0


def _controller(args):
    """The generated controller of the config (--generated, default generated/<robot>), checked
    against the config: a compile-time change is refused with the command that fixes it."""
    from hicgen.config import load_robot_config
    from hicgen.controller import load_controller

    cfg = load_robot_config(args.config)
    gen = Path(args.generated) if args.generated else ROOT / "generated" / cfg.name
    return load_controller(gen, config=cfg.path)


def _demo(args) -> int:
    from hicgen.tasks.demo import print_summary, run_demo

    ctrl = _controller(args)
    out = Path(args.out) if args.out else ROOT / "out" / "demo"
    summary = run_demo(ctrl.robot.cfg, ctrl, out, seeds=tuple(range(args.seeds)), render=not args.no_render)
    if not args.no_render and args.seeds:
        from hicgen.tasks.experiment import dumps

        summary["video"] = _video(ctrl.robot.cfg, out / "log_seed0.npz", out / "task.mp4")
        (out / "summary.json").write_text(dumps(summary))  # with the video's outcome
    print_summary(summary, out)
    if "error" in summary.get("video", {}):
        print(f"FAILED: the video did not render ({summary['video']['error']}); the logs and summary are written")
    return demo_exit_code(summary)


def demo_exit_code(summary: dict) -> int:
    """1 when a gate failed or the video failed to render (a missing GL backend or ffmpeg is a note, not a
    failure); the summary and the logs are written either way."""
    return 0 if summary["passed"] and "error" not in summary.get("video", {}) else 1


def _video(cfg, log: Path, video: Path, **kw) -> dict:
    """The run's video (hicgen.sim.replay): {"file", ...}; a missing GL backend or ffmpeg is {"note"}, any other
    failure {"error"} (printed; `hicgen demo` then exits 1)."""
    from hicgen.sim.render import NoRenderer
    from hicgen.sim.replay import NoEncoder, replay
    from hicgen.tasks.geometry import scene_of_geometry

    try:
        r = replay(cfg, log, video, scene=scene_of_geometry(cfg.task.geometry), **{"fps": 15.0, "size": (360, 640), **kw})
        print(f"video: {video} ({r['frames']} frames, rendered in {r['render_s']:.0f} s on {r['workers']} process(es))")
        return {"file": video.name, **r}
    except (NoRenderer, NoEncoder) as exc:
        print(f"no video: {exc}")
        return {"note": f"no video: {exc}"}
    except Exception as exc:  # noqa: BLE001  (reported, and the demo fails: a broken render is a defect)
        print(f"video FAILED: {type(exc).__name__}: {exc}")
        return {"error": f"{type(exc).__name__}: {exc}"}


def _replay(args) -> int:
    from hicgen.config import load_robot_config

    r = _video(load_robot_config(args.config), Path(args.log), Path(args.video), fps=args.fps,
               size=tuple(args.size), workers=args.workers)
    return 0 if "file" in r else 1


def _view(args) -> int:
    from hicgen.robot import Robot
    from hicgen.sim.render import view
    from hicgen.tasks.geometry import scene_of_geometry

    robot = Robot.load(args.config)
    try:
        view(robot.cfg, scene_of_geometry(robot.cfg.task.geometry), q=robot.q_home)
    except RuntimeError as exc:
        print(f"hicgen: error: {exc}", file=sys.stderr)
        return 2
    return 0


def _scenarios(args) -> int:
    from hicgen.tasks.seed_scenarios import run

    ctrl = _controller(args)
    out = Path(args.out) if args.out else ROOT / "out" / "scenarios"
    rows = run(ctrl.robot.cfg, ctrl, out)
    print(f"wrote {out}/scenarios.json")
    unexpected = [r["scenario"] for r in rows if not r["as_expected"]]
    if unexpected:
        print(f"hicgen: scenarios whose failed gates differ from their expectation: {'; '.join(unexpected)}",
              file=sys.stderr)
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hicgen", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("export", help="run the Pinocchio<casadi::SX> exporter (content-addressed, reused)")
    p.add_argument("--config", required=True)
    p.add_argument("--exporter", default=str(EXPORTER))
    p.set_defaults(func=_export)

    p = sub.add_parser("generate", help="derive the law and generate the C controller")
    p.add_argument("--config", required=True)
    p.add_argument("--out", default=None, help="output folder (default generated/<robot>)")
    p.add_argument("--exporter", default=str(EXPORTER))
    p.set_defaults(func=_generate)

    p = sub.add_parser("home", help="print a q_home for robot.toml: tool down above the object, by IK")
    p.add_argument("--config", required=True)
    p.add_argument("--height", type=float, default=0.25, help="E above the table top (m)")
    p.set_defaults(func=_home)

    p = sub.add_parser("inspect", help="blocks of the derivation and a report checked against the reference")
    p.add_argument("--config", required=True)
    p.add_argument("--exporter", default=str(EXPORTER))
    p.add_argument("--report", default=str(ROOT / "out/inspect/derivation.md"))
    p.set_defaults(func=_inspect)

    for name, func, text in (("demo", _demo, "the MuJoCo task end to end, headless; writes plots and summary.json"),
                             ("scenarios", _scenarios, "the seed's force-control scenarios and gains, pad vs foam")):
        p = sub.add_parser(name, help=text)
        p.add_argument("--config", required=True)
        p.add_argument("--generated", default=None, help="generated controller folder (default generated/<robot>)")
        p.add_argument("--out", default=None)
        if name == "demo":
            p.add_argument("--seeds", type=int, default=5, help="number of sensor-noise seeds")
            p.add_argument("--no-render", action="store_true")
        p.set_defaults(func=func)

    p = sub.add_parser("replay", help="render a run's log offscreen to a video with its force and phase")
    p.add_argument("log", help="out/demo/log_seed0.npz")
    p.add_argument("--config", required=True)
    p.add_argument("--video", default=str(ROOT / "out/demo/task.mp4"), help=".mp4 (ffmpeg) or .gif")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--size", type=int, nargs=2, default=(540, 960), metavar=("HEIGHT", "WIDTH"))
    p.add_argument("--workers", type=int, default=None,
                   help="processes rendering parts of an .mp4 (default: one per core; 1: serial)")
    p.set_defaults(func=_replay)

    p = sub.add_parser("view", help="MuJoCo's interactive viewer on the twin (needs a display)")
    p.add_argument("--config", required=True)
    p.set_defaults(func=_view)

    args = parser.parse_args(argv)
    import os

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen pictures; before anything imports mujoco
    from hicgen.controller import ParameterError, ProvenanceError
    from hicgen.ik import NoIKSolution
    from hicgen.urdf_import import URDFImportError

    try:
        return args.func(args)
    except (ConfigError, ProvenanceError, ParameterError, URDFImportError, NoIKSolution, FileNotFoundError) as exc:
        print(f"hicgen: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
