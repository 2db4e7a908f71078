"""The twin plant's per-tick fast paths give exactly what the plain ones give: TwinPlant.write_truth equals
flatten_truth(truth()) bit for bit, the contact forces' table normal equals twin.table_normal_force (the value
physics_step reuses), the identity-table shortcut of contact_forces equals the rotation products, and the
block-drawn sensor noise is the one-draw-per-reading stream."""

import dataclasses

import numpy as np
import pytest

from conftest import GEN
from hicgen import load_controller
from hicgen.sim import twin
from hicgen.sim.plant import PlantParams, TwinPlant, flatten_truth, truth_columns
from hicgen.sim.sensor import FTSensor, SensorParams
from hicgen.tasks.geometry import scene_of_geometry
from hicgen.tasks.stepper import Stepper


@pytest.fixture(scope="module")
def pressing(robot):
    """The LWR4+ twin with the runtime pressing 5 N on the object (started 2 mm above it): (plant, tick())."""
    ctrl = load_controller(GEN)
    cfg = robot.cfg
    geo = cfg.task.geometry
    plant = TwinPlant(cfg, PlantParams(scene=scene_of_geometry(geo)))
    from hicgen.ik import IKSolver

    q0 = IKSolver(robot.model, cfg.frames.end_effector, robot.ws).solve(
        (*geo.object_xy_ws, geo.object_size[2] + geo.surface_layer + 0.002), np.eye(3), robot.q_home,
        np.random.default_rng(0))
    plant.reset(q0)
    st = plant.static_truth()
    rt = ctrl.runtime({**ctrl.config_params(), "theta_ft": np.r_[st["payload_mass"], st["payload_mass"] * st["payload_com"],
                                                                 st["sensor_bias"]]})
    step = Stepper(rt)
    step.ref[:] = np.r_[ctrl.law.forward_kinematics(q=q0)["x"], np.zeros(12), [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]]

    def tick():
        m = plant.read()
        tau, _ = step.hic(m.q, m.w_meas, step.ref)
        plant.apply(tau)
        return plant

    for _ in range(800):  # down onto the object
        tick()
        plant.step()
    assert twin.contact_forces(plant.model, plant.data).hand_object > 1.0
    return plant, tick


def test_write_truth_equals_the_flattened_truth_and_reuses_the_table_normal(pressing):
    plant, tick = pressing
    width = sum(int(np.prod(s)) if s else 1 for s in truth_columns(len(plant.qadr), tuple(plant.bodies)).values())
    a, b = np.empty(width), np.empty(width)
    pressed = 0
    for k in range(500):
        tick()
        flatten_truth(plant.truth(), tuple(plant.bodies), a)
        plant.write_truth(b)
        assert np.array_equal(a, b, equal_nan=True), k
        c = twin.contact_forces(plant.model, plant.data)
        assert c.table_normal == twin.table_normal_force(plant.model, plant.data), k
        pressed += c.hand_object > 1.0
        plant.step()
    assert pressed == 500  # the hand was on the object: the contact terms were exercised


def test_contact_forces_identity_table_shortcut_is_exact(pressing, monkeypatch):
    """ws_R_table = I: the shortcut (no products) equals R^T f and f . R[:, 2] bit for bit."""
    plant, tick = pressing
    ids = twin._ids(plant.model)
    assert ids.table_axes_world
    for _ in range(200):
        tick()
        plant.step()
        fast = twin.contact_forces(plant.model, plant.data)
        monkeypatch.setitem(twin._IDS, plant.model, dataclasses.replace(ids, table_axes_world=False))
        slow = twin.contact_forces(plant.model, plant.data)
        monkeypatch.setitem(twin._IDS, plant.model, ids)
        assert fast.hand_object > 1.0
        for field in dataclasses.fields(fast):
            assert np.array_equal(getattr(fast, field.name), getattr(slow, field.name)), field.name


@pytest.mark.parametrize("params", [SensorParams(), SensorParams(drift=(0.1, 0, 0, 0, 0.01, 0), lowpass_hz=30.0)])
def test_block_drawn_sensor_noise_is_the_per_reading_stream(params):
    """The reading a sensor with one rng.normal(0, 1, 6) per reading would give (the stream and the model of
    hicgen/sim/sensor.py's docstring), written out here independently, across a reset and several blocks."""
    sensor, rng = FTSensor(params, np.random.default_rng(7), 1e-3), np.random.default_rng(7)
    std = np.r_[np.full(3, params.noise_std[0]), np.full(3, params.noise_std[1])]
    w = np.random.default_rng(1).normal(0.0, 50.0, (2 * FTSensor.NOISE_BLOCK + 10, 6))
    state, k = None, 0
    for i, w_true in enumerate(w):
        if i == FTSensor.NOISE_BLOCK // 2:
            sensor.reset()
            state, k = None, 0
        raw = np.clip(w_true + np.asarray(params.bias) + np.asarray(params.drift) * (k * 1e-3)
                      + rng.normal(0.0, 1.0, 6) * std, -np.asarray(params.saturation), np.asarray(params.saturation))
        k += 1
        if params.lowpass_hz:
            beta = 1.0 - np.exp(-2 * np.pi * params.lowpass_hz * 1e-3)
            state = raw if state is None else state + beta * (raw - state)
            raw = state
        assert np.array_equal(sensor.read(w_true), raw), i


def test_the_log_row_from_truth_parts_equals_the_row_from_the_truth(pressing):
    """RunLog.record_plant (the twin's truth_parts: one tuple, one concatenate) writes the row RunLog.record
    writes from the Truth, bit for bit, while the hand presses on the object."""
    from types import SimpleNamespace

    from hicgen.tasks.runlog import RunLog

    plant, tick = pressing
    bodies = tuple(plant.bodies)
    fast, plain = RunLog(len(plant.qadr), bodies, capacity=8), RunLog(len(plant.qadr), bodies, capacity=8)
    rng = np.random.default_rng(3)
    for k in range(50):
        tick()
        m = plant.read()
        tau, ref = rng.normal(size=len(plant.qadr)), rng.normal(size=24)
        d = SimpleNamespace(latched=k % 3, ws_F=rng.normal(size=3), x=rng.normal(size=6))
        fast.record_plant(k % 5, m, tau, 7 * k, d.latched, d.ws_F, d.x, ref, plant)
        plain.record(k % 5, m, tau, 7 * k, d, ref, plant.truth())
        plant.step()
    assert fast.rows[:fast.k].tobytes() == plain.rows[:plain.k].tobytes()
    a, b = fast.arrays(), plain.arrays()
    assert list(a.cols) == list(b.cols) and a.F_hand_object.min() > 1.0


def test_physics_steps_are_physics_step_in_turn(pressing):
    """twin.physics_steps(n) (what TwinPlant.step runs per control period) leaves the MjData physics_step
    called n times leaves, bit for bit, with and without a known first table normal."""
    import copy

    plant, tick = pressing
    tick()
    for normal in (None, twin.contact_forces(plant.model, plant.data).table_normal):
        m1, m2 = copy.copy(plant.model), copy.copy(plant.model)
        d1, d2 = copy.copy(plant.data), copy.copy(plant.data)
        twin.physics_steps(m1, d1, 10, normal)
        twin.physics_step(m2, d2, normal)
        for _ in range(9):
            twin.physics_step(m2, d2)
        assert d1.ncon > 0 and d1.qpos.tobytes() == d2.qpos.tobytes() and d1.qvel.tobytes() == d2.qvel.tobytes()
        assert m1.dof_frictionloss.tobytes() == m2.dof_frictionloss.tobytes()
