"""Driver of the C++ exporter: Pinocchio<casadi::SX> primitives as serialized casadi Functions."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

from hicgen.config import ConfigError, RobotConfig
from hicgen.model import load_model

SOURCE = Path(__file__).with_name("export.cpp")


def primitive_names(cfg: RobotConfig) -> list[str]:
    """Names of the exported casadi Functions (file stem = function name)."""
    names = ["M", "Minv", "C_qdot", "g"]
    for frame in cfg.frames.exported():
        names += [f"pose_{frame}", f"J_{frame}", f"Jdot_qdot_{frame}"]
    return names


def export_primitives(cfg: RobotConfig, outdir: Path, exporter: Path) -> list[Path]:
    """Run the exporter into a fresh temporary folder, then move it into place whole."""
    load_model(cfg)  # validates URDF, frames and config sizes with clear messages first
    if not exporter.is_file():
        raise FileNotFoundError(f"{exporter}: exporter binary not built (run `make exporter`)")
    outdir = Path(outdir)
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".primitives-", dir=outdir.parent))
    try:
        proc = subprocess.run(
            [str(exporter), str(cfg.urdf), str(tmp), *cfg.frames.exported()],
            capture_output=True, text=True,
        )
        if proc.returncode != 0:
            raise ConfigError(proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else
                              f"{exporter} failed with exit code {proc.returncode}")
        missing = [n for n in primitive_names(cfg) if not (tmp / f"{n}.casadi").is_file()]
        if missing:
            raise RuntimeError(f"{exporter}: did not write {missing}")
        if outdir.exists():
            shutil.rmtree(outdir)
        os.replace(tmp, outdir)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return [outdir / f"{n}.casadi" for n in primitive_names(cfg)]
