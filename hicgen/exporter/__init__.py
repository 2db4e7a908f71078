"""Driver of the C++ exporter: Pinocchio<casadi::SX> primitives as serialized casadi Functions.

Hybrid impedance control counts everything past the wrist F/T sensor as environment (seed, "HIC -
Type of impedances"): M_arm, Minv_arm and C_qdot_arm are also exported for the arm up to the sensor
frame S (`Robot.arm_urdf_text`: the payload's inertias removed), so the HIC law does not count
the hand's inertia twice, once in M and once in the measured wrench. M, Minv, C_qdot, g are the
whole robot's (the approach law has no F/T feedback; g is what the robot compensates or the law
adds). Frame kinematics are the same in both. The exporter reads the imported URDF texts the Robot
holds (never the vendor file), so the primitives are those of the model the reference checks.

Every primitive but Minv is also written as chain_<name> from `hicgen.exporter.chain`: recursions
written for the robot's serial chain, the same functions with fewer SX operations; the law is
derived from those (`hicgen.symbolic.primitives`), the Pinocchio ones check them."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from hicgen.config import ConfigError
from hicgen.exporter import chain

ARM_PRIMITIVES = ("M", "Minv", "C_qdot")  # also exported for the arm up to S, as <name>_arm
CHAIN_ARM_PRIMITIVES = ("M", "C_qdot")    # chain_<name>_arm

SOURCE = Path(__file__).with_name("export.cpp")


def primitive_names(frames) -> list[str]:
    """Names of the exported casadi Functions (file stem = function name)."""
    names = ["M", "Minv", "C_qdot", "g", *(f"{n}_arm" for n in ARM_PRIMITIVES)]
    for frame in frames:
        names += [f"pose_{frame}", f"J_{frame}", f"Jdot_qdot_{frame}"]
    chain_names = [n for n in names if n not in ("Minv", "Minv_arm")]
    return names + [chain.PREFIX + n for n in chain_names]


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
        _export_chain(whole, arm, tmp, frames, robot)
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


def _export_chain(urdf: Path, arm: Path, outdir: Path, frames, robot) -> None:
    """chain_<name>.casadi of the whole robot and chain_<name>_arm.casadi of the arm up to S."""
    try:
        fs = chain.chain_functions(urdf, frames, gravity=robot.gravity_b)
        fs += [f for f in chain.chain_functions(arm, (), suffix="_arm", with_frames=False, gravity=robot.gravity_b)
               if f.name()[len(chain.PREFIX):-len("_arm")] in CHAIN_ARM_PRIMITIVES]
    except ValueError as exc:
        raise ConfigError(f"{robot.cfg.path}: {exc}") from None
    for f in fs:
        f.save(str(outdir / f"{f.name()}.casadi"))


def _run(exporter: Path, urdf: Path, outdir: Path, frames, robot) -> None:
    gravity = "--gravity=" + ",".join(repr(float(g)) for g in robot.gravity_b)  # the mount's, base axes
    proc = subprocess.run([str(exporter), gravity, str(urdf), str(outdir), *frames], capture_output=True, text=True)
    if proc.returncode != 0:
        msg = proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"exit code {proc.returncode}"
        raise ConfigError(f"{robot.cfg.urdf} (imported by {robot.cfg.path.name}): exporter failed: {msg}")
