"""A wall or ceiling mount is data: [robot.mount] rotates gravity in the base; the exporter, the law,
the reference and the twin all use it (the LWR4+ on a tilted mount, gravity in the law)."""

import shutil

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from conftest import CONFIG, EXPORTER, null_inputs, rel_err
from hicgen import load_controller
from hicgen.artifacts import ensure_primitives
from hicgen.codegen.generate import generate
from hicgen.reference import ReferenceLaw
from hicgen.robot import Robot
from hicgen.sim import twin

MOUNT = "[robot.mount]\nposition = [0.0, 0.0, 1.2]\nrpy = [0.4, -1.3, 0.2]\n\n[frames]"


@pytest.fixture(scope="module")
def mounted(tmp_path_factory):
    d = tmp_path_factory.mktemp("mount")
    shutil.copy(CONFIG.parent / "lwr4plus.urdf", d)
    text = CONFIG.read_text().replace("gravity_compensated_by_robot = true", "gravity_compensated_by_robot = false")
    (d / "robot.toml").write_text(text.replace("[frames]", MOUNT, 1))
    robot = Robot.load(d / "robot.toml")
    prims, key = ensure_primitives(robot, EXPORTER)
    generate(robot, prims, d / "gen", key)
    return robot, load_controller(d / "gen")


def test_gravity_is_rotated_into_the_base(mounted):
    robot, _ = mounted
    w_R_b = pin.rpy.rpyToMatrix(np.array([0.4, -1.3, 0.2]))
    assert np.allclose(robot.gravity_b, w_R_b.T @ [0, 0, -9.81], atol=1e-15)
    assert np.allclose(robot.model.gravity.linear, robot.gravity_b)


def test_mounted_law_equals_the_reference(mounted):
    robot, ctrl = mounted
    ref = ReferenceLaw(robot)
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(60):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        kw = dict(q=q, qd=rng.normal(0, 0.5, 7), w_S=rng.normal(0, 5, 6), x_des=rng.normal(0, 0.2, 6),
                  xd_des=np.zeros(6), xdd_des=np.zeros(6), F_des=np.zeros(3), s=np.zeros(3), K=np.full(6, 300.0),
                  D=np.full(6, 30.0), c=np.ones(3), K_f=np.full(3, 0.1), B_f=np.full(3, 40.0),
                  **null_inputs("elbow", 7, rng), pivot_bound=1e-12, mu_fallback=1e-3, cos_min=0.05)
        exp = ref.hic_tau(**kw)
        if np.linalg.cond(np.linalg.inv(exp["Lambda_S"])) > 1e7:
            continue
        assert rel_err(ctrl.law.hic_tau(**kw)["tau"], exp["tau"]) < 1e-10
        zero = np.zeros(7)
        a_kw = dict(q=q, qd=zero, q_d=q, qd_d=zero, qdd_d=zero, K_p=zero, K_d=zero)
        G = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
        assert rel_err(ctrl.law.approach_tau(**a_kw)["tau"], G) < 1e-10  # at rest: the mounted gravity
        checked += 1
    assert checked > 40
    w = ctrl.law.ft_gravity(q=q)["s_g"]
    assert np.allclose(w, ref.ft_gravity(q)["s_g"], atol=1e-12)


def test_the_twin_falls_the_mounted_way(mounted):
    robot, _ = mounted
    m = twin.build_model(robot.cfg)
    d = mujoco.MjData(m)
    dof, qadr = twin.joint_dof_adr(m), twin.joint_qpos_adr(m)
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        d.qpos[qadr], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        G = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
        assert rel_err(d.qfrc_bias[dof], G) < 1e-8
