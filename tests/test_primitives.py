"""Every exported primitive equals numeric Pinocchio (pin's Python API), for every shipped robot: the
Pinocchio<casadi::SX> ones (export.cpp) and the chain recursions' chain_<name>
(hicgen/exporter/chain.py) that the law uses."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from conftest import EXPORTER, ROOT, SHIPPED, random_q, rel_err
from hicgen.artifacts import ensure_primitives
from hicgen.robot import Robot

N_STATES = 60
TOL = 1e-12


def load(primitives_dir, name):
    return ca.Function.load(str(primitives_dir / f"{name}.casadi"))


@pytest.fixture(scope="module", params=["", "chain_"], ids=["pinocchio", "chain"])
def source(request):
    """File prefix of the primitives' source: export.cpp's, or the chain recursions'."""
    return request.param


@pytest.fixture(scope="module", params=SHIPPED)
def each(request):
    """(robot, primitives folder) of every shipped robot."""
    robot = Robot.load(ROOT / "hicgen/robots" / request.param / "robot.toml")
    return robot, ensure_primitives(robot, EXPORTER)[0]


@pytest.fixture(scope="module")
def model(each):
    return each[0].model


@pytest.fixture(scope="module")
def cfg(each):
    return each[0].cfg


@pytest.fixture(scope="module")
def primitives_dir(each):
    return each[1]


@pytest.fixture(scope="module")
def states(model):
    rng = np.random.default_rng(20261213)
    return [(random_q(model, rng), rng.normal(0.0, 1.5, model.nv)) for _ in range(N_STATES)]


@pytest.fixture(scope="module")
def arm_model(each):
    return each[0].arm_model


@pytest.fixture(scope="module", params=["whole", "arm"])
def variant(request, model, arm_model):
    """(suffix, Pinocchio model): the whole robot, and the arm up to S (payload past S removed)."""
    return ("", model) if request.param == "whole" else ("_arm", arm_model)


def test_mass_matrix_is_symmetric_crba(variant, source, primitives_dir, states):
    suffix, model = variant
    M = load(primitives_dir, source + "M" + suffix)
    data = model.createData()
    for q, _ in states:
        ref = pin.crba(model, data, q)
        ref = np.triu(ref) + np.triu(ref, 1).T
        out = np.array(M(q))
        assert np.array_equal(out, out.T)
        assert rel_err(out, ref) < TOL


def test_mass_matrix_inverse_is_inverse(variant, primitives_dir, states):
    suffix, model = variant
    Minv = load(primitives_dir, "Minv" + suffix)
    data = model.createData()
    for q, _ in states:
        ref = pin.computeMinverse(model, data, q)
        ref = np.triu(ref) + np.triu(ref, 1).T
        out = np.array(Minv(q))
        assert rel_err(out, ref) < TOL
        assert rel_err(out @ pin.crba(model, data, q), np.eye(model.nv)) < 1e-11


def test_coriolis_and_gravity_equal_rnea(variant, source, model, primitives_dir, states):
    suffix, variant_model = variant
    C_qdot, g = load(primitives_dir, source + "C_qdot" + suffix), load(primitives_dir, source + "g")
    data, vdata = model.createData(), variant_model.createData()
    for q, v in states:
        g_ref = pin.computeGeneralizedGravity(model, data, q)  # g is always the whole robot's
        c_ref = pin.rnea(variant_model, vdata, q, v, np.zeros(model.nv)) - pin.computeGeneralizedGravity(
            variant_model, vdata, q)
        assert rel_err(np.array(g(q)).ravel(), g_ref) < TOL
        assert rel_err(np.array(C_qdot(q, v)).ravel(), c_ref) < TOL


def test_frame_pose_jacobian_and_drift_equal_pinocchio(cfg, model, source, primitives_dir, states):
    """Every exported frame: S, E and the null-space frames."""
    for frame in cfg.exported_frames():
        _check_frame(frame, model, source, primitives_dir, states)


