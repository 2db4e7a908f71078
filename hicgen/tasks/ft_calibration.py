"""F/T payload estimation from static poses (seed, 'Estimation of unknown quantities'; docs/law.md,
"F/T payload compensation"): stack H(s_g(q_i)) theta = w_meas,i and solve by least squares,
theta = [m, m c, b_f, b_tau]; and the re-tare of the bias in the air before a contact."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin


def regressor(s_g) -> np.ndarray:
    """H(s_g) (6 x 10): f = m s_g + b_f, tau = -[s_g]x (m c) + b_tau (docs/law.md)."""
    gx, gy, gz = np.asarray(s_g, float)
    H = np.zeros((6, 10))
    H[0:3, 0] = gx, gy, gz
    H[3:6, 1:4] = -np.array([[0.0, -gz, gy], [gz, 0.0, -gx], [-gy, gx, 0.0]])
    H[0:3, 4:7] = H[3:6, 7:10] = np.eye(3)
    return H


class SensorGravity:
    """s_g(q) = s_R_b g_b: model gravity in the sensor frame S (Pinocchio model built once, passed in)."""

    def __init__(self, model: pin.Model, sensor_frame: str):
        self.model, self.data = model, model.createData()
        self.fid = model.getFrameId(sensor_frame)
        self.g_b = np.asarray(model.gravity.linear, float)

    def __call__(self, q) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, float))
        return self.data.oMf[self.fid].rotation.T @ self.g_b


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
    """Collects (q, averaged reading) at static poses; solve() gives the least-squares payload."""

    def __init__(self, s_g: SensorGravity):
        self.s_g = s_g
        self.H: list[np.ndarray] = []
        self.w: list[np.ndarray] = []

    def add(self, q, w_mean) -> None:
        self.H.append(regressor(self.s_g(q)))
        self.w.append(np.asarray(w_mean, float))

    def solve(self) -> PayloadEstimate:
        if len(self.H) < 3:
            raise ValueError(f"payload calibration needs at least 3 poses with distinct gravity directions, got {len(self.H)}")
        H, w = np.vstack(self.H), np.concatenate(self.w)
        theta, *_ = np.linalg.lstsq(H, w, rcond=None)
        r = (w - H @ theta).reshape(-1, 6)
        return PayloadEstimate(theta, np.sqrt(np.mean(r**2, axis=0)), float(np.linalg.cond(H)))


def retare(theta, s_g, w_mean, torque: bool = True) -> np.ndarray:
    """theta with the bias moved so that the mean reading w_mean (contact-free, static, at gravity
    direction s_g in S) compensates to a zero wrench: b += w_mean - H(s_g) theta (force part only
    unless `torque`)."""
    theta = np.array(theta, float)
    residual = np.asarray(w_mean, float) - regressor(s_g) @ theta
    theta[4:10 if torque else 7] += residual[: 6 if torque else 3]
    return theta
