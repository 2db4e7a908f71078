"""The force loop's z damping from the force rate under encoder noise (hicgen.tasks.ft_damping): the
noise gain it weighs the two velocity estimates by is the runtime observer's; clean encoders leave the
law as it is; noisy encoders move the damping to the force rate, and the run that fails without it
passes; a noisy F/T with clean encoders keeps the encoders' damping."""

import dataclasses
import math

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.sim.perturb import FTNoiseScale, QNoise
from hicgen.sim.plant import PlantParams
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.ft_damping import ab_velocity_noise_gain
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
from hicgen.tasks.setup import Setup

QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.4, drag_time=2.5,
                         calibration=CalibrationParams(enabled=False), k_e_nominal=14700.0)


@pytest.fixture(scope="module")
def setup(cfg):
    return Setup.build(cfg, load_controller(ROOT / "generated/lwr4plus"))


def failed(o):
    return {k: g["value"] for k, g in o.gates.items() if not g["pass"]}


@pytest.mark.parametrize("f_hz", [20.0, 30.0, 60.0])
def test_the_noise_gain_is_the_alpha_beta_observers(f_hz):
    """The runtime's observer (templates/runtime.c.j2 observe_q) on white noise: its velocity's std over
    the noise's is the formula's (60 Hz: ~114 /s, the figure docs/campaign.md quotes)."""
    dt = 1e-3
    th = math.exp(-2 * math.pi * f_hz * dt)  # written out here as runtime.c.j2 has it, not taken from ab_gains
    g, h = 1 - th * th, (1 - th) ** 2
    y = np.random.default_rng(0).normal(0.0, 1.0, 200_000)
    x = v = 0.0
    vs = np.empty_like(y)
    for k, yk in enumerate(y):
        pred = x + v * dt
        r = yk - pred
        x, v = pred + g * r, v + h / dt * r
        vs[k] = v
    assert vs[1000:].std() == pytest.approx(ab_velocity_noise_gain(f_hz, dt), rel=0.02)
    if f_hz == 60.0:
        assert ab_velocity_noise_gain(f_hz, dt) == pytest.approx(114, rel=0.02)


def test_clean_encoders_leave_the_law_as_it_is(setup):
    o = run_one(setup, RunSpec(params=QUICK))
    assert not failed(o), failed(o)
    d = o.result.results["ft_damping"]
    assert not d["on"] and d["fraction"] == 0.0 and d["velocity_cutoff_hz_in_contact"] == 60.0


def test_noisy_encoders_move_the_damping_to_the_force_rate(setup):
    """1e-4 rad on every joint: the encoders' normal velocity is ~10x noisier than the force rate's, so
    f ~ 1 and the observer slows to 30 Hz in contact; the force gates pass. Without (ft_damping = 0, the
    observer's cut-off kept) the force noise trips the reflex or fails the gates."""
    plant = PlantParams(perturbations=(QNoise(1e-4, seed=3),))
    o = run_one(setup, RunSpec(params=QUICK, plant=plant))
    assert not failed(o), failed(o)
    d = o.result.results["ft_damping"]
    assert d["on"] and d["fraction"] > 0.95 and d["velocity_cutoff_hz_in_contact"] == 30.0
    assert d["velocity_noise_encoders"] > 5 * d["velocity_noise_force_rate"]
    off = run_one(setup, RunSpec(params=dataclasses.replace(QUICK, ft_damping=0.0, q_noise_high=1.0), plant=plant))
    assert failed(off), "without the force-rate damping the noisy run should fail a gate"


def test_a_noisy_ft_with_clean_encoders_keeps_the_encoders_damping(setup):
    o = run_one(setup, RunSpec(params=QUICK, plant=PlantParams(perturbations=(FTNoiseScale(5.0, seed=1),))))
    d = o.result.results["ft_damping"]
    assert d["fraction"] < 0.05 and d["velocity_cutoff_hz_in_contact"] == 60.0


@pytest.mark.parametrize("field, value", [("ft_damping", 1.5), ("ft_damping", -0.1), ("ft_damping_cutoff_hz", 0.0),
                                          ("k_e_nominal", -1.0), ("q_noise_high", 0.0),
                                          ("velocity_cutoff_contact_hz", -30.0)])
def test_an_out_of_range_damping_param_is_refused_by_name(setup, field, value):
    from hicgen.tasks import contact

    with pytest.raises(ValueError, match=field):
        contact.check(dataclasses.replace(QUICK, **{field: value}), setup.params)
