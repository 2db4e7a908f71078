"""A second serial-chain robot (a made-up 6-DoF arm, tests/data/arm6) goes through the same pipeline:
export, derivation, code generation, compiled library, twin. Nothing in hicgen is LWR-specific."""

import mujoco
import numpy as np
import pytest

from conftest import EXPORTER, ROOT, null_inputs, rel_err
from hicgen import load_controller
from hicgen.artifacts import ensure_primitives
from hicgen.codegen.generate import generate
from hicgen.reference import ReferenceLaw
from hicgen.robot import Robot
from hicgen.sim import twin

CONFIG = ROOT / "tests/data/arm6/robot.toml"


@pytest.fixture(scope="module")
def arm6(tmp_path_factory):
    robot = Robot.load(CONFIG)
    out = tmp_path_factory.mktemp("arm6")
    prims, key = ensure_primitives(robot, EXPORTER)
    generate(robot, prims, out / "gen", key)
    return robot, robot.model, load_controller(out / "gen")


def test_second_robot_generated_law_equals_reference(arm6):
    robot, model, ctrl = arm6
    assert ctrl.n == 6 and ctrl.manifest["gravity_in_law"]
    ref = ReferenceLaw(robot)
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(120):
        q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        kw = dict(q=q, qd=rng.normal(0, 1, 6), w_S=rng.normal(0, 5, 6), x_des=rng.normal(0, 0.3, 6),
                  xd_des=rng.normal(0, 0.3, 6), xdd_des=rng.normal(0, 1, 6), F_des=rng.normal(0, 5, 3),
                  s=rng.uniform(0, 1, 3), K=rng.uniform(0, 1000, 6), D=rng.uniform(0, 80, 6), c=rng.uniform(0, 2, 3),
                  K_f=rng.uniform(0, 1, 3), B_f=rng.uniform(0, 60, 3),
                  **null_inputs("posture", 6, rng), pivot_bound=1e-12, mu_fallback=1e-3, cos_min=0.05)
        exp = ref.hic_tau(**kw)
        if np.linalg.cond(np.linalg.inv(exp["Lambda_S"])) > 1e7 or exp["cos_theta"] < 0.05:
            continue
        out = ctrl.law.hic_tau(**kw)
        for key in ("tau", "x", "xd", "a_cmd", "ws_F"):
            assert rel_err(out[key], exp[key]) < 1e-10, key
        # six joints, six task coordinates: the null projector is zero, gamma_0 has no effect
        assert np.abs(exp["null_projector"]).max() < 1e-8
        zero = np.zeros(6)
        a_kw = dict(q=q, qd=kw["qd"], q_d=q + 0.1, qd_d=zero, qdd_d=zero, K_p=np.full(6, 100.0), K_d=np.full(6, 20.0))
        assert rel_err(ctrl.law.approach_tau(**a_kw)["tau"], ref.approach_tau(**a_kw)) < 1e-10
        checked += 1
    assert checked > 60


def test_second_robot_runtime_and_twin(arm6):
    robot, model, ctrl = arm6
    rt = ctrl.runtime()
    q = np.array(robot.q_home)
    x = ctrl.law.forward_kinematics(q=q)["x"]
    w = np.r_[0.3, -0.2, 2.0, 0.01, 0.02, 0.0]
    for k in range(5):
        tau, st = rt.step_hic(q, w + 1e-4 * k, x)
    assert np.all(np.isfinite(tau)) and not (st & ctrl.fault_mask), ctrl.decode_status(st)
    m = twin.build_model(robot.cfg)
    d = mujoco.MjData(m)
    dof = twin.joint_dof_adr(m)
    rng = np.random.default_rng(2)
    import pinocchio as pin

    pd = model.createData()
    for _ in range(10):
        qq = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
        d.qpos[twin.joint_qpos_adr(m)] = qq
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        B = pin.crba(model, pd, qq)
        assert rel_err(M[np.ix_(dof, dof)], np.triu(B) + np.triu(B, 1).T) < 1e-8
