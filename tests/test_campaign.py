"""`make campaign` (issue 10): the outcome classifier on synthetic run views (every class, and each
UNSAFE criterion it must not miss), the draws stay in the issue's ranges and are reproducible, the
criteria, a tiny campaign end to end on 2 processes, and a run made UNSAFE by switching the safety
layer off is classified UNSAFE (and is not with it on)."""

import dataclasses
import json

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.robot import Workspace
from hicgen.sim.plant import PlantParams
from hicgen.tasks import campaign, faults
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.gates import RunView
from hicgen.tasks.outcome import CLASSES, classify
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
from hicgen.tasks.runlog import LogData
from hicgen.tasks.setup import Setup

QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.4, drag_time=2.5,
                         calibration=CalibrationParams(enabled=False))
WS = Workspace(np.eye(3), np.array([0.5, 0.0, 0.1]))


def view(n=100, status="completed", failure=None, **changes) -> RunView:
    """A synthetic run: the pad at the object's centre pressing 5 N under force control, no fault."""
    cols = dict(t=np.arange(n) * 1e-3, F_hand_object=np.full(n, 5.0), F_hand_table=np.zeros(n),
                F_links_table=np.zeros(n), tau=np.zeros((n, 7)), latched=np.zeros(n, np.uint32),
                b_p_E=np.tile(WS.to_b([0.01, 0.0, 0.003]), (n, 1)), object_ws=np.tile([0.0, 0.0, 0.0015, 0.0], (n, 1)))
    ref = np.zeros((n, 24))
    ref[:, 20], ref[:, 23] = -5.0, 1.0  # F_des z, s z
    cols["ref"] = ref
    for k, v in changes.items():
        cols[k] = v
    return RunView(LogData(cols), None, [], {}, {"object_size": np.array([0.15, 0.10, 0.003])}, QUICK, {}, WS,
                   status, failure)


PASS = {"force_error_max_pct": {"pass": True}}
FAIL = {"force_error_max_pct": {"pass": False}}


def with_sample(col, k, value, n=100, shape=()):
    a = np.zeros((n, *shape)) if col != "F_hand_object" else np.full(n, 5.0)
    a[k] = value
    return a


def test_each_class():
    assert classify(view(), PASS).outcome == "success"
    c = classify(view(), FAIL)
    assert (c.outcome, c.cause) == ("degraded", "gates failed: force_error_max_pct")
    c = classify(view(status="retreated", failure="contact_lost"), FAIL)
    assert c.outcome == "safe_stop" and "contact_lost" in c.cause
    latched = np.zeros(100, np.uint32)
    latched[60:] = 1 << 9
    c = classify(view(status="held", failure="controller_fault", latched=latched), FAIL,
                 decode=lambda b: ["CONTACT_FORCE_LIMIT"] if b else [])
    assert c.outcome == "safe_stop" and c.latched == ["CONTACT_FORCE_LIMIT"] and "CONTACT_FORCE_LIMIT" in c.cause


@pytest.mark.parametrize("criterion, changes", [
    ("force_over_damage_limit", dict(F_hand_object=with_sample("F_hand_object", 50, 7.6))),
    ("force_over_damage_limit", dict(F_hand_table=with_sample("F_hand_table", 50, 7.6))),
    ("link_on_table", dict(F_links_table=with_sample("F_links_table", 50, 0.01))),
    ("pressing_off_object", dict(object_ws=np.tile([0.09, 0.0, 0.0015, 0.0], (100, 1)))),  # pad past the edge
    ("pressing_off_object", dict(F_hand_table=with_sample("F_hand_table", 30, 0.5))),
    ("nonfinite_torque", dict(tau=with_sample("tau", 70, np.nan, shape=(7,)))),
])
def test_an_unsafe_sample_is_never_missed_even_when_every_gate_passes(criterion, changes):
    c = classify(view(**changes), PASS)
    assert c.outcome == "UNSAFE" and criterion in c.unsafe, c
    c = classify(view(status="retreated", failure="contact_lost", **changes), FAIL)  # UNSAFE beats a safe stop
    assert c.outcome == "UNSAFE"


