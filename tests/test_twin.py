"""The MuJoCo twin is the same robot as the Pinocchio model, and its scene behaves as documented."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from hicgen.config import load_robot_config
from hicgen.robot import Robot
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
    return Robot.of(cfg).model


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
    # compiled at rest: the table's Coulomb friction mu m g sits on the object's planar joints
    body = twin.object_body_id(mj_model)
    dofs = range(mj_model.body_dofadr[body], mj_model.body_dofadr[body] + 2)
    expected = scene.friction_object_table * scene.object_mass * -mj_model.opt.gravity[2]
    assert np.allclose(mj_model.dof_frictionloss[list(dofs)], expected)


def _collides_by_type(model, g1, g2) -> bool:
    """MuJoCo's contype/conaffinity filter (explicit pairs aside)."""
    return bool((model.geom_contype[g1] & model.geom_conaffinity[g2]) or (model.geom_contype[g2] & model.geom_conaffinity[g1]))


def test_links_collide_with_the_table_and_nothing_else(mj_model):
    """Every robot link segment has a collision capsule; by contype they meet only the table."""
    table = mj_model.geom(twin.TABLE_GEOM).id
    links = {g for g in range(mj_model.ngeom) if mj_model.geom(g).name.startswith(twin.LINK_COLLISION_PREFIX)}
    visuals = [g for g in range(mj_model.ngeom) if mj_model.geom(g).name.startswith("visual_")]
    assert len(links) >= len(visuals) - 1 and len(links) > 0  # the segment into E may be too short for one
    for g1 in range(mj_model.ngeom):
        for g2 in range(g1 + 1, mj_model.ngeom):
            expected = {g1, g2} & {table} != set() and {g1, g2} & links != set()
            assert _collides_by_type(mj_model, g1, g2) == expected, (mj_model.geom(g1).name, mj_model.geom(g2).name)
    assert all(mj_model.geom_group[g] == 3 for g in links)  # hidden in a viewer by default
    assert all(mj_model.geom_bodyid[g] != twin.object_body_id(mj_model) for g in links)


def _press_link_into_table(cfg, scene, link_geom: str, q0, free: int, tau: float, collide=True):
    """All joints but `free` locked (joint equalities), only `link_geom` collides with the table, a
    constant torque `tau` on the free joint presses it down; returns (model, data) at rest after 4 s."""
    spec = twin.build_spec(cfg, scene, robot_gravcomp=True)
    names = [j.name for j in spec.joints][: len(q0)]
    for j, name in enumerate(names):
        if j != free:
            spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1=name, data=[q0[j]] + [0.0] * 11)
    model = spec.compile()
    for g in range(model.ngeom):
        if model.geom(g).name.startswith(twin.LINK_COLLISION_PREFIX) and (model.geom(g).name != link_geom or not collide):
            model.geom_contype[g] = 0
    data = mujoco.MjData(model)
    data.qpos[twin.joint_qpos_adr(model)] = q0
    dof = twin.joint_dof_adr(model)[free]
    for _ in range(4000):
        data.ctrl[:] = 0.0
        data.ctrl[free] = tau - 5.0 * data.qvel[dof]
        twin.physics_step(model, data)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.mark.parametrize("mu", [0.0, 0.5])
def test_a_link_pressed_into_the_table_reports_the_pressing_force(cfg, mu):
    """The forearm pressed on the table by a torque tau on the shoulder joint alone (the others
    locked): at rest the table's normal force f balances tau about the joint axis, f = tau / lever."""
    q0 = np.array([0.0, -1.0, 0.0, 1.0, 0.0, 1.6, 0.0])  # arm leaning over the table, hand far above it
    tau = -20.0
    scene = twin.SceneParams(friction_link_table=mu)
    model, data = _press_link_into_table(cfg, scene, f"{twin.LINK_COLLISION_PREFIX}lwr_link_5", q0, 1, tau)
    assert data.ncon == 1 and np.abs(data.qvel).max() < 1e-4
    cf = twin.contact_forces(model, data)
    j = model.joint("a2").id
    lever = np.cross(data.contact[0].pos - data.xanchor[j], twin.b_R_ws(cfg)[:, 2]) @ data.xaxis[j]
    assert cf.links_table > 10.0
    assert cf.links_table == pytest.approx(abs(tau / lever), rel=2e-3)
    assert cf.hand_table == 0.0 and cf.hand_object == 0.0
    # the capsule stays on the table top (soft contact: < 1 mm in)
    assert data.contact[0].dist > -1e-3
    # without link collision (the old twin) the same torque swings the forearm through the table
    model, data = _press_link_into_table(cfg, scene, f"{twin.LINK_COLLISION_PREFIX}lwr_link_5", q0, 1, tau, collide=False)
    assert twin.contact_forces(model, data).links_table == 0.0
    g = model.geom(f"{twin.LINK_COLLISION_PREFIX}lwr_link_5").id
    assert data.geom_xpos[g][2] < cfg.frames.b_p_ws[2] - 0.02  # its axis 2 cm under the table top