def _check_frame(frame, model, source, primitives_dir, states):
    fid = model.getFrameId(frame)
    pose, J, Jdot_qdot = (load(primitives_dir, f"{source}{k}_{frame}") for k in ("pose", "J", "Jdot_qdot"))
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
def test_drift_equals_finite_difference_of_jacobian(cfg, source, primitives_dir, model, field):
    """Jdot qdot = d/dt (J(q(t)) qdot) at qddot = 0, central difference along q(t) = q + t qdot."""
    frame = getattr(cfg.frames, field)
    J, Jdot_qdot = load(primitives_dir, f"{source}J_{frame}"), load(primitives_dir, f"{source}Jdot_qdot_{frame}")
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(20):
        q, v = random_q(model, rng), rng.normal(0.0, 1.0, model.nv)
        fd = (np.array(J(q + h * v)) - np.array(J(q - h * v))) @ v / (2 * h)
        assert rel_err(np.array(Jdot_qdot(q, v)).ravel(), fd) < 1e-7


def test_arm_model_is_the_whole_robot_minus_the_sensed_payload(robot):
    """(The LWR4+, whose URDF holds the hand as one link; tests/test_urdf_import.py checks the same
    split for the vendor robots whose sensor and tool come from the config.)"""
    cfg, model, arm_model = robot.cfg, robot.model, robot.arm_model
    """Newton-Euler split at S: rnea_whole(q, v, a) = rnea_arm(q, v, a) + J_S^T W, W the wrench that moves
    the payload past S (its spatial inertia about S times S's acceleration, plus the velocity and gravity
    terms). That is what the F/T sensor measures besides the contact, so the HIC law uses the arm's M, C."""
    rng = np.random.default_rng(9)
    sid = model.getFrameId(cfg.frames.sensor)
    d_w, d_a = model.createData(), arm_model.createData()
    whole_mass = sum(i.mass for i in model.inertias)
    payload_mass = whole_mass - sum(i.mass for i in arm_model.inertias)
    assert abs(payload_mass - 0.818) < 1e-12  # the hand of the reference setup
    # the payload's spatial inertia about S, in S axes: from the URDF, as Pinocchio reads it
    import xml.etree.ElementTree as ET

    link = {l.get("name"): l for l in ET.parse(cfg.urdf).getroot().iter("link")}[cfg.frames.sensor]
    inertial = link.find("inertial")
    com = np.array([float(x) for x in inertial.find("origin").get("xyz").split()])
    I = inertial.find("inertia")
    Ic = np.array([[float(I.get("ixx")), float(I.get("ixy")), float(I.get("ixz"))],
                   [float(I.get("ixy")), float(I.get("iyy")), float(I.get("iyz"))],
                   [float(I.get("ixz")), float(I.get("iyz")), float(I.get("izz"))]])
    assert robot.payload_links[1:] == ["contact_point"]  # the only other payload link is massless
    Y = pin.Inertia(float(inertial.find("mass").get("value")), com, Ic)
    for _ in range(20):
        q, v, a = random_q(model, rng), rng.normal(0, 1, model.nv), rng.normal(0, 1, model.nv)
        tau_w = pin.rnea(model, d_w, q, v, a)
        tau_a = pin.rnea(arm_model, d_a, q, v, a)
        pin.forwardKinematics(model, d_w, q, v, a)
        pin.updateFramePlacements(model, d_w)
        v_S = pin.getFrameVelocity(model, d_w, sid, pin.LOCAL)
        a_S = pin.getFrameAcceleration(model, d_w, sid, pin.LOCAL)
        g_S = pin.Motion(d_w.oMf[sid].rotation.T @ -model.gravity.linear, np.zeros(3))
        W_local = Y * (a_S + g_S) + v_S.cross(Y * v_S)  # Newton-Euler of the payload, S axes
        J_S = pin.computeFrameJacobian(model, d_w, q, sid, pin.LOCAL)
        assert rel_err(tau_w, tau_a + J_S.T @ W_local.vector) < 1e-12
