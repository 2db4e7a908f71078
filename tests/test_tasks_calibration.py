"""F/T payload calibration for any arm: poses chosen inside the limits with clearance and a better
conditioned regressor than the old wrist-offset rule; the estimator and the re-tare; no production
import of the test oracle hicgen.reference."""

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from conftest import ROOT
from hicgen.sim import twin
from hicgen.tasks.calibration_poses import choose_calibration_poses
from hicgen.tasks.ft_calibration import PayloadCalibration, SensorGravity, regressor, retare
from hicgen.tasks.geometry import Rz, TaskGeometry, Workspace
from hicgen.ik import IKSolver
from hicgen.tasks.params import CalibrationParams

CP = CalibrationParams()
# The rule this replaces: fixed offsets of the last three joints from the centre pose (LWR-only).
OLD_WRIST_OFFSETS = [(0, 0, 0), (0, 0.6, 0), (0, -0.6, 0), (0.8, 0.5, 1.2), (-0.8, 0.5, -1.2), (1.2, -0.5, 0.6),
                     (-1.2, -0.5, 2.0), (0, 0.9, -1.5)]


@pytest.fixture(scope="module")
def start(cfg, model):
    ws = Workspace.from_config(cfg)
    q = IKSolver(model, cfg.frames.end_effector, ws).solve((0.0, 0.0, CP.height), Rz(0.0), np.array(cfg.q_home),
                                                           np.random.default_rng(0))
    return ws, q


def choose(cfg, model, ws, q, seed):
    return choose_calibration_poses(model, ws, TaskGeometry(), (cfg.frames.sensor, cfg.frames.end_effector),
                                    cfg.frames.sensor, q, CP.poses, np.random.default_rng(seed), CP.spread,
                                    CP.candidates, CP.clearance, CP.joint_margin)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_poses_are_inside_the_limits_clear_of_the_table_and_better_conditioned(cfg, model, start, seed):
    ws, q0 = start
    poses, cond = choose(cfg, model, ws, q0, seed)
    assert len(poses) == CP.poses and np.allclose(poses[0], q0)
    lo, hi = model.lowerPositionLimit + CP.joint_margin, model.upperPositionLimit - CP.joint_margin
    assert all(np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12) for q in poses)
    # clearance, checked independently on the MuJoCo twin: every robot body over the table footprint
    m = twin.build_model(cfg)
    d = mujoco.MjData(m)
    robot = [b for b in range(1, m.nbody) if b != twin.object_body_id(m)]
    g = TaskGeometry()
    for q in poses:
        d.qpos[twin.joint_qpos_adr(m)] = q
        mujoco.mj_kinematics(m, d)
        p = ws.from_b(d.xpos[robot])
        over = g.on_table(p[:, :2], CP.clearance)
        assert np.all(p[over, 2] >= CP.clearance)
    # the stacked regressor is better conditioned than with the old wrist offsets
    s_g = SensorGravity(model, cfg.frames.sensor)
    old = [np.clip(q0 + np.r_[np.zeros(4), o], model.lowerPositionLimit + 0.05, model.upperPositionLimit - 0.05)
           for o in OLD_WRIST_OFFSETS]
    cond_old = np.linalg.cond(np.vstack([regressor(s_g(q)) for q in old]))
    assert cond == pytest.approx(np.linalg.cond(np.vstack([regressor(s_g(q)) for q in poses])))
    assert cond < cond_old


def test_pose_choice_is_deterministic_for_a_seed(cfg, model, start):
    ws, q0 = start
    a, b, c = (choose(cfg, model, ws, q0, s)[0] for s in (5, 5, 6))
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def test_regressor_is_the_documented_H(cfg):
    from hicgen.reference.ft_sensor import H_of_g  # the independent oracle, tests only

    for g in np.random.default_rng(1).normal(size=(5, 3)):
        assert np.array_equal(regressor(g), H_of_g(g))


def test_least_squares_and_re_tare_recover_payload_and_bias(cfg, model, start):
    ws, q0 = start
    poses, _ = choose(cfg, model, ws, q0, 0)
    s_g = SensorGravity(model, cfg.frames.sensor)
    theta = np.r_[0.8, 0.8 * np.array([0.002, -0.003, 0.09]), 0.1, 7.9, -1.0, -0.7, -0.08, 0.01]
    cal = PayloadCalibration(s_g)
    for q in poses:
        cal.add(q, regressor(s_g(q)) @ theta)
    est = cal.solve()
    assert np.allclose(est.theta, theta, atol=1e-12) and est.mass == pytest.approx(0.8)
    drift = np.r_[0.3, -0.2, 0.5, 0.01, 0.0, -0.02]
    w = regressor(s_g(q0)) @ theta + drift
    forces_only = retare(theta, s_g(q0), w, torque=False)
    assert np.allclose(forces_only[4:7], theta[4:7] + drift[:3]) and np.array_equal(forces_only[7:], theta[7:])
    assert np.allclose(retare(theta, s_g(q0), w)[4:], theta[4:] + drift)


def test_no_production_module_imports_the_test_oracle():
    code = ("import sys, pkgutil, importlib, hicgen, hicgen.tasks, hicgen.sim\n"
            "for pkg in (hicgen.tasks, hicgen.sim):\n"
            "    for m in pkgutil.iter_modules(pkg.__path__):\n"
            "        importlib.import_module(f'{pkg.__name__}.{m.name}')\n"
            "print(sorted(k for k in sys.modules if k.startswith('hicgen.reference')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
