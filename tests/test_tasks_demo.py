"""`hicgen demo` and `hicgen scenarios` exit non-zero when a gate fails (issue 8, item 4); the demo
runs its seeds in parallel and writes strict-JSON summaries, logs and plots even for a failed run."""

import dataclasses
import json

import pytest

from conftest import CONFIG
from hicgen import cli
from hicgen.tasks import demo, seed_scenarios
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams, GateLimits

SHORT = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.3, drag_time=2.0,
                         calibration=CalibrationParams(enabled=False))


def strict_json(path):
    return json.loads(path.read_text(), parse_constant=lambda c: pytest.fail(f"{path.name} holds {c}"))


def test_a_failing_gate_fails_hicgen_demo(tmp_path, monkeypatch):
    monkeypatch.setattr(demo, "DEMO_PARAMS", dataclasses.replace(SHORT, gates=GateLimits(damage_factor=0.8)))
    monkeypatch.setattr(demo, "DEMO_WIPE", None)
    monkeypatch.setattr(demo, "DEMO_300HZ", False)
    assert cli.main(["demo", "--config", str(CONFIG), "--out", str(tmp_path), "--seeds", "2", "--no-render"]) == 1
    s = strict_json(tmp_path / "summary.json")
    assert not s["passed"] and "seed1: force_max_over_damage_limit" in s["failed_gates"]
    assert {r["label"] for r in s["runs"]} == {"seed0", "seed1"} and s["timing"]["processes"] == 2
    assert (tmp_path / "log_seed1.npz").is_file() and (tmp_path / "force.png").is_file()


def test_a_passing_demo_exits_zero_and_plots_both_tasks(tmp_path, monkeypatch):
    monkeypatch.setattr(demo, "DEMO_PARAMS", SHORT)
    monkeypatch.setattr(demo, "DEMO_WIPE", demo.WipeParams(wipe_time=3.0, approach_time=2.0, hold_time=0.3,
                                                           calibration=CalibrationParams(enabled=False)))
    monkeypatch.setattr(demo, "DEMO_300HZ", False)
    assert cli.main(["demo", "--config", str(CONFIG), "--out", str(tmp_path), "--seeds", "1", "--no-render"]) == 0
    s = strict_json(tmp_path / "summary.json")
    assert s["passed"] and s["groups"]["wipe"]["passed"]
    for name in ("force.png", "pose_errors.png", "torques.png", "object.png", "wipe_force.png", "wipe_pose_errors.png"):
        assert (tmp_path / name).stat().st_size > 10_000, name


def test_scenarios_fail_when_a_gate_outcome_differs_from_its_expectation(tmp_path, monkeypatch):
    """A scenario claimed to pass every gate whose damage limit is below its force: exit 1, and
    scenarios.json is strict JSON."""
    wrong = dataclasses.replace(seed_scenarios.SCENARIOS[-1], name="designed, claimed to pass", F_step=None)
    params = dataclasses.replace(seed_scenarios.QUICK, drag_time=2.0, hold_time=0.3,
                                 gates=GateLimits(damage_factor=0.8))
    monkeypatch.setattr(seed_scenarios, "SCENARIOS", (wrong,))
    monkeypatch.setattr(seed_scenarios, "QUICK", params)
    monkeypatch.setattr(seed_scenarios.run, "__defaults__", (None, 0, (wrong,), params, None))
    assert cli.main(["scenarios", "--config", str(CONFIG), "--out", str(tmp_path)]) == 1
    rows = strict_json(tmp_path / "scenarios.json")
    assert rows[0]["gates_failed"] == ["force_max_over_damage_limit"] and not rows[0]["as_expected"]


def test_the_demo_runs_keep_every_core_busy_to_their_last_wave():
    """processes(): the fewest workers (one a core at least) whose last wave of runs still has a run for every
    core (7 runs on 2 cores: waves of 4 and 3, not a 7th run alone on one core)."""
    assert [demo.processes(n, 2) for n in range(1, 9)] == [1, 2, 3, 2, 3, 2, 4, 2]
    assert demo.processes(7, 1) == 1 and demo.processes(3, 8) == 3
    groups = [j.group for j in demo.dispatch_order([
        demo.Job(label, group, None) for label, group in (("s0", "seeds"), ("s1", "seeds"), ("h", "300hz"), ("w", "wipe"))])]
    assert groups == ["300hz", "wipe", "seeds", "seeds"]
