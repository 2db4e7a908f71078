"""Every shipped robot runs its task (issue 9, "Ship"): a short closed-loop run of drag_to_edge from its
vendor URDF with the gain-design rule passes every gate; the hand's collision geometry stays above the
pad (the Panda's hand-to-TCP capsule reached 3 cm below E and hit the table on the descent); the
task's IK solutions keep every joint inside its limits (the Panda's tool yaw)."""

import dataclasses

import mujoco
import numpy as np
import pytest

from conftest import ROOT, SHIPPED
from hicgen.ik import IKSolver
from hicgen.robot import Robot
from hicgen.sim import twin
from hicgen.sim.plant import PlantParams
from hicgen.tasks.drag_to_edge import drag_distance
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.geometry import Rz, scene_of_geometry
from hicgen.tasks.params import CalibrationParams
from hicgen.tasks.setup import Setup


def config(name):
    return ROOT / "hicgen/robots" / name / "robot.toml"


@pytest.mark.parametrize("name", SHIPPED)
def test_hand_collision_capsules_stay_above_the_pad(name):
    """Every collision capsule on a body rigidly attached to E ends, radius included, at or above the
    pad's top face (z_E points back up the tool): the pad's corner spheres are the hand's bottom."""
    cfg = Robot.load(config(name)).cfg
    scene = scene_of_geometry(cfg.task.geometry)
    model = twin.build_model(cfg, scene)
    data = mujoco.MjData(model)
    data.qpos[twin.joint_qpos_adr(model)] = Robot.load(config(name)).q_home
    mujoco.mj_forward(model, data)
    e = model.body(cfg.frames.end_effector).id
    R_E, p_E = data.xmat[e].reshape(3, 3), data.xpos[e]
    hand = [g for g in range(model.ngeom) if (model.geom(g).name or "").startswith(twin.LINK_COLLISION_PREFIX)
            and model.body_weldid[model.geom_bodyid[g]] == model.body_weldid[e]]
    assert hand, f"{name}: no collision capsule on the hand (the check would be vacuous)"
    for g in hand:
        r, half = model.geom_size[g][:2]
        axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
        z = [(R_E.T @ (data.geom_xpos[g] + s * half * axis - p_E))[2] - r for s in (-1.0, 1.0)]
        assert min(z) >= scene.pad_size[2] - 1e-9, \
            f"{name}: {model.geom(g).name} reaches z_E = {min(z):.4f} m, below the pad's top {scene.pad_size[2]} m"


@pytest.mark.parametrize("name", SHIPPED)
def test_task_poses_keep_every_joint_inside_its_limits(name):
    """IK of the task's poses (tool down at the configured yaw: start, hover, touch, drag end, wipe
    circle) keeps every joint at least 0.3 rad inside its limits (the Panda needs the last joint turned
    by pi/4 for yaw 0 with its E; a yaw outside the range forces a contorted arm)."""
    robot = Robot.load(config(name))
    g, p = robot.cfg.task.geometry, robot.cfg.task.drag
    ik = IKSolver(robot.model, robot.cfg.frames.end_effector, robot.ws)
    x0, y0, z = *g.object_xy_ws, g.object_top_z
    d = drag_distance(g, p)
    targets = [(x0, y0, p.calibration.height), (x0, y0, z + p.hover), (x0, y0, z), (x0 + d, y0, z)]
    targets += [(x0 + g.wipe_radius * np.cos(a), y0 - g.wipe_radius + g.wipe_radius * np.sin(a), z)
                for a in np.linspace(0.0, 2 * np.pi, 6, endpoint=False)]
    lo, hi = robot.q_lower, robot.q_upper
    for t in targets:
        q = ik.solve(t, Rz(g.tool_yaw), robot.q_home, np.random.default_rng(0))
        margin = np.minimum(q - lo, hi - q)
        j = int(np.argmin(margin))
        assert margin[j] >= 0.3, f"{name}: joint {robot.joint_names[j]} {margin[j]:.3f} rad from its limit at ws {t}"


@pytest.mark.parametrize("name", SHIPPED)
def test_short_task_passes_every_gate(name):
    """drag_to_edge from the vendor URDF with the robot's config (gain design at the touch), shortened
    phases, one seed, the payload from the twin: every gate passes and the design ran."""
    from hicgen import load_controller

    robot = Robot.load(config(name))
    ctrl = load_controller(ROOT / "generated" / name, config=config(name))
    setup = Setup.build(robot.cfg, ctrl)
    p = dataclasses.replace(robot.cfg.task.drag, approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.3,
                            drag_time=2.5, calibration=CalibrationParams(enabled=False))
    assert p.gain_design, f"{name}: [task.contact] gain_design is off"
    o = run_one(setup, RunSpec("drag_to_edge", p, PlantParams(scene=scene_of_geometry(robot.cfg.task.geometry)), {}, 0))
    assert o.passed, f"{name}: failed {[(k, o.gates[k]['value']) for k in o.failed_gates]} ({o.metrics.get('failure')})"
    d = o.result.results["gain_design"]
    assert d["K_f_Lambda_n"] <= p.design_transmission + 1e-9 and d["omega_n"] * d["dt"] <= p.design_omega_dt + 1e-12
