"""Driver of the C++ exporter: Pinocchio<casadi::SX> primitives as serialized casadi Functions.

Hybrid impedance control counts everything past the wrist F/T sensor as environment (seed, "HIC -
Type of impedances"): M_arm, Minv_arm and C_qdot_arm are also exported for the arm up to the sensor
frame S (`Robot.arm_urdf_text`: the payload's inertias removed), so the HIC law does not count
the hand's inertia twice, once in M and once in the measured wrench. M, Minv, C_qdot, g are the
whole robot's (the approach law has no F/T feedback; g is what the robot compensates or the law
adds). Frame kinematics are the same in both. The exporter reads the imported URDF texts the Robot
holds (never the vendor file), so the primitives are those of the model the reference checks."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from hicgen.config import ConfigError

ARM_PRIMITIVES = ("M", "Minv", "C_qdot")  # also exported for the arm up to S, as <name>_arm

SOURCE = Path(__file__).with_name("export.cpp")


def primitive_names(frames) -> list[str]:
    """Names of the exported casadi Functions (file stem = function name)."""
    names = ["M", "Minv", "C_qdot", "g", *(f"{n}_arm" for n in ARM_PRIMITIVES)]
    for frame in frames:
        names += [f"pose_{frame}", f"J_{frame}", f"Jdot_qdot_{frame}"]
    return names


def export_primitives(robot, outdir: Path, exporter: Path) -> list[Path]:
    """Run the exporter on robot's URDF texts into a fresh temporary folder, then move it into place whole."""
    if not Path(exporter).is_file():
        raise FileNotFoundError(f"{exporter}: exporter binary not built (run `make exporter`)")
    frames = robot.cfg.exported_frames()
    outdir = Path(outdir)
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".primitives-", dir=outdir.parent))
    try:
        (tmp / "arm").mkdir()
        whole, arm = tmp / "robot.urdf", tmp / "arm" / "arm.urdf"
        whole.write_text(robot.urdf_text)
        arm.write_text(robot.arm_urdf_text)
        _run(exporter, whole, tmp, frames, robot)
        _run(exporter, arm, tmp / "arm", frames, robot)
        for name in ARM_PRIMITIVES:
            f = ca.Function.load(str(tmp / "arm" / f"{name}.casadi"))
            renamed = ca.Function(f"{name}_arm", f.sx_in(), f.call(f.sx_in()), f.name_in(), f.name_out())
            renamed.save(str(tmp / f"{name}_arm.casadi"))
        shutil.rmtree(tmp / "arm")
        whole.unlink()
        missing = [n for n in primitive_names(frames) if not (tmp / f"{n}.casadi").is_file()]
        if missing:
            raise RuntimeError(f"{exporter}: did not write {missing}")
        if outdir.exists():
            shutil.rmtree(outdir)
        os.replace(tmp, outdir)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)
    return [outdir / f"{n}.casadi" for n in primitive_names(frames)]


def _run(exporter: Path, urdf: Path, outdir: Path, frames, robot) -> None:
    proc = subprocess.run([str(exporter), str(urdf), str(outdir), *frames], capture_output=True, text=True)
    if proc.returncode != 0:
        msg = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit code {proc.returncode}"
        raise ConfigError(f"{robot.cfg.urdf} (imported by {robot.cfg.path.name}): exporter failed: {msg}")
