"""The contact task's tolerance layer (issue 10, tasks/hardening.py): the re-tare finds an F/T drift and
the contact follows it, the integral trim removes the force error of a hand heavier than the robot's
load data, the force reflex is set from the damage limit before the touch, and a glitched q sample
during the re-tare does not corrupt it. Each with the case that fails without the fix."""

import dataclasses

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.sim.perturb import FTBiasDrift, PayloadError, QGlitch
from hicgen.sim.plant import PlantParams
from hicgen.tasks.bias_drift import line_fit
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
from hicgen.tasks.setup import Setup

QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.4, drag_time=2.5,
                         calibration=CalibrationParams(enabled=False))
FORCE_GATES = ("force_error_median_pct", "force_error_max_pct")


@pytest.fixture(scope="module")
def setup(cfg):
    return Setup.build(cfg, load_controller(ROOT / "generated/lwr4plus"))


def failed(o):
    return {k: g["value"] for k, g in o.gates.items() if not g["pass"]}


def test_line_fit_finds_a_slope_and_keeps_pure_noise_flat():
    rng = np.random.default_rng(0)
    t = np.arange(1500) * 1e-3
    w = np.c_[0.3 + 0.06 * t, np.full_like(t, -0.2)] + rng.normal(0.0, 0.05, (len(t), 2))
    value, slope, se = line_fit(t, w, 3.0)
    assert abs(slope[0] - 0.06) < 4 * se[0] and se[0] < 0.01
    assert abs(value[0] - (0.3 + 0.06 * t[-1])) < 0.01 and slope[1] == 0.0 and abs(value[1] + 0.2) < 0.01
    flat = [line_fit(t, rng.normal(0.0, 0.05, (len(t), 1)), 3.0)[1][0] for _ in range(200)]
    assert np.count_nonzero(flat) <= 4  # 3 standard errors: 0.3 % expected


def test_a_drifting_ft_bias_is_followed_through_the_contact(setup):
    """1 N of force bias drift per 12 s along z_S: followed, the force gates pass; without following
    (drift_sigmas so large that no slope counts) the true force is off by the drift since the re-tare."""
    drift = PlantParams(perturbations=(FTBiasDrift(1.0 / 12.0),))
    o = run_one(setup, RunSpec(params=QUICK, plant=drift))
    assert not failed(o), failed(o)
    rate = o.result.results["retare"]["drift_rate"]
    assert rate[2] == pytest.approx(1.0 / 12.0, rel=0.15) and rate[0] == rate[1] == 0.0
    blind = run_one(setup, RunSpec(params=dataclasses.replace(QUICK, drift_sigmas=1e9), plant=drift))
    assert not blind.gates["force_error_max_pct"]["pass"], failed(blind)


@pytest.mark.parametrize("fraction", [0.1, -0.1])
def test_the_force_trim_removes_the_error_of_a_hand_unlike_the_load_data(setup, fraction):
    """A hand 10 % heavier or lighter than the robot compensates: the proportional force loop amplifies
    the 0.8 N residual weight ~4x; the integral trim brings the true force back to F_des."""
    plant = PlantParams(perturbations=(PayloadError(fraction),))
    o = run_one(setup, RunSpec(params=QUICK, plant=plant))
    assert not failed(o), failed(o)
    untrimmed = run_one(setup, RunSpec(params=dataclasses.replace(QUICK, force_trim_rate=0.0), plant=plant))
    assert all(not untrimmed.gates[g]["pass"] for g in FORCE_GATES), failed(untrimmed)
    median = untrimmed.gates["force_error_median_pct"]["value"]
    if median is None:  # +10 %: the force ran into the reflex (F_contact_max) before the steady press
        latched = np.bitwise_or.reduce(untrimmed.result.log.arrays().latched)
        assert "CONTACT_FORCE_LIMIT" in setup.ctrl.decode_status(int(latched))
    else:
        assert median > 30.0


