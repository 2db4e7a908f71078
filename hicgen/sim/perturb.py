"""Perturbations the controller is not told about (issue 10's campaign): hooks the plant loop calls.

A plant (hicgen.sim.plant.TwinPlant) holds a list of Perturbation and calls, in list order,
  on_reset(plant)              after its own reset (true-plant changes go here),
  on_measure(plant, m) -> m    on each Measurement (t, q, w_meas) before the controller sees it,
  on_apply(plant, tau) -> tau  on each torque before it reaches the twin.
Measurements are frozen dataclasses with fields t, q, w_meas; hooks return a new one
(dataclasses.replace) and never modify arrays in place. Randomness comes from a numpy Generator seeded
by the perturbation's `seed` at each on_reset, so a run is reproducible for a given seed.
What a perturbation needs from the plant: PayloadError uses plant.model (the MuJoCo model it steps);
FTNoiseScale without an explicit std uses plant.sensor.std (hicgen.sim.sensor.FTSensor).
"""

from __future__ import annotations

import collections
import dataclasses
import math

import mujoco
import numpy as np

from hicgen.sim import twin


def acts_on_torque(hook) -> bool:
    """Whether a plant hook may change the torque: its acts_on_torque() if it has one; a hook object without
    that method (duck-typed) counts as acting."""
    method = getattr(hook, "acts_on_torque", None)
    return True if method is None else bool(method())


class Perturbation:
    """Base class: every hook is the identity."""

    def on_reset(self, plant) -> None:
        pass

    def on_measure(self, plant, m):
        return m

    def on_apply(self, plant, tau):
        return tau

    def acts_on_torque(self) -> bool:
        """Whether on_apply may change the torque (TwinPlant's fused C tick applies it without the hook, so it
        runs only where no perturbation does)."""
        return type(self).on_apply is not Perturbation.on_apply

    def __repr__(self) -> str:
        fields = {k: v for k, v in vars(self).items() if not k.startswith("_")}
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in fields.items())})"


class QNoise(Perturbation):
    """Encoder noise: q + N(0, std^2) on every joint, every sample (std in rad, e.g. up to 2e-4)."""

    def __init__(self, std: float, seed: int = 0):
        if not (math.isfinite(std) and std >= 0):
            raise ValueError(f"QNoise.std = {std!r}: expected >= 0 rad")
        self.std, self.seed = float(std), seed
        self._rng = np.random.default_rng(seed)

    def on_reset(self, plant) -> None:
        self._rng = np.random.default_rng(self.seed)

    def on_measure(self, plant, m):
        q = np.asarray(m.q, float)
        return dataclasses.replace(m, q=q + self._rng.normal(0.0, self.std, q.shape))


class QGlitch(Perturbation):
    """One glitched sample: the first measurement at or after time t reads q[joint] + value (rad)."""

    def __init__(self, t: float, joint: int, value: float):
        self.t, self.joint, self.value = float(t), int(joint), float(value)
        self._done = False

    def on_reset(self, plant) -> None:
        self._done = False

    def on_measure(self, plant, m):
        if self._done or m.t < self.t - 1e-12:
            return m
        self._done = True
        q = np.array(m.q, float)
        q[self.joint] += self.value
        return dataclasses.replace(m, q=q)


class ExtraLatency(Perturbation):
    """q and the F/T reading delivered `samples` control ticks late (t stays the delivery time); until
    that many samples exist, the first one is repeated."""

    def __init__(self, samples: int):
        if int(samples) != samples or samples < 0:
            raise ValueError(f"ExtraLatency.samples = {samples!r}: expected an integer >= 0")
        self.samples = int(samples)
        self._fifo: collections.deque = collections.deque()

    def on_reset(self, plant) -> None:
        self._fifo.clear()

    def on_measure(self, plant, m):
        if not self._fifo:
            self._fifo.extend([(m.q, m.w_meas)] * self.samples)
        self._fifo.append((m.q, m.w_meas))
        q, w = self._fifo.popleft()
        return dataclasses.replace(m, q=q, w_meas=w)


