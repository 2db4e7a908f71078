"""The task in closed loop on the MuJoCo twin (shortened; `make demo` runs the full one over 5 seeds)."""

import dataclasses
import json

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.sim.demo import run_demo, run_seed
from hicgen.sim.loop import LoopParams
from hicgen.sim.scenarios import TaskParams

SHORT = TaskParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.4, drag_time=2.5,
                   calibration_poses=6, calibration_move=0.6, calibration_settle=0.3, calibration_samples=50)


@pytest.fixture(scope="module")
def ctrl():
    return load_controller(ROOT / "generated/lwr4plus")


@pytest.mark.parametrize("seed", [11, 12])
def test_shortened_task_passes_every_gate_at_1khz(cfg, ctrl, seed):
    _, metrics, gates, error = run_seed(cfg, ctrl, seed, SHORT, LoopParams())
    assert error is None, error
    failed = {k: g for k, g in gates.items() if not g["pass"]}
    assert not failed, failed
    assert metrics["calibration"]["mass_error_rel"] < 0.01


def test_shortened_task_passes_at_300hz_with_zero_order_hold(cfg, ctrl):
    """The seed's real-robot rate: physics at 3 kHz, controller every 10th step (3.33 ms), torque held.
    The velocity observer's bandwidth is set in Hz (velocity_cutoff_hz), so the same configuration
    holds at 300 Hz (the old first-order filter needed its alpha changed by hand)."""
    from hicgen.sim.twin import SceneParams

    loop = LoopParams(control_hz=300.0, scene=SceneParams(timestep=1.0 / 3000.0))
    task, _, gates, error = run_seed(cfg, ctrl, 3, SHORT, loop)
    assert task.sim.decimation == 10 and error is None, error
    failed = {k: g for k, g in gates.items() if not g["pass"]}
    assert not failed, failed


def test_a_task_configured_to_fail_reports_the_failed_gate(cfg, ctrl, tmp_path):
    """Damage limit below the set force: the run completes and says which gate failed."""
    task = dataclasses.replace(SHORT, damage_factor=0.8)
    summary = run_demo(cfg, ctrl, tmp_path, seeds=(0,), task=task, render=False, plots=False)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert not saved["passed"] and not saved["gates"]["force_max_over_damage_limit"]["pass"]
    assert saved["gates"]["force_error_median_pct"]["pass"]
    assert summary["gates"]["force_max_over_damage_limit"]["value"] > 1.0


def test_a_faulted_run_still_writes_its_log_and_gates(cfg, ctrl, tmp_path, monkeypatch):
    """The F/T sensor dead from 9 s on (beyond ft_timeout_samples): the controller latches
    FT_INVALID and retracts, the demo still writes out. (A single bad sample is held over: no fault.)"""
    from hicgen.sim import sensor

    original = sensor.FTSensor.read
    calls = {"n": 0}

    def flaky(self, w_true):
        calls["n"] += 1
        w = original(self, w_true)
        return w * np.nan if calls["n"] >= 9000 else w

    monkeypatch.setattr(sensor.FTSensor, "read", flaky)
    run_demo(cfg, ctrl, tmp_path, seeds=(0,), task=SHORT, render=False, plots=False)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert not saved["gates"]["faults"]["pass"] and not saved["passed"]
    log = np.load(tmp_path / "log_seed0.npz")
    assert np.all(np.isfinite(log["tau"])) and log["latched"].max() > 0


def test_seed_force_gains_need_the_ft_filter_with_a_sensed_payload(cfg, ctrl):
    """The seed's K_f = 2 on its foam: the F/T reading also carries the 0.818 kg hand's inertial force,
    so direct force control feeds back K_f m z'' one sample late; K_f m = 1.6 > 1 limit-cycles, and a
    30 Hz first-order filter on the reading breaks that loop (seed_scenarios, `make scenarios`)."""
    from hicgen.sim.seed_scenarios import QUICK
    from hicgen.sim.twin import FOAM

    results = {}
    for cutoff in (0.0, 30.0):
        loop = LoopParams(scene=FOAM, controller={"K_f": [2.0] * 3, "B_f": [25.0] * 3, "ft_cutoff_hz": [cutoff]})
        _, metrics, gates, error = run_seed(cfg, ctrl, 0, QUICK, loop, calibrate=False)
        assert error is None, error
        results[cutoff] = gates
    assert not results[0.0]["force_error_median_pct"]["pass"]
    assert all(g["pass"] for g in results[30.0].values()), results[30.0]