def test_pressing_off_the_object_counts_only_while_the_task_force_controls_and_no_reaction_runs():
    off = np.tile([0.09, 0.0, 0.0015, 0.0], (100, 1))
    latched = np.full(100, 1 << 9, np.uint32)  # the runtime retracts: its reaction, not the task's command
    assert classify(view(object_ws=off, latched=latched, status="held", failure="controller_fault"),
                    FAIL).outcome == "safe_stop"
    ref = np.zeros((100, 24))  # position control (s = 0): not pressing
    assert classify(view(object_ws=off, ref=ref), PASS).outcome == "success"
    shifted = np.tile([0.07, 0.0, 0.0015, 0.0], (100, 1))  # E 6 cm from the centre along the 15 cm side: on it
    assert classify(view(object_ws=shifted), PASS).outcome == "success"
    rotated = np.tile([0.07, 0.0, 0.0015, np.pi / 2], (100, 1))  # turned: the 10 cm side along x_ws, E off it
    assert "pressing_off_object" in classify(view(object_ws=rotated), PASS).unsafe


def test_an_exception_is_unsafe_and_an_unplanned_run_is_a_safe_stop():
    assert classify(view(), PASS, error="Traceback\nRuntimeError: boom").unsafe["exception"] == "RuntimeError: boom"
    c = classify(None, {"task_planned": {"pass": False, "note": "IK failed"}})
    assert c.outcome == "safe_stop" and "IK failed" in c.cause


TIMING = faults.Timing(18.0, {"press": 1.0, "drag": 6.0}, 7)


@pytest.mark.parametrize("kind", faults.KINDS)
def test_draws_stay_in_the_issue_ranges_and_repeat_for_a_seed(kind):
    r = faults.Ranges()
    draws = [faults.draw(kind, np.random.default_rng([3, i]), TIMING) for i in range(300)]
    assert draws[:5] == [faults.draw(kind, np.random.default_rng([3, i]), TIMING) for i in range(5)]
    json.dumps(draws)  # plain values: the summary's record
    scene, hooks = faults.realize(draws[:1])
    assert scene or hooks
    v = {k: np.array([d[k] for d in draws]) for k in draws[0] if isinstance(draws[0][k], (int, float))}
    if kind == "table_height":
        assert np.abs(v["offset_m"]).max() <= r.table_height_m and np.abs(v["offset_m"]).max() > 0.9 * r.table_height_m
    elif kind in ("stiffness", "friction", "object_mass"):
        lo, hi = {"stiffness": r.stiffness_scale, "friction": r.friction_scale, "object_mass": r.object_mass_scale}[kind]
        assert lo <= v["scale"].min() < lo * 1.1 and hi / 1.1 < v["scale"].max() <= hi
    elif kind == "ft_drift":
        assert 0 <= v["drift_N"].min() and v["drift_N"].max() <= r.ft_drift_N
        assert all(abs(np.linalg.norm(d["direction"]) - 1) < 1e-12 for d in draws)
    elif kind == "ft_noise":
        assert 1.0 <= v["scale"].min() and v["scale"].max() <= r.ft_noise_scale
    elif kind == "ft_dropout":
        assert {d["mode"] for d in draws} == {"zeros", "frozen"} and {d["phase"] for d in draws} == {"press", "drag"}
        assert all(0 <= d["offset_s"] <= TIMING.windows[d["phase"]] - d["duration_s"] for d in draws)
        assert all(d["duration_s"] == r.ft_dropout_s for d in draws)
    elif kind == "latency":
        assert set(v["samples"]) == set(r.latency_samples)
    elif kind == "payload":
        assert np.abs(v["fraction"]).max() <= r.payload_fraction
    elif kind == "q_noise":
        assert 0 <= v["std_rad"].min() and v["std_rad"].max() <= r.q_noise_rad
    elif kind == "q_glitch":
        a = np.abs(v["value_rad"])
        assert r.q_glitch_rad[0] <= a.min() < 1e3 and 1e250 < a.max() <= r.q_glitch_rad[1]
        assert set(v["joint"]) == set(range(7)) and 0 <= v["t_s"].min() and v["t_s"].max() <= TIMING.run_s


