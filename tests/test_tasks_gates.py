"""Gates from ground truth: the damage gate covers the first touch, gates never read the controller's
own estimates, windows without samples fail, bodies are resolved at setup, JSON output is strict."""

import dataclasses
import json

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.config import ConfigError
from hicgen.sim.plant import PlantParams, TwinPlant
from hicgen.tasks import drag_to_edge
from hicgen.tasks.blocks import FORCE_Z, AxisMove, Hic, Hold, PressRamp, from_ref
from hicgen.tasks.experiment import RunSpec, dumps, run_one
from hicgen.tasks.gates import damage_ratio, evaluate, impedance_response
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
from hicgen.tasks.phases import Phase, Task
from hicgen.tasks.setup import Setup

QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.5, drag_time=2.0,
                         calibration=CalibrationParams(enabled=False))
SEED_GAINS = {"K_f": [3.0] * 3, "B_f": [45.0] * 3, "ft_cutoff_hz": [30.0]}  # the seed's, for its foam


@pytest.fixture(scope="module")
def setup(cfg):
    return Setup.build(cfg, load_controller(ROOT / "generated/lwr4plus"))


def old_touch(builder):
    """drag_to_edge with the touch as it was: position-controlled descent to 4 mm above the object,
    then z in force control with the force reference ramping in the air (the hand meets the object
    under force control at K_f F / B_f)."""
    def build(setup, p, rt_params, rng, dt):
        task, q0 = builder(setup, p, rt_params, rng, dt)
        z_pre, ramp = setup.geometry.object_top_z + 0.004, 1.0 / rt_params["s_rate"][0] + p.press_time
        old = [Phase("descend", Hic(AxisMove(2, lambda ctx: z_pre - from_ref(ctx)[2], 1.0)), 1.2, {"free", "descend"}),
               Phase("touch", Hic(Hold(), PressRamp(0.0, p.F_des, ramp), FORCE_Z), ramp + 0.5, {"touch", "press_ramp"})]
        i = [ph.name for ph in task.phases].index("descend")
        phases = task.phases[:i] + tuple(old) + task.phases[i + 3:]
        return Task(task.name, phases, task.gates, task.reactions, task.always, task.vars), q0
    return build


def test_the_damage_gate_catches_the_seed_gains_ringing_on_the_first_touch(setup, monkeypatch):
    """The seed's K_f = 3, B_f = 45 on the stiff pad (zeta = 0.11) with the old air-ramped touch rang to
    ~2.6 x F_des on contact and passed every gate, because the damage gate looked from press to unload."""
    from hicgen.tasks import experiment

    monkeypatch.setitem(experiment.TASKS, "drag_to_edge", old_touch(drag_to_edge.build))
    o = run_one(setup, RunSpec(params=QUICK, controller=SEED_GAINS))
    assert o.result.status == "completed"
    assert not o.gates["force_max_over_damage_limit"]["pass"], o.gates["force_max_over_damage_limit"]
    old_window = o.view.mask({"press", "drag", "step"})  # the old gate's press -> unload window
    assert damage_ratio(o.view, old_window) < 1.0
    # the guarded touch with the same gains stays under the limit
    monkeypatch.undo()
    guarded = run_one(setup, RunSpec(params=QUICK, controller=SEED_GAINS))
    assert guarded.gates["force_max_over_damage_limit"]["pass"], guarded.gates["force_max_over_damage_limit"]


@pytest.fixture(scope="module")
def run(setup):
    return run_one(setup, RunSpec(params=QUICK, seed=1))


def test_gates_read_truth_not_the_controllers_estimates(run):
    """Corrupting what the controller reported (its x and ws_F: a frame bug shared by law and FK) changes
    no gate value."""
    v = run.view
    bad = dataclasses.replace(v, log=type(v.log)(dict(v.log.cols, x=v.log.x + 0.05, ws_F=v.log.ws_F * 3.0)))
    again = evaluate(run.task.gates, bad)
    assert {k: g["value"] for k, g in again.items()} == {k: g["value"] for k, g in run.gates.items()}
    moved = dataclasses.replace(v, log=type(v.log)(dict(v.log.cols, b_p_E=v.log.b_p_E + [0.002, 0.0, 0.0])))
    assert not evaluate(run.task.gates, moved)["approach_position_error_mm"]["pass"]


def test_a_window_without_samples_fails_with_a_note(run):
    v = run.view
    cut = np.flatnonzero(v.mask({"drag"}))[0]
    short = dataclasses.replace(v, log=type(v.log)({k: a[:cut] for k, a in v.log.cols.items()}), status="aborted")
    g = evaluate(run.task.gates, short)
    for name in ("drag_compliance_deviation_mm", "overhang_m"):
        assert not g[name]["pass"] and g[name]["value"] is None and "no samples" in g[name]["note"]


def test_a_joint_name_where_a_body_is_needed_names_the_config_field(cfg):
    null = dataclasses.replace(cfg.null_space, position_frame="a3")  # a joint of the LWR URDF
    with pytest.raises(ConfigError, match=r"null_space\.position_frame.*'a3'.*joint"):
        TwinPlant(dataclasses.replace(cfg, null_space=null), PlantParams())


def test_impedance_response_matches_the_designed_ode_and_can_fail():
    dt, K, D, c = 1e-3, 1200.0, 50.0, 1.0
    t = np.arange(0, 3.0, dt)
    F = 1.8 * np.sign(np.sin(2 * np.pi * t / 1.5))  # friction flipping with the motion
    e = np.zeros_like(t)
    z = np.array([c * F[0] / K, 0.0])
    for k in range(len(t)):  # fine RK4 of e'' + D e' + K e = c F, F held over each sample
        e[k] = z[0]
        f = lambda s: np.array([s[1], c * F[k] - D * s[1] - K * s[0]])  # noqa: E731
        for _ in range(10):
            h = dt / 10
            k1 = f(z); k2 = f(z + h / 2 * k1); k3 = f(z + h / 2 * k2); k4 = f(z + h * k3)  # noqa: E702
            z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.max(np.abs(impedance_response(F, K, D, c, dt, c * F[0] / K) - e)) < 1e-9
    assert np.max(np.abs(impedance_response(F, 0.5 * K, D, c, dt, c * F[0] / K) - e)) > 1e-3  # 1 mm


def test_summaries_are_strict_json():
    text = dumps({"a": float("nan"), "b": [np.inf, np.float64(1.5)], "c": np.array([1, 2]), "d": np.bool_(True)})
    assert json.loads(text) == {"a": None, "b": [None, 1.5], "c": [1, 2], "d": True}