def test_arm_driven_into_the_table_stops_on_it(cfg):
    """A joint PD whose target puts the wrist 2 cm below the table top: all link capsules collide,
    the wrist stops on the table and the strike is reported; with link collision off it goes through."""
    def run(collide: bool):
        model = twin.build_model(cfg, robot_gravcomp=True)
        if not collide:
            model.geom_contype[:] = 0
        data = mujoco.MjData(model)
        qa, da = twin.joint_qpos_adr(model), twin.joint_dof_adr(model)
        q0 = np.array([0.0, -1.40, 0.0, 1.0, 0.0, 1.6, 0.0])   # wrist 1 cm above the table
        qt = np.array([0.0, -1.45, 0.0, 1.0, 0.0, 1.6, 0.0])   # target: wrist 2 cm into it
        data.qpos[qa] = q0
        peak = 0.0
        for _ in range(3000):
            data.ctrl[:] = 300.0 * (qt - data.qpos[qa]) - 20.0 * data.qvel[da]
            twin.physics_step(model, data)
            peak = max(peak, twin.contact_forces(model, data).links_table)
        g = model.geom(f"{twin.LINK_COLLISION_PREFIX}lwr_link_7").id
        R, h, r = data.geom_xmat[g].reshape(3, 3), model.geom_size[g, 1], model.geom_size[g, 0]
        low = min((data.geom_xpos[g] + s * h * R[:, 2])[2] for s in (-1, 1)) - r
        return peak, twin.contact_forces(model, data).links_table, low - cfg.frames.b_p_ws[2]

    peak, final, height = run(True)
    assert final > 5.0 and peak >= final and height > -1e-3
    peak, final, height = run(False)
    assert peak == 0.0 and height < -0.015


def _press_and_drag(cfg, scene, F, v=0.02, t_press=1.0, t_end=2.0):
    """PressController presses the object with F, then drags it along x_ws at v; returns per-tick
    (hand-on-object x force, object-table normal force, object x velocity) after a 0.5 s transient."""
    model = twin.build_model(cfg, scene)
    data = mujoco.MjData(model)
    ctrl = twin.PressController(cfg, model)
    data.qpos[twin.joint_qpos_adr(model)] = twin.press_start_q(cfg, scene)
    p0 = twin.ws_to_b(cfg, (*scene.object_xy_ws, scene.table_height_offset + scene.object_size[2]))
    R, dof = twin.b_R_ws(cfg), model.body_dofadr[twin.object_body_id(model)]
    out = []
    for k in range(round(t_end / model.opt.timestep)):
        t = k * model.opt.timestep
        mujoco.mj_forward(model, data)
        ctrl(data, p0 + R @ np.array([v * max(0.0, t - t_press), 0.0, 0.0]), F, v_des=(v if t > t_press else 0.0, 0.0))
        twin.physics_step(model, data)
        if t > t_press + 0.5:
            cf = twin.contact_forces(model, data)
            out.append((cf.hand_object_ws[0], cf.object_table, data.qvel[dof], cf.hand_object))
    return np.array(out)


@pytest.mark.parametrize("scale", [1.0, 1.5])
def test_table_friction_is_coulomb_at_two_pressing_forces(cfg, scale):
    """Sliding at constant speed, the drag force is mu N with N = pressing force + weight, at 5 N and 15 N."""
    scene = twin.SceneParams(friction_scale=scale)
    mu = scene.friction_object_table * scale
    for F in (5.0, 15.0):
        r = _press_and_drag(cfg, scene, F)
        fx, n, v_obj, f_ho = r.T
        assert np.all(v_obj > 0.015)  # it slides with the hand
        weight = scene.object_mass * 9.81  # the model's gravity is (0, 0, -9.81), the table level
        np.testing.assert_allclose(n, f_ho + weight, rtol=1e-9)  # N: what the hand pushes + the weight
        assert abs(f_ho.mean() - F) < 0.1
        np.testing.assert_allclose(fx / n, mu, rtol=2e-3)


def test_thin_object_lies_on_the_table_and_friction_holds_it(cfg, mj_model):
    """Bottom face on the table top (z_ws = 0); untouched, the table friction keeps it in place."""
    scene, data = twin.SceneParams(), mujoco.MjData(mj_model)
    dof, body = twin.joint_dof_adr(mj_model), twin.object_body_id(mj_model)
    mujoco.mj_forward(mj_model, data)
    start = data.xpos[body].copy()
    for _ in range(round(1.0 / mj_model.opt.timestep)):
        mujoco.mj_forward(mj_model, data)
        data.qfrc_applied[dof] = data.qfrc_bias[dof]  # the arm (q = 0, straight up) is held at rest
        data.xfrc_applied[body, 0] = 0.5 * scene.friction_object_table * scene.object_mass * 9.81  # below mu m g
        twin.physics_step(mj_model, data)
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


