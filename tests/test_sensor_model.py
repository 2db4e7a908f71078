"""The F/T sensor model: bias, drift, noise, saturation and low-pass each do what SensorParams says."""

from __future__ import annotations

import numpy as np
import pytest

from hicgen.sim.sensor import MINI45_RANGE, FTSensor, SensorParams

DT = 1e-3
QUIET = dict(bias=(0.0,) * 6, noise_std=(0.0, 0.0))


def readings(params: SensorParams, w_true, n: int, seed: int = 0) -> np.ndarray:
    s = FTSensor(params, np.random.default_rng(seed), DT)
    return np.array([s.read(np.asarray(w_true, float)) for _ in range(n)])


def test_constant_bias_is_added():
    bias = (0.1, -0.2, 0.3, -0.01, 0.02, -0.03)
    r = readings(SensorParams(bias=bias, noise_std=(0.0, 0.0)), np.ones(6), 10)
    np.testing.assert_array_equal(r, np.tile(np.ones(6) + np.array(bias), (10, 1)))


def test_drift_grows_linearly_from_the_first_read_and_restarts_on_reset():
    drift = (0.0, 0.0, 0.5, 0.0, 0.01, 0.0)  # 0.5 N/s along z: 1 N over a 2 s run
    s = FTSensor(SensorParams(drift=drift, **QUIET), np.random.default_rng(0), DT)
    r = np.array([s.read(np.zeros(6)) for _ in range(2001)])
    t = np.arange(2001) * DT
    np.testing.assert_allclose(r, np.outer(t, drift), atol=1e-12)
    assert r[-1, 2] == pytest.approx(1.0)
    s.reset()
    np.testing.assert_array_equal(s.read(np.zeros(6)), np.zeros(6))


def test_noise_std_per_axis_and_same_stream_for_a_seed():
    p = SensorParams(bias=(0.0,) * 6, noise_std=(0.05, 0.0025))
    r = readings(p, np.zeros(6), 20000)
    np.testing.assert_allclose(r.std(axis=0), [0.05] * 3 + [0.0025] * 3, rtol=0.03)
    np.testing.assert_array_equal(readings(p, np.zeros(6), 50, seed=3), readings(p, np.zeros(6), 50, seed=3))
    assert not np.array_equal(readings(p, np.zeros(6), 50, seed=3), readings(p, np.zeros(6), 50, seed=4))


def test_saturation_clips_each_axis_at_the_gauge_range():
    w = np.array([200.0, -200.0, 400.0, 6.0, -7.0, 1.0])  # beyond the Mini45 range on 5 axes
    r = readings(SensorParams(**QUIET), w, 3)
    np.testing.assert_array_equal(r[-1], [145.0, -145.0, 290.0, 5.0, -5.0, 1.0])
    r = readings(SensorParams(saturation=None, **QUIET), w, 3)
    np.testing.assert_array_equal(r[-1], w)
    assert SensorParams().saturation == MINI45_RANGE


def test_clip_acts_before_the_low_pass():
    """A 1000 N step into a 10 Hz filter: the filter rises toward the clipped 290 N, never beyond."""
    s = FTSensor(SensorParams(lowpass_hz=10.0, **QUIET), np.random.default_rng(0), DT)
    s.read(np.zeros(6))  # the first sample initialises the filter state
    r = np.array([s.read(np.array([0, 0, 1000.0, 0, 0, 0])) for _ in range(1000)])
    beta = 1.0 - np.exp(-2 * np.pi * 10.0 * DT)
    expected = 290.0 * (1.0 - (1.0 - beta) ** np.arange(1, 1001))
    np.testing.assert_allclose(r[:, 2], expected, rtol=1e-12)


@pytest.mark.parametrize("bad", [dict(drift=(1.0,) * 5), dict(noise_std=(-1.0, 0.0)), dict(saturation=(0.0,) * 6),
                                 dict(bias=(np.nan,) * 6), dict(lowpass_hz=0.0)])
def test_bad_params_name_the_field(bad):
    with pytest.raises(ValueError, match=f"SensorParams.{next(iter(bad))}"):
        SensorParams(**bad)
