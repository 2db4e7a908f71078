"""Inverse kinematics of E for the approach target: damped least squares from several seeds,
solutions outside the joint limits discarded (seed, 'Approaching phase': q_f = IK(x_des))."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hicgen.config import RobotConfig
from hicgen.model import b_R_ws, load_model


class NoIKSolution(RuntimeError):
    pass


def ws_pose_to_b(cfg: RobotConfig, ws_p_E, ws_R_E) -> pin.SE3:
    R = b_R_ws(cfg)
    return pin.SE3(R @ np.asarray(ws_R_E), np.asarray(cfg.frames.b_p_ws) + R @ np.asarray(ws_p_E))


def solve_ik(cfg: RobotConfig, ws_p_E, ws_R_E, q_near, rng: np.random.Generator, n_seeds: int = 12,
             tol: float = 1e-10, margin: float = 0.05) -> np.ndarray:
    """q with E at the ws pose, within the joint limits (minus margin), closest to q_near."""
    model = load_model(cfg)
    data = model.createData()
    fid = model.getFrameId(cfg.frames.end_effector)
    target = ws_pose_to_b(cfg, ws_p_E, ws_R_E)
    lo, hi = model.lowerPositionLimit + margin, model.upperPositionLimit - margin
    seeds = [np.asarray(q_near, float)] + [rng.uniform(lo, hi) for _ in range(n_seeds)]
    solutions = []
    for q in seeds:
        q = q.copy()
        for _ in range(200):
            pin.framesForwardKinematics(model, data, q)
            err = pin.log6(data.oMf[fid].actInv(target)).vector
            if err @ err < tol**2:
                break
            J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
            J = pin.Jlog6(data.oMf[fid].actInv(target)) @ J
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), err)
            null = np.eye(model.nv) - np.linalg.pinv(J) @ J
            q = q + dq + 0.1 * null @ (q_near - q)
        if err @ err < tol**2 and np.all(q >= lo) and np.all(q <= hi):
            solutions.append(q)
    if not solutions:
        raise NoIKSolution(f"no IK solution within the joint limits for {cfg.frames.end_effector} at ws {ws_p_E}")
    return min(solutions, key=lambda s: np.linalg.norm(s - q_near))