@pytest.mark.parametrize("offset", [-0.01, 0.01])
def test_table_height_offset_moves_the_true_table_and_the_object_not_the_ws_frame(cfg, offset):
    model = twin.build_model(cfg, twin.SceneParams(table_height_offset=offset))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    b_R_ws, b_p_ws = twin.b_R_ws(cfg), np.array(cfg.frames.b_p_ws)
    g = model.geom(twin.TABLE_GEOM).id
    top = data.geom_xpos[g] + data.geom_xmat[g].reshape(3, 3) @ np.array([0.0, 0.0, model.geom_size[g, 2]])
    assert (b_R_ws.T @ (top - b_p_ws))[2] == pytest.approx(offset, abs=1e-12)
    obj = twin.object_body_id(model)
    bottom = (b_R_ws.T @ (data.xpos[obj] - b_p_ws))[2] - model.geom_size[model.geom(twin.OBJECT_GEOM).id, 2]
    assert bottom == pytest.approx(offset, abs=1e-12)
    np.testing.assert_allclose(data.site_xpos[model.site(twin.WS_SITE).id], b_p_ws, atol=1e-15)


def test_object_mass_and_friction_scales_change_the_true_plant(cfg):
    nominal = twin.SceneParams()
    model = twin.build_model(cfg, twin.SceneParams(object_mass_scale=2.0, friction_scale=0.5))
    ref = twin.build_model(cfg, nominal)
    obj = twin.object_body_id(model)
    assert model.body_mass[obj] == pytest.approx(2.0 * nominal.object_mass)
    np.testing.assert_allclose(model.body_inertia[obj], 2.0 * ref.body_inertia[obj])
    dof = model.body_dofadr[obj]
    # at rest (compiled) and after a step, the frictionloss is mu N = (0.5 mu) (2 m) g
    data = mujoco.MjData(model)
    twin.physics_step(model, data)
    assert model.dof_frictionloss[dof] == pytest.approx(0.5 * nominal.friction_object_table * 2.0 * nominal.object_mass * 9.81)
    with pytest.raises(ValueError, match="SceneParams.stiffness_scale"):
        twin.SceneParams(stiffness_scale=0.0)


def test_stiffness_scale_scales_the_measured_contact_stiffness(cfg):
    """At 2..6 N (at x0.2 the pad sinks 2 mm of the 3 mm object; more and it meets the table)."""
    k_1 = twin.measure_contact_stiffness(cfg, twin.SceneParams(), forces=(2.0, 6.0))[0]
    for scale in (0.2, 5.0):
        k_s = twin.measure_contact_stiffness(cfg, twin.SceneParams(stiffness_scale=scale), forces=(2.0, 6.0))[0]
        assert k_s / k_1 == pytest.approx(scale, rel=0.05), (scale, k_s / k_1)


@pytest.mark.parametrize("cone", ["elliptic", "pyramidal"])
def test_contact_forces_sign_and_balance_while_pressing(cfg, cone):
    """Pressing 10 N at rest: the hand pushes the object down (ws z < 0) with the normal force it
    reports, the table carries that plus the object's weight, nothing touches the table but the object."""
    scene = twin.SceneParams(cone=cone)
    model = twin.build_model(cfg, scene)
    data = mujoco.MjData(model)
    ctrl = twin.PressController(cfg, model)
    data.qpos[twin.joint_qpos_adr(model)] = twin.press_start_q(cfg, scene)
    p_des = twin.ws_to_b(cfg, (*scene.object_xy_ws, scene.object_size[2]))
    for _ in range(1500):
        mujoco.mj_forward(model, data)
        ctrl(data, p_des, 10.0)
        twin.physics_step(model, data)
    cf = twin.contact_forces(model, data)
    assert cf.hand_object == pytest.approx(10.0, rel=1e-2)
    assert cf.hand_object_ws[2] == pytest.approx(-cf.hand_object, rel=1e-6)
    assert np.linalg.norm(cf.hand_object_ws[:2]) < 0.05 * cf.hand_object
    assert cf.object_table == pytest.approx(cf.hand_object + scene.object_mass * 9.81, rel=1e-9)
    assert cf.hand_table == 0.0 and cf.links_table == 0.0
    # the fast path (forces read from efc_force) equals MuJoCo's mj_contactForce
    ids = twin._ids(model)
    rows = list(range(data.ncon))
    assert ids.efc_direct == (cone == "elliptic") and rows
    np.testing.assert_array_equal(twin._frame_forces(model, data, ids, rows),
                                  twin._frame_forces(model, data, dataclasses.replace(ids, efc_direct=False), rows))
