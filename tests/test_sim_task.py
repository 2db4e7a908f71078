"""The drag_to_edge task in closed loop on the MuJoCo twin (shortened; `make demo` runs the full one over
5 seeds), through the plant, the runner and the gates from ground truth."""

import dataclasses
import json

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.sim import twin
from hicgen.sim.perturb import Perturbation
from hicgen.sim.plant import Measurement, PlantParams
from hicgen.tasks.demo import run_demo
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams, GateLimits
from hicgen.tasks.setup import Setup

SHORT = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.4, drag_time=2.5,
                         calibration=CalibrationParams(poses=6, move_time=0.6, joint_speed=2.0, settle=0.3, samples=50))
NO_CAL = dataclasses.replace(SHORT, calibration=CalibrationParams(enabled=False))


@pytest.fixture(scope="module")
def setup(cfg):
    return Setup.build(cfg, load_controller(ROOT / "generated/lwr4plus"))


def failed(o):
    return {k: g for k, g in o.gates.items() if not g["pass"]}


@pytest.mark.parametrize("seed", [11, 12])
def test_shortened_task_passes_every_gate_at_1khz(setup, seed):
    o = run_one(setup, RunSpec(params=SHORT, seed=seed))
    assert o.result.error is None, o.result.error
    assert not failed(o), failed(o)
    assert o.metrics["calibration"]["poses"] == 6 and o.gates["calibration_mass_error_pct"]["value"] < 1.0
    ended = {r.name: r.ended_by for r in o.result.records}
    assert ended["touch"] == "touch_force" and ended["drag"] == "timeout"


def test_shortened_task_passes_at_300hz_with_zero_order_hold(setup):
    """The seed's real-robot rate: physics at 3 kHz, controller every 10th step (3.33 ms), torque held.
    The velocity filter keeps its time constant dt (1 - alpha) / alpha ~ 3-4 ms: alpha = 0.5 here
    (0.2 at 1 kHz); with alpha = 0.2 at 300 Hz (13 ms) the attitude loop goes unstable."""
    plant = PlantParams(control_hz=300.0, scene=twin.SceneParams(timestep=1.0 / 3000.0))
    o = run_one(setup, RunSpec(params=SHORT, plant=plant, seed=3))  # the config as it is: the observer is set in Hz
    assert o.plant.decimation == 10 and o.result.error is None, o.result.error
    assert not failed(o), failed(o)


def test_a_task_configured_to_fail_reports_the_failed_gate(cfg, tmp_path):
    """Damage limit below the set force: the run completes and the summary says which gate failed."""
    params = dataclasses.replace(NO_CAL, gates=GateLimits(damage_factor=0.8))
    summary = run_demo(cfg, load_controller(ROOT / "generated/lwr4plus"), tmp_path, seeds=(0,), params=params,
                       also_300hz=False, wipe=None, render=False, plots=False)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert not saved["passed"] and not saved["gates"]["force_max_over_damage_limit"]["pass"]
    assert saved["failed_gates"] == ["seed0: force_max_over_damage_limit"]
    assert saved["gates"]["force_error_median_pct"]["pass"]
    assert summary["gates"]["force_max_over_damage_limit"]["value"] > 1.0


class NaNReading(Perturbation):
    """The F/T sensor dies at time t: NaN readings from then on (a single bad sample is ridden
    through by the runtime; more than ft_timeout_samples latch FT_INVALID)."""

    def __init__(self, t):
        self.t = t

    def on_measure(self, plant, m):
        if m.t >= self.t - 0.5 * plant.control_dt:
            return Measurement(m.t, m.q, m.w_meas * np.nan)
        return m


def test_a_faulted_run_stops_and_still_writes_its_log_and_gates(setup, tmp_path):
    """The F/T sensor dead mid-drag: the controller latches FT_INVALID and retracts, the task holds
    with the named failure while the runtime's reaction runs, and the log and gates are still written."""
    probe = run_one(setup, RunSpec(params=NO_CAL, seed=0))
    drag = next(r for r in probe.result.records if r.name == "drag")
    o = run_one(setup, RunSpec(params=NO_CAL, plant=PlantParams(perturbations=(NaNReading(drag.t_start + 1.0),)),
                               seed=0))
    assert o.result.status == "held" and o.result.failure == "controller_fault"
    assert [r.name for r in o.result.records][-2:] == ["drag", "hold"]
    assert not o.gates["faults"]["pass"] and not o.gates["task_completed"]["pass"]
    ws_z = o.view.ws_p_E()[:, 2]  # the runtime's RETRACT ran in the hold phase: the hand went up
    held = o.result.log.arrays().phase == o.task.index("hold")
    assert ws_z[held][-1] > ws_z[held][0] + 0.9 * setup.params["retract_distance"][0]
    o.save_log(tmp_path / "log.npz")
    log = np.load(tmp_path / "log.npz")
    assert np.all(np.isfinite(log["tau"])) and log["latched"].max() > 0


def test_seed_force_gains_need_the_ft_filter_with_a_sensed_payload(setup):
    """The seed's K_f = 2 on its foam: the F/T reading also carries the 0.818 kg hand's inertial force,
    so direct force control feeds back K_f m z'' one sample late; K_f m = 1.6 > 1 limit-cycles, and a
    30 Hz first-order filter on the reading breaks that loop (seed_scenarios, `make scenarios`)."""
    from hicgen.tasks.geometry import geometry_of_scene
    from hicgen.tasks.seed_scenarios import QUICK

    foam = setup.with_geometry(geometry_of_scene(twin.FOAM))
    results = {}
    for cutoff in (0.0, 30.0):
        spec = RunSpec(params=QUICK, plant=PlantParams(scene=twin.FOAM),
                       controller={"K_f": [2.0] * 3, "B_f": [25.0] * 3, "ft_cutoff_hz": [cutoff]})
        o = run_one(foam, spec)
        assert o.result.error is None, o.result.error
        results[cutoff] = o
    assert not results[0.0].gates["force_error_median_pct"]["pass"]
    assert not failed(results[30.0]), failed(results[30.0])