class FTDropout(Perturbation):
    """The F/T reading drops out for `duration` s from time t: all zeros, or frozen at the last reading
    before t (mode "zeros" | "frozen")."""

    def __init__(self, t: float, duration: float, mode: str = "zeros"):
        if mode not in ("zeros", "frozen"):
            raise ValueError(f"FTDropout.mode = {mode!r}: expected 'zeros' or 'frozen'")
        if not duration > 0:
            raise ValueError(f"FTDropout.duration = {duration!r}: expected > 0 s")
        self.t, self.duration, self.mode = float(t), float(duration), mode
        self._last = None

    def on_reset(self, plant) -> None:
        self._last = None

    def on_measure(self, plant, m):
        if m.t < self.t - 1e-12:
            self._last = m.w_meas
            return m
        if m.t >= self.t + self.duration - 1e-12:
            return m
        w = np.zeros(6) if self.mode == "zeros" or self._last is None else np.array(self._last, float)
        return dataclasses.replace(m, w_meas=w)


class FTBiasDrift(Perturbation):
    """An F/T bias growing linearly from t = 0: w_meas + rate t. rate: 6 values (N/s, Nm/s, S axes) or
    one number, the drift of the force along z_S (the contact normal when the tool points down)."""

    def __init__(self, rate):
        r = np.asarray(rate, float)
        self.rate = np.r_[0.0, 0.0, float(r), 0.0, 0.0, 0.0] if r.ndim == 0 else r
        if self.rate.shape != (6,) or not np.all(np.isfinite(self.rate)):
            raise ValueError(f"FTBiasDrift.rate = {rate!r}: expected a number or 6 finite numbers")

    def on_measure(self, plant, m):
        return dataclasses.replace(m, w_meas=np.asarray(m.w_meas, float) + self.rate * m.t)


class FTNoiseScale(Perturbation):
    """F/T noise k times the sensor's: adds independent N(0, (k^2 - 1) std^2), so the total noise std
    is k std. std: per-axis std of the sensor (6); None = plant.sensor.std at on_reset."""

    def __init__(self, k: float, std=None, seed: int = 0):
        if not (math.isfinite(k) and k >= 1):
            raise ValueError(f"FTNoiseScale.k = {k!r}: expected >= 1")
        self.k, self.seed = float(k), seed
        self.std = None if std is None else np.asarray(std, float)
        self._extra = None if std is None else math.sqrt(self.k**2 - 1.0) * self.std
        self._rng = np.random.default_rng(seed)

    def on_reset(self, plant) -> None:
        self._rng = np.random.default_rng(self.seed)
        std = self.std if self.std is not None else np.asarray(plant.sensor.std, float)
        self._extra = math.sqrt(self.k**2 - 1.0) * std

    def on_measure(self, plant, m):
        if self._extra is None:
            raise RuntimeError("FTNoiseScale: no sensor std (give std= or call on_reset with a plant that has .sensor)")
        return dataclasses.replace(m, w_meas=np.asarray(m.w_meas, float) + self._rng.normal(0.0, 1.0, 6) * self._extra)


class PayloadError(Perturbation):
    """The hand's true mass differs from the calibrated one by `fraction` (e.g. ±0.1): the bodies past
    the F/T sensor get mass and inertia x (1 + fraction) in plant.model; the robot's own gravity
    compensation keeps compensating the nominal load (gravcomp / (1 + fraction)), as a robot with
    unchanged load data would. Idempotent: each on_reset starts from the model's nominal values."""

    def __init__(self, fraction: float):
        if not (math.isfinite(fraction) and fraction > -1):
            raise ValueError(f"PayloadError.fraction = {fraction!r}: expected > -1")
        self.fraction = float(fraction)
        self._nominal = None  # (model, bodies, mass, inertia, gravcomp)

    def on_reset(self, plant) -> None:
        model = plant.model
        if self._nominal is None or self._nominal[0] is not model:
            bodies = twin.payload_body_ids(model)
            self._nominal = (model, bodies, model.body_mass[bodies].copy(), model.body_inertia[bodies].copy(),
                             model.body_gravcomp[bodies].copy())
        _, bodies, mass, inertia, gravcomp = self._nominal
        s = 1.0 + self.fraction
        model.body_mass[bodies] = mass * s
        model.body_inertia[bodies] = inertia * s
        model.body_gravcomp[bodies] = gravcomp / s
        mujoco.mj_setConst(model, mujoco.MjData(model))  # subtree masses etc.; scratch data keeps the plant's state
