"""The MuJoCo twin is the same robot as the Pinocchio model, and its scene behaves as documented."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hicgen.config import load_robot_config
from hicgen.model import load_model
from hicgen.sim import twin

CONFIG = Path(__file__).resolve().parents[1] / "hicgen/robots/lwr4plus/robot.toml"
N_SAMPLES = 60
REL = 1e-8


def rel_err(a, b) -> float:
    """||a − b|| / max(1, ||b||)."""
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(1.0, np.linalg.norm(b)))


@pytest.fixture(scope="module")
def cfg():
    return load_robot_config(CONFIG)


@pytest.fixture(scope="module")
def pin_model(cfg):
    return load_model(cfg)


@pytest.fixture(scope="module")
def mj_model(cfg):
    return twin.build_model(cfg)


@pytest.fixture(scope="module")
def samples(pin_model):
    """Seeded random (q, qdot): q uniform within the joint limits, qdot within the velocity limits."""
    rng = np.random.default_rng(20240611)
    lo, hi, vmax = pin_model.lowerPositionLimit, pin_model.upperPositionLimit, pin_model.velocityLimit
    return [(rng.uniform(lo, hi), rng.uniform(-vmax, vmax)) for _ in range(N_SAMPLES)]


def mj_state(model, q, qd):
    data = mujoco.MjData(model)
    data.qpos[twin.joint_qpos_adr(model)] = q
    data.qvel[twin.joint_dof_adr(model)] = qd
    mujoco.mj_forward(model, data)
    return data


def test_robot_dofs_come_first_and_object_is_decoupled(mj_model, pin_model):
    dof = twin.joint_dof_adr(mj_model)
    assert list(dof) == list(range(pin_model.nv))
    assert list(twin.joint_qpos_adr(mj_model)) == list(range(pin_model.nq))
    data = mj_state(mj_model, np.full(pin_model.nq, 0.3), np.zeros(pin_model.nv))
    M = np.zeros((mj_model.nv, mj_model.nv))
    mujoco.mj_fullM(mj_model, data, M)
    others = np.setdiff1d(np.arange(mj_model.nv), dof)
    assert len(others) == 3 and np.all(M[np.ix_(dof, others)] == 0.0)  # object: x, y, yaw on the table


def test_robot_has_no_hidden_dynamics(cfg, mj_model):
    dof = twin.joint_dof_adr(mj_model)
    assert np.all(mj_model.dof_armature[dof] == 0.0)
    assert np.all(mj_model.dof_damping[dof] == 0.0)
    assert np.all(mj_model.dof_frictionloss[dof] == 0.0)
    assert np.all(mj_model.body_gravcomp == 0.0)
    assert mj_model.nu == len(cfg.torque_limits)
    assert np.all(mj_model.actuator_gear[:, 0] == 1.0)
    assert np.all(mj_model.actuator_ctrllimited == 1)
    np.testing.assert_array_equal(mj_model.actuator_ctrlrange[:, 1], cfg.torque_limits)
    np.testing.assert_array_equal(mj_model.actuator_ctrlrange[:, 0], -np.array(cfg.torque_limits))
    np.testing.assert_array_equal(mj_model.actuator_trnid[:, 0], twin.robot_joint_ids(mj_model))


def test_fixed_links_are_not_fused(cfg, mj_model):
    for name in (cfg.frames.sensor, cfg.frames.end_effector, "ft_plate", "ft_sensor"):
        assert mj_model.body(name).id > 0


def test_mass_matrix_equals_pinocchio(mj_model, pin_model, samples):
    pdata, dof = pin_model.createData(), twin.joint_dof_adr(mj_model)
    M = np.zeros((mj_model.nv, mj_model.nv))
    worst = 0.0
    for q, qd in samples:
        mujoco.mj_fullM(mj_model, mj_state(mj_model, q, qd), M)
        B = pin.crba(pin_model, pdata, q)
        B = np.triu(B) + np.triu(B, 1).T
        worst = max(worst, rel_err(M[np.ix_(dof, dof)], B))
    assert worst <= REL, worst


def test_bias_forces_equal_pinocchio_nle(mj_model, pin_model, samples):
    pdata, dof = pin_model.createData(), twin.joint_dof_adr(mj_model)
    worst = max(rel_err(mj_state(mj_model, q, qd).qfrc_bias[dof], pin.rnea(pin_model, pdata, q, qd, 0 * qd))
                for q, qd in samples)
    assert worst <= REL, worst


def test_gravity_equals_pinocchio_gravity(mj_model, pin_model, samples):
    pdata, dof = pin_model.createData(), twin.joint_dof_adr(mj_model)
    worst = max(rel_err(mj_state(mj_model, q, 0 * qd).qfrc_bias[dof],
                        pin.computeGeneralizedGravity(pin_model, pdata, q)) for q, qd in samples)
    assert worst <= REL, worst


def _mj_frames(cfg, model):
    """(name, kind, id) of the controller's frames: S as the F/T site, the others as bodies."""
    f = cfg.frames
    return [(f.sensor, "site", model.site(twin.FT_SITE).id)] + [
        (name, "body", model.body(name).id)
        for name in (f.end_effector, *cfg.null_space.frames())]


