"""hicgen command line: export, generate, inspect, demo."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from hicgen.config import ConfigError, load_robot_config


def _export(args) -> None:
    from hicgen.exporter import export_primitives

    cfg = load_robot_config(args.config)
    paths = export_primitives(cfg, Path(args.out), Path(args.exporter))
    print(f"exported {len(paths)} primitives of {cfg.name} to {args.out}")


def _generate(args) -> None:
    from hicgen.codegen.generate import generate

    cfg = load_robot_config(args.config)
    manifest = generate(cfg, Path(args.primitives), Path(args.out))
    counts = ", ".join(f"{k} {v['n_instructions']}" for k, v in manifest["functions"].items())
    print(f"generated {args.out} ({len(manifest['files'])} files); SX instructions: {counts}")


def _inspect(args) -> None:
    from hicgen.inspect import block_table, report

    cfg = load_robot_config(args.config)
    print(f"{'block':16s} {'shape':>6s} {'nnz':>5s} {'SX before':>10s} {'after cse':>10s}  inputs")
    for r in block_table(cfg, Path(args.primitives)):
        print(f"{r['block']:16s} {r['shape']:>6s} {r['nnz']:5d} {r['n_before']:10d} {r['n_after']:10d}  {', '.join(r['inputs'])}")
    report(cfg, Path(args.primitives), Path(args.report))
    print(f"derivation report: {args.report}")


def _config_and_controller(args):
    """The robot config and its generated controller (--generated, default generated/<robot>)."""
    from hicgen.controller import load_controller

    cfg = load_robot_config(args.config)
    return cfg, load_controller(args.generated or f"generated/{cfg.name}")


def _demo(args) -> None:
    from hicgen.tasks.demo import print_summary, run_demo

    cfg, ctrl = _config_and_controller(args)
    summary = run_demo(cfg, ctrl, Path(args.out), seeds=tuple(range(args.seeds)), render=not args.no_render)
    print_summary(summary, Path(args.out))
    if not summary["passed"]:
        raise SystemExit(1)  # a failed gate fails `hicgen demo` / `make demo`


def _scenarios(args) -> None:
    from hicgen.tasks.seed_scenarios import run

    rows = run(*_config_and_controller(args), Path(args.out))
    print(f"wrote {args.out}/scenarios.json")
    unexpected = [r["scenario"] for r in rows if not r["as_expected"]]
    if unexpected:
        print(f"hicgen: scenarios whose failed gates differ from their expectation: {'; '.join(unexpected)}",
              file=sys.stderr)
        raise SystemExit(1)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hicgen", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("export", help="run the Pinocchio<casadi::SX> exporter")
    p.add_argument("--config", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--exporter", default="build/exporter/hicgen-export")
    p.set_defaults(func=_export)

    p = sub.add_parser("generate", help="derive the law and generate the C controller")
    p.add_argument("--config", required=True)
    p.add_argument("--primitives", required=True)
    p.add_argument("--out", required=True)
    p.set_defaults(func=_generate)

    p = sub.add_parser("inspect", help="blocks of the derivation and a report checked against the reference")
    p.add_argument("--config", required=True)
    p.add_argument("--primitives", required=True)
    p.add_argument("--report", default="out/inspect/derivation.md")
    p.set_defaults(func=_inspect)

    p = sub.add_parser("demo", help="the MuJoCo task end to end, headless; writes plots and summary.json")
    p.add_argument("--config", required=True)
    p.add_argument("--generated", default=None, help="generated controller folder (default generated/<robot>)")
    p.add_argument("--out", default="out/demo")
    p.add_argument("--seeds", type=int, default=5, help="number of sensor-noise seeds")
    p.add_argument("--no-render", action="store_true")
    p.set_defaults(func=_demo)

    p = sub.add_parser("scenarios", help="the seed's force-control scenarios and gains, pad vs foam")
    p.add_argument("--config", required=True)
    p.add_argument("--generated", default=None)
    p.add_argument("--out", default="out/scenarios")
    p.set_defaults(func=_scenarios)

    args = parser.parse_args(argv)
    try:
        args.func(args)
    except ConfigError as exc:
        print(f"hicgen: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
