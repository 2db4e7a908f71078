"""URDF joint damping is one model for law and twin: the twin applies it (MuJoCo passive forces equal
-b qdot), the runtime compensates it (joint_viscous) wherever a one-sample-old velocity can do so
stably, and says where it cannot."""

import shutil

import mujoco
import numpy as np

from conftest import CONFIG, ROOT
from hicgen.robot import Robot
from hicgen.sim import twin


def test_the_twin_applies_the_urdf_damping_and_the_runtime_compensates_it():
    robot = Robot.load(ROOT / "hicgen/robots/panda/robot.toml")
    b = np.array([robot.imported.dynamics[j][0] for j in robot.joint_names])
    assert np.all(b > 0)  # the Panda's URDF states 0.003 Nms/rad
    m = twin.build_model(robot.cfg)
    d = mujoco.MjData(m)
    dof = twin.joint_dof_adr(m)
    d.qpos[twin.joint_qpos_adr(m)] = robot.q_home
    d.qvel[dof] = np.linspace(-1.0, 1.0, robot.n)
    mujoco.mj_forward(m, d)
    assert np.allclose(d.qfrc_passive[dof], -b * d.qvel[dof], rtol=1e-12, atol=1e-15)
    assert np.array_equal(robot.params["joint_viscous"], b)


def test_damping_too_large_for_the_sample_rate_is_left_passive(tmp_path):
    """b dt > 0.5 M_ii: compensating it with the previous sample's velocity would be unstable."""
    shutil.copy(CONFIG, tmp_path / "robot.toml")
    urdf = (CONFIG.parent / "lwr4plus.urdf").read_text()
    assert '<dynamics damping="0" friction="0"/>' in urdf
    parts = urdf.split('<dynamics damping="0" friction="0"/>')
    parts[-2] += '<dynamics damping="40" friction="0"/>'  # the last joint, a6, heavily damped
    (tmp_path / "lwr4plus.urdf").write_text('<dynamics damping="0" friction="0"/>'.join(parts[:-1]) + parts[-1])
    robot = Robot.load(tmp_path / "robot.toml")
    assert robot.imported.dynamics["a6"][0] == 40.0
    assert robot.params["joint_viscous"][-1] == 0.0 and np.all(robot.params["joint_viscous"][:-1] == 0.0)
    assert any("'a6'" in n and "not compensated" in n for n in robot.notes)
