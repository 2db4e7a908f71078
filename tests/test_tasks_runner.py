"""The runner, its no-marshalling stepper and the typed run log."""

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.tasks.blocks import FORCE_Z, Hic, Hold, Press
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
from hicgen.tasks.runlog import RunLog
from hicgen.tasks.setup import Setup
from hicgen.tasks.stepper import Stepper

QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.3, drag_time=1.5,
                         calibration=CalibrationParams(enabled=False))


@pytest.fixture(scope="module")
def ctrl():
    return load_controller(ROOT / "generated/lwr4plus")


def test_stepper_equals_the_public_runtime_api(cfg, ctrl):
    """The fast path (C calls on preallocated buffers) gives the same torque, status and diagnostics as
    Runtime.step_hic / step_approach / diagnostics, step by step (guards the ref and diagnostics layout)."""
    rng = np.random.default_rng(0)
    fast, slow = ctrl.runtime(), ctrl.runtime()
    st = Stepper(fast)
    assert st.fast
    q0 = np.array(cfg.q_home)
    assert fast.approach_start(q0, q0 + 0.1, 1.0) == slow.approach_start(q0, q0 + 0.1, 1.0) == 0
    for k in range(40):
        q = q0 + 1e-3 * k + 1e-4 * rng.standard_normal(7)
        if k < 20:
            a, b = st.approach(q), slow.step_approach(q)
        else:
            w, ref = rng.standard_normal(6), rng.standard_normal(24) * 0.1
            ref[21:24] = (0.0, 0.5, 1.0)
            a = st.hic(q, w, ref)
            b = slow.step_hic(q, w, ref[0:6], ref[6:12], ref[12:18], ref[18:21], ref[21:24])
        assert np.array_equal(a[0], b[0]) and a[1] == b[1]
        d, e = st.read(), slow.diagnostics()
        for name, v in e.items():
            assert np.array_equal(np.atleast_1d(d[name]), np.atleast_1d(v)), name
    assert d.latched == e["latched"] and np.array_equal(d.ws_F, e["ws_F"])


@pytest.fixture(scope="module")
def outcome(cfg, ctrl):
    fk_calls = {"n": 0}
    original = ctrl.law.forward_kinematics

    def counted(**kw):
        fk_calls["n"] += 1
        return original(**kw)

    ctrl.law.__dict__["forward_kinematics"] = counted
    try:
        o = run_one(Setup.build(cfg, ctrl), RunSpec(params=QUICK, seed=2))
    finally:
        del ctrl.law.__dict__["forward_kinematics"]
    return o, fk_calls["n"]


def test_the_runner_records_why_and_when_each_phase_ended(outcome):
    o, _ = outcome
    recs = o.result.records
    assert [r.name for r in recs][:3] == ["approach", "hic hold", "retare"]
    ended = {r.name: r.ended_by for r in recs}
    assert ended["touch"] == "touch_force" and ended["approach"] == "timeout"
    for a, b in zip(recs, recs[1:]):
        assert a.t_end == b.t_start
    log = o.result.log.arrays()
    for r in recs:  # the log's phase column agrees with the records
        m = log.phase == r.index
        assert np.isclose(log.t[m][0], r.t_start) and np.isclose(log.t[m][-1] + 1e-3, r.t_end)


def test_per_tick_logging_never_calls_the_keyword_forward_kinematics(outcome):
    """The old loop called ctrl.law.forward_kinematics every tick (55 % of the run); now at most once
    per phase start (HIC anchors)."""
    o, n = outcome
    assert len(o.result.log.arrays()) > 5000 and n <= len(o.result.records)


def test_run_log_round_trip(outcome, tmp_path):
    o, _ = outcome
    path = o.save_log(tmp_path / "log.npz")
    d = RunLog.load(path)
    a = o.result.log.arrays()
    for name in ("t", "q", "tau", "status", "latched", "ws_F", "x", "ref", "b_p_E", "b_R_E", "F_hand_object",
                 "object_ws", "b_p_null_space_position"):
        assert np.array_equal(d[name], a[name], equal_nan=True), name
    assert d.status.dtype == np.uint32 and d.b_R_E.shape == (len(a), 3, 3)
    assert d.phase_names == [p.name for p in o.task.all_phases]
    assert d.meta["status"] == "completed" and d.meta["phases"][0]["name"] == "approach"
    assert np.allclose(d.x_des, a.ref[:, :6], equal_nan=True)
    raw = np.load(path)
    assert raw["phase_name"][0] == "approach" and np.array_equal(raw["F_contact"], a.F_hand_object)


def test_the_log_grows_past_its_initial_capacity():
    from types import SimpleNamespace

    log = RunLog(2, ("b",), capacity=4)
    c = SimpleNamespace(hand_object=1.0, hand_table=0.0, object_table=0.0, links_table=0.0,
                        hand_object_ws=np.ones(3), hand_table_ws=np.zeros(3))
    for k in range(11):
        tr = SimpleNamespace(t=k * 0.1, q=np.full(2, k), qd=np.zeros(2), tau_applied=np.zeros(2), b_p_E=np.zeros(3),
                             b_R_E=np.eye(3), b_p_bodies={"b": np.full(3, k)}, contact=c, object_ws=np.zeros(4),
                             w_true=np.zeros(6))
        d = SimpleNamespace(latched=0, ws_F=np.zeros(3), x=np.zeros(6), s=np.zeros(3))
        log.record(0, SimpleNamespace(q=tr.q, w_meas=np.zeros(6)), np.zeros(2), 3, d, np.zeros(24), tr)
    a = log.arrays()
    assert len(a) == 11 and np.array_equal(a.q_true[:, 0], np.arange(11)) and np.array_equal(a.b_p_b[:, 2], np.arange(11))
    assert np.all(a.status == 3)


def test_hic_blocks_hold_the_pose_they_start_from():
    from types import SimpleNamespace

    ctx = SimpleNamespace(ref=np.r_[0.1, 0.2, 0.3, 0.0, 0.0, 0.0, np.zeros(18)], vars={})
    tick = Hic(Hold(), Press(4.0), FORCE_Z).start(ctx, None)
    ref = np.zeros(24)
    tick(0.5, None, ctx, ref)
    assert np.allclose(ref[:6], [0.1, 0.2, 0.3, 0, 0, 0]) and np.allclose(ref[18:], [0, 0, -4.0, 0, 0, 1])
