"""bench/step_worst.py's input classes make the runtime do what their labels (and bench/README.md's table) say:
the nominal and resting sequences run the law without a fault, the bad inputs latch the fault and run the
reaction they name. Guards the bench against timing a path it does not claim (a discontinuous cycle once made
"stop and rest" a Q_INVALID braking class)."""

import sys

import numpy as np
import pytest

from conftest import GEN, ROOT
from hicgen import load_controller

sys.path.insert(0, str(ROOT / "bench"))
import step_worst  # noqa: E402


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    ctrl = load_controller(GEN)
    robot = ctrl.robot
    n, K = robot.n, 2000
    t = np.arange(K) * 1e-3
    rng = np.random.default_rng(0)
    q = robot.q_home + 0.1 * np.sin(2 * np.pi * 0.5 * t[:, None] + rng.uniform(0, 2 * np.pi, n))
    w = 2.0 * np.sin(2 * np.pi * t[:, None] + rng.uniform(0, 2 * np.pi, 6))
    x = np.array([ctrl.law.forward_kinematics(q=qk)["x"] for qk in q])
    rows = np.hstack([q, w, x, np.zeros((K, 12)), np.tile([0.0, 0.0, -5.0, 0.0, 0.0, 1.0], (K, 1))])
    so = ctrl.provenance["library"]
    out = step_worst.measure(ctrl, robot, rows, {"O2": so}, {}, [], [], tmp_path_factory.mktemp("step_worst"),
                             quick=True)
    return out["by_build"]["O2"]


def _find(per, start):
    return next(v for k, v in per.items() if k.startswith(start))


@pytest.mark.parametrize("label, reaction, fault", [
    ("nominal", "NONE", None),
    ("resting arm", "NONE", None),
    ("stop and rest", "NONE", None),
    ("joint glitches", "NONE", None),
    ("huge q = +-1e300 from the first sample", "BRAKE", "JOINT_LIMIT"),
    ("huge q after motion", "BRAKE", "Q_INVALID"),
    ("NaN q after motion", "BRAKE", "Q_INVALID"),
    ("NaN F/T reading", "RETRACT", "FT_INVALID"),
    ("frozen F/T reading", "RETRACT", "FT_INVALID"),
    ("non-finite reference", "HOLD", "REF_INVALID"),
])
def test_each_class_runs_the_path_its_label_names(measured, label, reaction, fault):
    st = _find(measured, label)
    assert st["reaction"] == reaction, (label, st)
    assert st["latched"] == ([fault] if fault else []), (label, st)
    assert st["median_ns"] > 0


def test_glitches_are_ridden_through_and_the_ratio_is_to_the_nominal(measured):
    assert "Q_SAMPLE_REJECTED" in _find(measured, "joint glitches")["status_bits"]
    assert _find(measured, "nominal")["ratio_to_nominal"] == 1.0
    # the line above holds by construction for the baseline itself; what can break is the denominator
    # and the worst-case pick the README quotes: every ratio is its median over the nominal's, and
    # "_worst" is the class with the largest median
    nominal = _find(measured, "nominal")["median_ns"]
    classes = {k: v for k, v in measured.items() if k != "_worst"}
    for label, st in classes.items():
        assert st["ratio_to_nominal"] == pytest.approx(st["median_ns"] / nominal), label
    worst = max(classes, key=lambda k: classes[k]["median_ns"])
    assert measured["_worst"]["case"] == worst
    assert measured["_worst"]["ratio_to_nominal"] == max(st["ratio_to_nominal"] for st in classes.values()) >= 1.0