def test_frame_poses_equal_pinocchio(cfg, mj_model, pin_model, samples):
    pdata, worst = pin_model.createData(), 0.0
    for q, qd in samples:
        data = mj_state(mj_model, q, qd)
        pin.framesForwardKinematics(pin_model, pdata, q)
        for name, kind, i in _mj_frames(cfg, mj_model):
            oMf = pdata.oMf[pin_model.getFrameId(name)]
            pos, mat = (data.site_xpos[i], data.site_xmat[i]) if kind == "site" else (data.xpos[i], data.xmat[i])
            worst = max(worst, rel_err(pos, oMf.translation), rel_err(mat.reshape(3, 3), oMf.rotation))
    assert worst <= REL, worst


def test_frame_jacobians_equal_pinocchio_local_world_aligned(cfg, mj_model, pin_model, samples):
    pdata, dof, worst = pin_model.createData(), twin.joint_dof_adr(mj_model), 0.0
    jacp, jacr = np.zeros((3, mj_model.nv)), np.zeros((3, mj_model.nv))
    for q, qd in samples:
        data = mj_state(mj_model, q, qd)
        pin.computeJointJacobians(pin_model, pdata, q)
        pin.updateFramePlacements(pin_model, pdata)
        for name, kind, i in _mj_frames(cfg, mj_model):
            (mujoco.mj_jacSite if kind == "site" else mujoco.mj_jacBody)(mj_model, data, jacp, jacr, i)
            J = pin.getFrameJacobian(pin_model, pdata, pin_model.getFrameId(name), pin.LOCAL_WORLD_ALIGNED)
            worst = max(worst, rel_err(np.vstack([jacp, jacr])[:, dof], J))
    assert worst <= REL, worst


def hand_inertia_in_S(cfg, pin_model) -> pin.Inertia:
    """Pinocchio inertia of the links past the sensor frame S (S and its frame subtree), in S."""
    pdata = pin_model.createData()
    pin.framesForwardKinematics(pin_model, pdata, pin.neutral(pin_model))
    s = pin_model.getFrameId(cfg.frames.sensor)

    def past_sensor(i):
        while i not in (0, s):
            i = pin_model.frames[i].parentFrame
        return i == s

    hand = [i for i in range(len(pin_model.frames)) if past_sensor(i)]
    if pin_model.frames[pin_model.frames[s].parentFrame].type == pin.FrameType.FIXED_JOINT:
        hand.append(pin_model.frames[s].parentFrame)  # Pinocchio keeps a fixed link's inertia on its joint frame
    Y = pin.Inertia.Zero()
    for i in hand:
        Y += (pdata.oMf[s].inverse() * pdata.oMf[i]).act(pin_model.frames[i].inertia)
    return Y


def test_ft_reading_is_parent_on_hand_and_w_meas_is_hand_weight(cfg, mj_model, pin_model, samples):
    Y = hand_inertia_in_S(cfg, pin_model)
    assert Y.mass > 0.0
    model = twin.build_model(cfg)
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT  # no contact: the weight alone
    fs, ts = twin.ft_sensor_adr(model)
    dof, site = twin.joint_dof_adr(model), model.site(twin.FT_SITE).id
    worst_raw = worst = 0.0
    for q, _ in samples:
        data = mj_state(model, q, np.zeros(len(dof)))
        data.qfrc_applied[dof] = data.qfrc_bias[dof]  # held at rest: qacc = 0
        mujoco.mj_forward(model, data)
        assert np.all(data.qacc[dof] == 0.0)
        s_g = data.site_xmat[site].reshape(3, 3).T @ model.opt.gravity
        weight = np.concatenate([Y.mass * s_g, np.cross(Y.lever, Y.mass * s_g)])  # hand on sensor, at S
        reading = np.concatenate([data.sensordata[fs], data.sensordata[ts]])
        worst_raw = max(worst_raw, rel_err(reading, -weight))
        worst = max(worst, rel_err(twin.ft_reading_to_w_meas(data.sensordata[fs], data.sensordata[ts]), weight))
    assert worst_raw <= REL and worst <= REL, (worst_raw, worst)