def test_the_force_reflex_is_set_from_the_damage_limit_before_the_touch(setup):
    task, _ = hardening_task(setup, QUICK)
    descend = next(p for p in task.phases if p.name == "descend")
    calls = []

    class Rt:
        def set_params(self, **kw):
            calls.append(kw)
            return 0

    class D:
        ws_F = np.array([0.0, 0.0, -5.0])

    class Ctx:
        rt, d, vars = Rt(), D(), {}

    ctx = Ctx()
    descend.on_enter[0](ctx)
    n_lim = QUICK.force_reflex_factor * QUICK.F_des
    assert calls == [{"F_contact_max": [n_lim]}] and n_lim < QUICK.gates.damage_factor * QUICK.F_des
    drag = next(p for p in task.phases if p.name == "drag")
    follow = next(h for h in drag.on_tick if h.__qualname__.startswith("reflex_follow"))
    ctx.d.ws_F = np.array([3.0, -1.0, -5.0])  # the drag's friction: the threshold on the norm moves with it
    follow(0.0, None, ctx)
    assert calls[-1]["F_contact_max"][0] == pytest.approx(np.hypot(n_lim, np.hypot(3.0, 1.0)))
    ctx.d.ws_F = np.array([3.02, -1.0, -5.0])  # within 0.1 N: not set again (set_params costs ~60 us)
    follow(0.0, None, ctx)
    assert len(calls) == 2


def hardening_task(setup, p):
    from hicgen.tasks import drag_to_edge

    rt = setup.ctrl.runtime(setup.params)
    return drag_to_edge.build(setup, p, rt.params, np.random.default_rng(0), 1e-3)


def test_a_glitched_q_during_the_re_tare_is_not_averaged_in(setup):
    """One q sample off by 2e184 rad in the air hold: the runtime rejects it, and so does the re-tare
    (it used to average the raw q into s_g(q): a wrong bias, a false touch, contact lost)."""
    probe = run_one(setup, RunSpec(params=QUICK))
    retare = next(r for r in probe.result.records if r.name == "retare")
    glitch = QGlitch(retare.t_start + 0.1, 2, -2.458e184)
    o = run_one(setup, RunSpec(params=QUICK, plant=PlantParams(perturbations=(glitch,))))
    assert o.result.status == "completed" and not failed(o), (o.result.failure, failed(o))
    assert o.result.results["retare"]["samples"] < probe.result.results["retare"]["samples"]


def test_every_phase_after_the_re_tare_follows_the_drift_and_force_phases_are_trimmed(setup):
    task, _ = hardening_task(setup, QUICK)
    names = [p.name for p in task.phases]
    after = task.phases[names.index("retare") + 1:]
    assert all(len(p.on_tick) >= 1 for p in after)
    trimmed = [p.name for p in after if type(p.reference.force).__name__ == "Trimmed"]
    assert trimmed == ["press ramp", "press", "drag", "unload"]
    assert names[names.index("retare") + 1] == "descend"  # where the reflex is armed


def test_the_touch_guard_ignores_one_noisy_sample_and_fires_on_a_sustained_force():
    """The guarded touch's force threshold on the mean of touch_samples samples: one 4-sigma sample of a
    5x-noisy sensor (1.2 N) is no contact; a real contact (1.5 N held) fires within touch_samples."""
    from hicgen.tasks.guards import force_above
    from hicgen.tasks.phases import NEXT

    class Ctx:
        def __init__(self):
            self.N = 0.0

        def normal_force(self):
            return self.N

    def fires(samples, forces):
        ctx = Ctx()
        pred = force_above(1.0, NEXT, samples=samples).make(ctx)
        for k, n in enumerate(forces):
            ctx.N = n
            if pred(k * 1e-3, None, ctx):
                return k
        return None

    spike = [0.0] * 10 + [1.2] + [0.1] * 10
    assert fires(1, spike) == 10 and fires(QUICK.touch_samples, spike) is None
    step = [0.0] * 10 + [1.5] * 10
    assert fires(QUICK.touch_samples, step) <= 10 + QUICK.touch_samples
