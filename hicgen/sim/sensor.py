"""F/T sensor model: the twin's true hand-on-sensor wrench plus a constant bias, a bias drifting
linearly in time, Gaussian noise, saturation at the gauge range, and an optional first-order
low-pass, as a real wrist sensor (ATI Mini45 class) delivers it.

reading_k = lowpass(clip(w_true + bias + drift * t_k + noise_k, -saturation, saturation)),
t_k = k dt from the first read after construction or reset(). The clip is on the raw gauge
signal (before any digital filter), as an ADC saturates.
"""

from __future__ import annotations

import dataclasses

import numpy as np

# ATI Mini45 SI-145-5 calibration range (|Fx|, |Fy|, |Fz| N; |Tx|, |Ty|, |Tz| Nm).
MINI45_RANGE = (145.0, 145.0, 290.0, 5.0, 5.0, 5.0)


@dataclasses.dataclass(frozen=True)
class SensorParams:
    # Bias identified on the Pisa setup (docs/robots.md), in S axes.
    bias: tuple[float, ...] = (-0.40, 7.88, -1.02, -0.749, -0.082, 0.013)
    noise_std: tuple[float, float] = (0.05, 0.0025)  # N, Nm (ATI Mini45 class)
    lowpass_hz: float | None = None  # cutoff of an optional first-order filter; None = raw
    drift: tuple[float, ...] = (0.0,) * 6  # bias drift (N/s, Nm/s), S axes, from the first read
    saturation: tuple[float, ...] | None = MINI45_RANGE  # |reading| clipped per axis; None = no clip

    def __post_init__(self):
        for name, n in (("bias", 6), ("drift", 6), ("noise_std", 2)):
            v = np.asarray(getattr(self, name), float)
            if v.shape != (n,) or not np.all(np.isfinite(v)):
                raise ValueError(f"SensorParams.{name} = {getattr(self, name)!r}: expected {n} finite numbers")
        if np.any(np.asarray(self.noise_std) < 0):
            raise ValueError(f"SensorParams.noise_std = {self.noise_std!r}: expected >= 0 (N, Nm)")
        if self.saturation is not None:
            s = np.asarray(self.saturation, float)
            if s.shape != (6,) or not np.all(s > 0):
                raise ValueError(f"SensorParams.saturation = {self.saturation!r}: expected 6 values > 0 or None")
        if self.lowpass_hz is not None and not (np.isfinite(self.lowpass_hz) and self.lowpass_hz > 0):
            raise ValueError(f"SensorParams.lowpass_hz = {self.lowpass_hz!r}: expected > 0 Hz or None")


class FTSensor:
    """Turns the twin's true w_meas (hand on sensor, S axes) into a biased, drifting, noisy, clipped,
    filtered reading; one read per control tick of period dt."""

    NOISE_BLOCK = 4096  # readings of noise drawn at once (the same stream as one draw per reading)

    def __init__(self, params: SensorParams, rng: np.random.Generator, dt: float):
        self.p, self.rng, self.dt = params, rng, dt
        self.std = np.r_[np.full(3, params.noise_std[0]), np.full(3, params.noise_std[1])]
        self.bias, self.drift = np.asarray(params.bias, float), np.asarray(params.drift, float)
        self._drifts = bool(np.any(self.drift != 0.0))
        self.limit = None if params.saturation is None else np.asarray(params.saturation, float)
        self._neg_limit = None if self.limit is None else -self.limit
        self.beta = None if params.lowpass_hz is None else 1.0 - np.exp(-2 * np.pi * params.lowpass_hz * dt)
        self._noise, self._i = np.empty((0, 6)), 0
        self.reset()

    def reset(self) -> None:
        """Restart the drift clock and the filter (the noise stream goes on)."""
        self.k = 0
        self.state: np.ndarray | None = None

    def _next_noise(self) -> np.ndarray:
        """noise_k * std: standard normals drawn NOISE_BLOCK readings at a time from rng (the same numbers,
        in the same order, as rng.normal(0, 1, 6) per reading)."""
        if self._i == len(self._noise):
            self._noise, self._i = self.rng.standard_normal((self.NOISE_BLOCK, 6)) * self.std, 0
        self._i += 1
        return self._noise[self._i - 1]

    def read(self, w_true: np.ndarray) -> np.ndarray:
        raw = w_true + self.bias
        if self._drifts:  # + 0 * t changes no reading: skipped
            raw += self.drift * (self.k * self.dt)
        i = self._i  # self._next_noise(), inline
        if i == len(self._noise):
            self._noise, i = self.rng.standard_normal((self.NOISE_BLOCK, 6)) * self.std, 0
        self._i = i + 1
        raw += self._noise[i]
        self.k += 1
        if self.limit is not None:  # = np.clip(raw, -limit, limit), without its dispatch cost
            np.minimum(np.maximum(raw, self._neg_limit, out=raw), self.limit, out=raw)
        if self.beta is None:
            return raw
        self.state = raw if self.state is None else self.state + self.beta * (raw - self.state)
        return self.state.copy()
