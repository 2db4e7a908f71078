"""Each perturbation does what it says on a synthetic measurement stream (1 kHz, t, q, w_meas)."""

from __future__ import annotations

import dataclasses
import types

import mujoco
import numpy as np
import pytest

from hicgen.config import load_robot_config
from hicgen.sim import perturb, twin
from tests.conftest import CONFIG

DT, N_JOINTS = 1e-3, 7


@dataclasses.dataclass(frozen=True)
class Measurement:  # the fields of hicgen.sim.plant.Measurement the hooks use
    t: float
    q: np.ndarray
    w_meas: np.ndarray


def stream(n: int, seed: int = 0) -> list[Measurement]:
    """Smooth q and a varying wrench, distinct at every sample (so delays and freezes are visible)."""
    rng = np.random.default_rng(seed)
    q0, w0 = rng.uniform(-1, 1, N_JOINTS), rng.uniform(-5, 5, 6)
    return [Measurement(k * DT, q0 + 0.1 * np.sin(k * DT + np.arange(N_JOINTS)), w0 + np.sin(3 * k * DT + np.arange(6)))
            for k in range(n)]


def run(p: perturb.Perturbation, ms: list[Measurement], plant=None) -> list[Measurement]:
    p.on_reset(plant)
    return [p.on_measure(plant, m) for m in ms]


def test_base_class_is_the_identity():
    p, ms = perturb.Perturbation(), stream(5)
    assert run(p, ms) == ms
    tau = np.arange(7.0)
    assert p.on_apply(None, tau) is tau


def test_qnoise_std_and_seed():
    ms = stream(20000)
    out = run(perturb.QNoise(2e-4, seed=1), ms)
    e = np.array([o.q - m.q for o, m in zip(out, ms)])
    np.testing.assert_allclose(e.std(axis=0), 2e-4, rtol=0.03)
    assert np.abs(e.mean(axis=0)).max() < 1e-5
    assert all(o.w_meas is m.w_meas for o, m in zip(out, ms))  # F/T untouched
    p = perturb.QNoise(2e-4, seed=1)
    first = [o.q for o in run(p, ms[:50])]
    again = [o.q for o in run(p, ms[:50])]  # on_reset restarts the stream: the same run twice
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, [o.q for o in run(perturb.QNoise(2e-4, seed=2), ms[:50])])


@pytest.mark.parametrize("value", [1e-2, 1e300])
def test_qglitch_is_one_sample_on_one_joint(value):
    ms = stream(1000)
    p = perturb.QGlitch(t=0.5, joint=3, value=value)
    for _ in range(2):  # on_reset re-arms it
        out = run(p, ms)
        changed = [(k, j) for k, (o, m) in enumerate(zip(out, ms)) for j in range(N_JOINTS) if o.q[j] != m.q[j]]
        assert changed == [(500, 3)]
        assert out[500].q[3] == ms[500].q[3] + value
    assert np.all(ms[500].q == stream(1000)[500].q)  # the input was not modified in place


@pytest.mark.parametrize("samples", [1, 2])
def test_extra_latency_delays_q_and_ft_by_whole_samples(samples):
    ms = stream(100)
    out = run(perturb.ExtraLatency(samples), ms)
    for k, o in enumerate(out):
        src = ms[max(0, k - samples)]
        assert o.t == ms[k].t
        np.testing.assert_array_equal(o.q, src.q)
        np.testing.assert_array_equal(o.w_meas, src.w_meas)


@pytest.mark.parametrize("mode", ["zeros", "frozen"])
def test_ft_dropout_50_ms(mode):
    ms = stream(1000)
    out = run(perturb.FTDropout(t=0.3, duration=0.05, mode=mode), ms)
    for k, (o, m) in enumerate(zip(out, ms)):
        np.testing.assert_array_equal(o.q, m.q)
        if 300 <= k < 350:
            np.testing.assert_array_equal(o.w_meas, np.zeros(6) if mode == "zeros" else ms[299].w_meas)
        else:
            np.testing.assert_array_equal(o.w_meas, m.w_meas)