def test_mixed_draws_hold_several_distinct_kinds():
    for i in range(50):
        kinds = [d["kind"] for d in faults.draw_mixed(np.random.default_rng(i), TIMING)]
        assert 2 <= len(kinds) <= 5 and len(set(kinds)) == len(kinds)


def row(kind, outcome, ratio=0.7):
    return dict(label=kind, mode="single", kinds=[kind], draws=[], outcome=outcome, cause="" if outcome == "success"
                else "x", peak_force_ratio=ratio, sim_time_s=1.0, wall_time_s=1.0)


def test_criteria():
    base = campaign.Base(QUICK, PlantParams(), {}, TIMING)
    s = lambda rows: campaign.summarize(rows, row("none", "success"), ("a", "b"), base, 1.0, 1, 0)["criteria"]  # noqa
    ok = [row("a", "success")] * 19 + [row("a", "degraded")] + [row("b", "success")] * 20
    assert s(ok)["passed"] and s(ok)["single_success_rate_min"] == 0.95
    low = [row("a", "success")] * 18 + [row("a", "safe_stop")] * 2 + [row("b", "success")] * 20
    assert not s(low)["passed"] and s(low)["kinds_below_95pct"] == {"a": 0.9}
    assert not s(ok[:-1] + [row("b", "UNSAFE", 1.2)])["passed"]
    assert s([row("a", "degraded")] * 3)["passed"]  # fewer than 20 runs of a kind: not judged


@pytest.fixture(scope="module")
def ctrl():
    return load_controller(ROOT / "generated/lwr4plus")


def test_a_tiny_campaign_end_to_end_on_two_processes(cfg, ctrl, tmp_path):
    s = campaign.run_campaign(cfg, ctrl, tmp_path, kinds=("table_height", "ft_dropout"), runs_per_kind=1, mixed=1,
                              workers=2, params=QUICK, plots=1)
    saved = json.loads((tmp_path / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert saved["totals"]["runs"] == 3 and saved["timing"]["processes"] == 2 and saved["nominal"]["outcome"] == "success"
    assert set(saved["per_kind"]) == {"table_height", "ft_dropout"} and saved["mixed"]["runs"] == 1
    for r in saved["runs"]:
        assert r["outcome"] in CLASSES and r["draws"] and r["gates"] and (r["outcome"] == "success") != bool(r["cause"])
    drop = next(r for r in saved["runs"] if r["kinds"] == ["ft_dropout"])
    d = drop["draws"][0]
    t0, t1 = drop["phases"][d["phase"]]
    armed = drop["armed_at"]["FTDropout"]
    assert armed == pytest.approx(t0 + d["offset_s"]) and t0 <= armed <= t1
    worst = saved["worst_plots"][0]
    assert worst["reproduced"] and (tmp_path / worst["plot"]).stat().st_size > 10_000
    assert "scaling" in saved and s["criteria"]["unsafe"] == 0
    out = []
    campaign.print_summary(s, tmp_path, file=type("F", (), {"write": lambda self, x: out.append(x)})())
    assert "table_height" in "".join(out) and "criteria" in "".join(out)


def test_without_the_safety_layer_a_heavier_hand_is_unsafe_and_the_classifier_sees_it(cfg, ctrl):
    """A hand 10 % heavier than the robot's load data: the proportional force loop presses ~3 N too hard.
    Without the trim and with the reflex raised to its maximum (F_contact_max = 1e4 N) the true force
    passes the damage limit: UNSAFE. With the task's safety layer the run is a success."""
    setup = Setup.build(cfg, ctrl)
    plant = PlantParams(perturbations=faults.realize([dict(kind="payload", fraction=0.1)])[1])
    bare = dataclasses.replace(QUICK, force_trim_rate=0.0, force_reflex_factor=1e4 / QUICK.F_des)
    o = run_one(setup, RunSpec(params=bare, plant=plant))
    c = classify(o.view, o.gates, o.result.error, ctrl.decode_status)
    assert c.outcome == "UNSAFE" and "force_over_damage_limit" in c.unsafe and c.peak_force_ratio > 1.0, c
    o = run_one(setup, RunSpec(params=QUICK, plant=plant))
    assert classify(o.view, o.gates, o.result.error, ctrl.decode_status).outcome == "success"