def test_scene_file_is_byte_reproducible(cfg, tmp_path):
    a, b = twin.write_scene(cfg, tmp_path / "a.xml"), twin.write_scene(cfg, tmp_path / "b.xml")
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.xml", "b.xml"]  # no temp file left
    model = mujoco.MjModel.from_xml_path(str(a))  # the file is a loadable MJCF of the same scene
    assert (model.nbody, model.nv, model.nu, model.npair, model.nsensor) == (
        lambda m: (m.nbody, m.nv, m.nu, m.npair, m.nsensor))(twin.build_model(cfg))


def test_table_top_is_the_ws_plane(cfg, mj_model):
    data = mujoco.MjData(mj_model)
    mujoco.mj_forward(mj_model, data)
    g = mj_model.geom(twin.TABLE_GEOM).id
    R, half = data.geom_xmat[g].reshape(3, 3), mj_model.geom_size[g]
    top_centre = data.geom_xpos[g] + R @ np.array([0.0, 0.0, half[2]])
    b_R_ws, b_p_ws = twin.b_R_ws(cfg), np.array(cfg.frames.b_p_ws)
    ws_top = b_R_ws.T @ (top_centre - b_p_ws)
    assert abs(ws_top[2]) < 1e-12
    np.testing.assert_allclose(R[:, 2], b_R_ws[:, 2], atol=1e-12)
    assert abs(ws_top[0] + half[0] - twin.table_edge_x_ws()) < 1e-12
    np.testing.assert_allclose(data.site_xpos[mj_model.site(twin.WS_SITE).id], b_p_ws, atol=1e-15)


def test_hand_object_friction_exceeds_object_table_friction(mj_model):
    def pair_mu(g1, g2):
        ids = {mj_model.geom(g1).id, mj_model.geom(g2).id}
        (i,) = [i for i in range(mj_model.npair) if {mj_model.pair_geom1[i], mj_model.pair_geom2[i]} == ids]
        return mj_model.pair_friction[i, 0]

    scene = twin.SceneParams()
    assert all(pair_mu(g, twin.OBJECT_GEOM) > scene.friction_object_table for g in twin.PAD_CONTACT_GEOMS)
    # the table's Coulomb friction at the design load sits on the object's planar joints
    body = twin.object_body_id(mj_model)
    dofs = range(mj_model.body_dofadr[body], mj_model.body_dofadr[body] + 2)
    expected = scene.friction_object_table * (scene.object_friction_load + scene.object_mass * 9.81)
    assert np.allclose(mj_model.dof_frictionloss[list(dofs)], expected)
    # only the explicit pairs collide: every geom is excluded from the contype/conaffinity pass
    assert np.all(mj_model.geom_contype == 0) and np.all(mj_model.geom_conaffinity == 0)


def test_thin_object_lies_on_the_table_and_friction_holds_it(cfg, mj_model):
    """Bottom face on the table top (z_ws = 0); untouched, the table friction keeps it in place."""
    scene, data = twin.SceneParams(), mujoco.MjData(mj_model)
    dof, body = twin.joint_dof_adr(mj_model), twin.object_body_id(mj_model)
    mujoco.mj_forward(mj_model, data)
    start = data.xpos[body].copy()
    for _ in range(round(1.0 / mj_model.opt.timestep)):
        mujoco.mj_forward(mj_model, data)
        data.qfrc_applied[dof] = data.qfrc_bias[dof]  # the arm (q = 0, straight up) is held at rest
        data.xfrc_applied[body, 0] = 0.5 * scene.friction_object_table * scene.object_friction_load  # a push below the friction
        mujoco.mj_step(mj_model, data)
    mujoco.mj_forward(mj_model, data)
    b_R_ws, b_p_ws = twin.b_R_ws(cfg), np.array(cfg.frames.b_p_ws)
    bottom_z = (b_R_ws.T @ (data.xpos[body] - b_p_ws))[2] - scene.object_size[2] / 2
    assert abs(bottom_z) < 1e-12
    assert np.linalg.norm(data.xpos[body] - start) < 1e-4


@pytest.mark.parametrize("timestep", [1e-3, 5e-4])
def test_contact_stiffness_is_linear_about_1_5e4_N_per_m(cfg, timestep):
    k_e, forces, heights = twin.measure_contact_stiffness(cfg, twin.SceneParams(timestep=timestep))
    secant = -np.diff(forces) / np.diff(heights)
    assert k_e == pytest.approx(1.47e4, rel=0.2), k_e
    assert np.all(np.abs(secant / k_e - 1.0) < 0.01), secant
    assert np.all(heights > 0.5 * twin.SceneParams().object_size[2])  # pad far from the table at 20 N
