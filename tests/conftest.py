"""Shared fixtures: the LWR4+ robot, its Pinocchio model and the exported primitives, and helpers
that build law inputs by name from a controller's manifest (no test hard-codes the input list)."""

from pathlib import Path

import numpy as np
import pytest

from hicgen.artifacts import ensure_primitives
from hicgen.robot import Robot

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "hicgen/robots/lwr4plus/robot.toml"
EXPORTER = ROOT / "build/exporter/hicgen-export"
GEN = ROOT / "generated/lwr4plus"


@pytest.fixture(scope="session")
def robot():
    return Robot.load(CONFIG)


@pytest.fixture(scope="session")
def cfg(robot):
    return robot.cfg


@pytest.fixture(scope="session")
def model(robot):
    return robot.model


@pytest.fixture(scope="session")
def primitives_dir(robot):
    if not EXPORTER.is_file():
        raise RuntimeError(f"{EXPORTER}: exporter not built; run `make exporter` (make test does)")
    return ensure_primitives(robot, EXPORTER)[0]


def random_q(model, rng, n=None):
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    return rng.uniform(lo, hi) if n is None else rng.uniform(lo, hi, size=(n, model.nq))


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))


def null_inputs(null_task: str, n: int, rng=None) -> dict:
    """Null-space inputs of the law for a task: random when rng is given, else zero gains."""
    if null_task == "elbow":
        if rng is None:
            return dict(null_k_z=0.0, null_k_att=0.0, null_k_d=0.0, null_z_offset=0.3, null_phi_des=0.0)
        return dict(null_k_z=rng.uniform(0, 5), null_k_att=rng.uniform(0, 5), null_k_d=rng.uniform(0, 5),
                    null_z_offset=rng.uniform(-0.3, 0.3), null_phi_des=rng.uniform(-np.pi, np.pi))
    if rng is None:
        return dict(null_q=np.zeros(n), null_K=np.zeros(n), null_D=np.zeros(n))
    return dict(null_q=rng.uniform(-1, 1, n), null_K=rng.uniform(0, 50, n), null_D=rng.uniform(0, 10, n))


def hic_inputs_from_params(params: dict, null_task: str, q, qd, w_S, x_des, **ref) -> dict:
    """hic_tau's inputs from a runtime params dict (what the runtime passes), references zero by default."""
    z6, z3 = np.zeros(6), np.zeros(3)
    out = dict(q=q, qd=qd, w_S=w_S, x_des=x_des, xd_des=ref.get("xd_des", z6), xdd_des=ref.get("xdd_des", z6),
               F_des=ref.get("F_des", z3), s=ref.get("s", z3), pivot_bound=params["pivot_min"][0],
               mu_fallback=params["mu_fallback"][0], cos_min=params["cos_min"][0])
    for k in ("K", "D", "c", "K_f", "B_f"):
        out[k] = params[k]
    for k in null_inputs(null_task, len(q)):
        out[k] = params[k] if params[k].size > 1 else params[k][0]
    return out


SHIPPED = sorted(p.parent.name for p in (ROOT / "hicgen/robots").glob("*/robot.toml"))
_SHIPPED_CACHE: dict = {}


@pytest.fixture(scope="session", params=SHIPPED)
def shipped(request):
    """(robot, controller) of every robot shipped in hicgen/robots, from its committed generated/ folder."""
    from hicgen import load_controller

    name = request.param
    if name not in _SHIPPED_CACHE:
        robot = Robot.load(ROOT / "hicgen/robots" / name / "robot.toml")
        _SHIPPED_CACHE[name] = (robot, load_controller(ROOT / "generated" / name))
    return _SHIPPED_CACHE[name]


def cpu_has_avx2() -> bool:
    """The CPU runs the law's dispatched body (AVX2, hicgen/codegen/cfix.py)."""
    try:
        return " avx2" in open("/proc/cpuinfo").read()
    except OSError:
        return False


def cpu_has_v3() -> bool:
    """The CPU runs x86-64-v3 code (the bench's and tests' -march=x86-64-v3 builds)."""
    try:
        flags = open("/proc/cpuinfo").read()
    except OSError:
        return False
    return all(f" {f}" in flags for f in ("avx2", "fma", "bmi2", "movbe"))