def test_ft_bias_drift_reaches_rate_times_t():
    ms = stream(2001)
    out = run(perturb.FTBiasDrift(0.5), ms)  # 0.5 N/s on z_S: 1 N after 2 s
    d = np.array([o.w_meas - m.w_meas for o, m in zip(out, ms)])
    np.testing.assert_allclose(d[:, 2], 0.5 * np.arange(2001) * DT, atol=1e-12)
    assert d[-1, 2] == pytest.approx(1.0) and np.all(d[:, [0, 1, 3, 4, 5]] == 0.0)
    rate = np.array([0.1, 0, 0, 0, 0, 0.01])
    d6 = [o.w_meas - m.w_meas for o, m in zip(run(perturb.FTBiasDrift(rate), ms), ms)]
    np.testing.assert_allclose(d6[1000], rate * 1.0, atol=1e-12)


def test_ft_noise_scale_multiplies_the_sensor_noise():
    """A stream carrying the sensor's own noise (std s) leaves with std k s."""
    s = np.array([0.05] * 3 + [0.0025] * 3)
    rng = np.random.default_rng(7)
    ms = [Measurement(k * DT, np.zeros(N_JOINTS), rng.normal(0.0, 1.0, 6) * s) for k in range(20000)]
    plant = types.SimpleNamespace(sensor=types.SimpleNamespace(std=s))
    out = run(perturb.FTNoiseScale(5.0, seed=3), ms, plant)
    np.testing.assert_allclose(np.array([o.w_meas for o in out]).std(axis=0), 5.0 * s, rtol=0.03)
    out2 = run(perturb.FTNoiseScale(5.0, std=s, seed=3), ms)  # explicit std, no plant needed
    np.testing.assert_array_equal([o.w_meas for o in out], [o.w_meas for o in out2])


def test_payload_error_changes_the_true_hand_mass_and_what_the_sensor_weighs():
    cfg = load_robot_config(CONFIG)
    model = twin.build_model(cfg, robot_gravcomp=True)
    data = mujoco.MjData(model)
    plant = types.SimpleNamespace(model=model, data=data)
    fs, ts = twin.ft_sensor_adr(model)
    s_body = model.site_bodyid[model.site(twin.FT_SITE).id]

    def hand_weight():
        """|force| the hand puts on the sensor with the arm held at rest (qacc = 0) at q_home."""
        d, dof = mujoco.MjData(model), twin.joint_dof_adr(model)
        d.qpos[twin.joint_qpos_adr(model)] = cfg.q_home
        mujoco.mj_forward(model, d)
        d.qfrc_applied[dof] = d.qfrc_bias[dof] - d.qfrc_passive[dof]
        mujoco.mj_forward(model, d)
        assert np.abs(d.qacc[dof]).max() < 1e-9
        return np.linalg.norm(twin.ft_reading_to_w_meas(d.sensordata[fs], d.sensordata[ts])[:3])

    m0, w0 = model.body_subtreemass[s_body], hand_weight()
    data.qpos[0] = 0.3  # the plant's state must survive the hook
    p = perturb.PayloadError(0.1)
    for _ in range(2):  # idempotent: a second reset does not compound
        p.on_reset(plant)
        assert model.body_subtreemass[s_body] == pytest.approx(1.1 * m0, rel=1e-12)
        assert hand_weight() == pytest.approx(1.1 * w0, rel=1e-9)
    assert data.qpos[0] == 0.3
    bodies = twin.payload_body_ids(model)
    np.testing.assert_allclose(model.body_gravcomp[bodies], 1.0 / 1.1)  # the robot compensates the nominal load
    assert {model.body(b).name for b in bodies} >= {cfg.frames.sensor, cfg.frames.end_effector}
    perturb.PayloadError(0.0).on_reset(plant)  # a fresh instance captures the current (already scaled) model
    assert model.body_subtreemass[s_body] == pytest.approx(1.1 * m0, rel=1e-12)


@pytest.mark.parametrize("make", [lambda: perturb.QNoise(-1.0), lambda: perturb.ExtraLatency(1.5),
                                  lambda: perturb.FTDropout(0.1, 0.05, mode="nan"), lambda: perturb.FTBiasDrift([1, 2]),
                                  lambda: perturb.FTNoiseScale(0.5), lambda: perturb.PayloadError(-1.0)])
def test_bad_arguments_are_refused_with_the_field_named(make):
    with pytest.raises(ValueError, match=r"\w+\.\w+ = "):
        make()
