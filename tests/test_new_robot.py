"""A robot that is not shipped, from its vendor URDF and the README's steps alone (tests/data/xarm7:
no [controller] table, no URDF edit): it loads with the spec's defaults and the model-derived ones,
generates, its law equals the reference, its twin equals its model, and `hicgen home` finds a pose."""

import subprocess
import sys

import mujoco
import numpy as np
import pytest

from conftest import EXPORTER, ROOT, null_inputs, rel_err
from hicgen import load_controller
from hicgen import runtime_spec
from hicgen.artifacts import ensure_primitives
from hicgen.codegen.generate import generate
from hicgen.reference import ReferenceLaw
from hicgen.robot import Robot
from hicgen.sim import twin

CONFIG = ROOT / "tests/data/xarm7/robot.toml"


@pytest.fixture(scope="module")
def xarm(tmp_path_factory):
    robot = Robot.load(CONFIG)
    prims, key = ensure_primitives(robot, EXPORTER)
    out = tmp_path_factory.mktemp("xarm7") / "gen"
    generate(robot, prims, out, key)
    return robot, load_controller(out)


def test_defaults_fill_the_runtime_parameters(xarm):
    robot, _ = xarm
    p = robot.params
    for spec in runtime_spec.params_for("posture"):
        if spec.default is not None:
            assert np.allclose(p[spec.name], spec.default), spec.name
    assert np.allclose(p["c"], robot.compliance_default()) and np.all(p["c"] <= 1.0)
    assert np.allclose(p["tau_max"], robot.torque_limits)  # the URDF's effort limits
    assert any("not compensated" in n for n in robot.notes)  # joint 7's damping: too large for 1 kHz


def test_law_equals_the_reference(xarm):
    robot, ctrl = xarm
    ref = ReferenceLaw(robot)
    rng = np.random.default_rng(2)
    checked = 0
    for _ in range(80):
        q = rng.uniform(robot.q_lower, robot.q_upper)
        kw = dict(q=q, qd=rng.normal(0, 0.5, 7), w_S=rng.normal(0, 5, 6), x_des=rng.normal(0, 0.2, 6),
                  xd_des=rng.normal(0, 0.2, 6), xdd_des=rng.normal(0, 0.5, 6), F_des=rng.normal(0, 5, 3),
                  s=rng.uniform(0, 1, 3), K=np.full(6, 500.0), D=np.full(6, 40.0), c=np.full(3, 0.5),
                  K_f=np.full(3, 0.1), B_f=np.full(3, 40.0), **null_inputs("posture", 7, rng), pivot_bound=1e-12,
                  mu_fallback=1e-3, cos_min=0.05)
        exp = ref.hic_tau(**kw)
        if np.linalg.cond(np.linalg.inv(exp["Lambda_S"])) > 1e7 or exp["cos_theta"] < 0.05:
            continue
        assert rel_err(ctrl.law.hic_tau(**kw)["tau"], exp["tau"]) < 1e-10
        checked += 1
    assert checked > 50


def test_twin_equals_the_model(xarm):
    robot, _ = xarm
    import pinocchio as pin

    m = twin.build_model(robot.cfg)
    d = mujoco.MjData(m)
    dof = twin.joint_dof_adr(m)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, qd = rng.uniform(robot.q_lower, robot.q_upper), rng.normal(0, 1, 7)
        d.qpos[twin.joint_qpos_adr(m)], d.qvel[dof] = q, qd
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        B = pin.crba(robot.model, robot.model.createData(), q)
        assert rel_err(M[np.ix_(dof, dof)], np.triu(B) + np.triu(B, 1).T) < 1e-8
        assert rel_err(d.qfrc_bias[dof], pin.rnea(robot.model, robot.model.createData(), q, qd, 0 * qd)) < 1e-8


def test_hicgen_home_prints_a_pose_inside_the_limits():
    proc = subprocess.run([sys.executable, "-m", "hicgen.cli", "home", "--config", str(CONFIG)], capture_output=True,
                          text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    line = next(l for l in proc.stdout.splitlines() if l.startswith("q_home"))
    q = np.array(eval(line.split("=", 1)[1]))  # noqa: S307  (our own printed list)
    robot = Robot.load(CONFIG)
    assert np.all(q >= robot.q_lower + 0.2 - 1e-4) and np.all(q <= robot.q_upper - 0.2 + 1e-4)
