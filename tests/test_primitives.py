"""Every exported Pinocchio<casadi::SX> primitive equals numeric Pinocchio (pin's Python API)."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from conftest import random_q, rel_err

N_STATES = 60
TOL = 1e-12


def load(primitives_dir, name):
    return ca.Function.load(str(primitives_dir / f"{name}.casadi"))


@pytest.fixture(scope="module")
def states(model):
    rng = np.random.default_rng(20261213)
    return [(random_q(model, rng), rng.normal(0.0, 1.5, model.nv)) for _ in range(N_STATES)]


def test_mass_matrix_is_symmetric_crba(model, primitives_dir, states):
    M = load(primitives_dir, "M")
    data = model.createData()
    for q, _ in states:
        ref = pin.crba(model, data, q)
        ref = np.triu(ref) + np.triu(ref, 1).T
        out = np.array(M(q))
        assert np.array_equal(out, out.T)
        assert rel_err(out, ref) < TOL


def test_mass_matrix_inverse_is_inverse(model, primitives_dir, states):
    Minv = load(primitives_dir, "Minv")
    data = model.createData()
    for q, _ in states:
        ref = pin.computeMinverse(model, data, q)
        ref = np.triu(ref) + np.triu(ref, 1).T
        out = np.array(Minv(q))
        assert rel_err(out, ref) < TOL
        assert rel_err(out @ pin.crba(model, data, q), np.eye(model.nv)) < 1e-11


def test_coriolis_and_gravity_equal_rnea(model, primitives_dir, states):
    C_qdot, g = load(primitives_dir, "C_qdot"), load(primitives_dir, "g")
    data = model.createData()
    for q, v in states:
        g_ref = pin.computeGeneralizedGravity(model, data, q)
        c_ref = pin.rnea(model, data, q, v, np.zeros(model.nv)) - g_ref
        assert rel_err(np.array(g(q)).ravel(), g_ref) < TOL
        assert rel_err(np.array(C_qdot(q, v)).ravel(), c_ref) < TOL


@pytest.mark.parametrize("field", ["sensor", "end_effector", "null_space_position", "null_space_attitude"])
def test_frame_pose_jacobian_and_drift_equal_pinocchio(cfg, model, primitives_dir, states, field):
    frame = getattr(cfg.frames, field)
    fid = model.getFrameId(frame)
    pose, J, Jdot_qdot = (load(primitives_dir, f"{k}_{frame}") for k in ("pose", "J", "Jdot_qdot"))
    data = model.createData()
    for q, v in states:
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        pin.updateFramePlacements(model, data)
        p, R = pose(q)
        assert rel_err(np.array(p).ravel(), data.oMf[fid].translation) < TOL
        assert rel_err(np.array(R), data.oMf[fid].rotation) < TOL
        J_ref = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        assert rel_err(np.array(J(q)), J_ref) < TOL
        a_ref = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
        assert rel_err(np.array(Jdot_qdot(q, v)).ravel(), a_ref) < TOL


@pytest.mark.parametrize("field", ["sensor", "end_effector"])
def test_drift_equals_finite_difference_of_jacobian(cfg, primitives_dir, model, field):
    """Jdot qdot = d/dt (J(q(t)) qdot) at qddot = 0, central difference along q(t) = q + t qdot."""
    frame = getattr(cfg.frames, field)
    J, Jdot_qdot = load(primitives_dir, f"J_{frame}"), load(primitives_dir, f"Jdot_qdot_{frame}")
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(20):
        q, v = random_q(model, rng), rng.normal(0.0, 1.0, model.nv)
        fd = (np.array(J(q + h * v)) - np.array(J(q - h * v))) @ v / (2 * h)
        assert rel_err(np.array(Jdot_qdot(q, v)).ravel(), fd) < 1e-7
