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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hicgen", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("export", help="run the Pinocchio<casadi::SX> exporter")
    p.add_argument("--config", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--exporter", default="build/exporter/hicgen-export")
    p.set_defaults(func=_export)

    args = parser.parse_args(argv)
    try:
        args.func(args)
    except ConfigError as exc:
        print(f"hicgen: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
