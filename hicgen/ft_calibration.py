"""F/T payload estimation from static poses (seed, 'Estimation of unknown quantities'):
stack H(s_g(q_i)) theta = w_meas,i and solve by least squares; theta = [m, m c, b_f, b_tau]."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin

from hicgen.config import RobotConfig
from hicgen.model import load_model
from hicgen.reference.ft_sensor import H_of_g as regressor, ft_estimate


@dataclasses.dataclass
class PayloadEstimate:
    theta: np.ndarray          # [m, m c (3), b_f (3), b_tau (3)]
    residual_rms: np.ndarray   # per axis of the stacked readings (6)
    condition: float           # of the stacked regressor

    @property
    def mass(self) -> float:
        return float(self.theta[0])

    @property
    def com(self) -> np.ndarray:
        return self.theta[1:4] / self.theta[0]

    @property
    def bias(self) -> np.ndarray:
        return self.theta[4:10]


class PayloadCalibration:
    """Collects (q, averaged reading) at static poses; `solve()` gives the least-squares payload."""

    def __init__(self, cfg: RobotConfig):
        self.model = load_model(cfg)
        self.data = self.model.createData()
        self.sensor_id = self.model.getFrameId(cfg.frames.sensor)
        self.g_b = np.asarray(self.model.gravity.linear)
        self.H: list[np.ndarray] = []
        self.w: list[np.ndarray] = []

    def s_g(self, q) -> np.ndarray:
        """Gravity in sensor axes at q."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        return self.data.oMf[self.sensor_id].rotation.T @ self.g_b

    def add(self, q, w_mean) -> None:
        self.H.append(regressor(self.s_g(q)))
        self.w.append(np.asarray(w_mean, float))

    def solve(self) -> PayloadEstimate:
        if len(self.H) < 3:
            raise ValueError(f"payload calibration needs at least 3 poses with distinct gravity directions, got {len(self.H)}")
        H, w = np.vstack(self.H), np.concatenate(self.w)
        theta = ft_estimate(self.H, self.w)
        r = (w - H @ theta).reshape(-1, 6)
        return PayloadEstimate(theta, np.sqrt(np.mean(r**2, axis=0)), float(np.linalg.cond(H)))
