"""Shared fixtures: the LWR4+ config, its Pinocchio model and the exported primitives."""

from pathlib import Path

import numpy as np
import pytest

from hicgen.config import load_robot_config
from hicgen.model import load_model

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "hicgen/robots/lwr4plus/robot.toml"
PRIMITIVES = ROOT / "build/lwr4plus/primitives"
EXPORTER = ROOT / "build/exporter/hicgen-export"


@pytest.fixture(scope="session")
def cfg():
    return load_robot_config(CONFIG)


@pytest.fixture(scope="session")
def model(cfg):
    return load_model(cfg)


@pytest.fixture(scope="session")
def primitives_dir():
    if not (PRIMITIVES / "M.casadi").is_file():
        raise RuntimeError(f"{PRIMITIVES}: primitives not exported; run `make primitives` (make test does)")
    return PRIMITIVES


def random_q(model, rng, n=None):
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    return rng.uniform(lo, hi) if n is None else rng.uniform(lo, hi, size=(n, model.nq))


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))
