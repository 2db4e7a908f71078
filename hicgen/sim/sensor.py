"""F/T sensor model: MuJoCo's hand-on-sensor wrench plus a constant bias, Gaussian noise and an
optional first-order low-pass, as a real wrist sensor delivers it."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class SensorParams:
    # Bias identified on the Pisa setup (shared/reference/lwr4plus.md), in S axes.
    bias: tuple[float, ...] = (-0.40, 7.88, -1.02, -0.749, -0.082, 0.013)
    noise_std: tuple[float, float] = (0.05, 0.0025)  # N, Nm (ATI Mini45 class)
    lowpass_hz: float | None = None  # cutoff of an optional first-order filter; None = raw


class FTSensor:
    """Turns the twin's true w_meas (hand on sensor, S axes) into a biased, noisy, filtered reading."""

    def __init__(self, params: SensorParams, rng: np.random.Generator, dt: float):
        self.p, self.rng = params, rng
        self.std = np.r_[np.full(3, params.noise_std[0]), np.full(3, params.noise_std[1])]
        self.beta = None if params.lowpass_hz is None else 1.0 - np.exp(-2 * np.pi * params.lowpass_hz * dt)
        self.state: np.ndarray | None = None

    def read(self, w_true: np.ndarray) -> np.ndarray:
        raw = w_true + np.asarray(self.p.bias) + self.rng.normal(0.0, 1.0, 6) * self.std
        if self.beta is None:
            return raw
        self.state = raw if self.state is None else self.state + self.beta * (raw - self.state)
        return self.state.copy()
