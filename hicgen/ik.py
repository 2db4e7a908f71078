"""Inverse kinematics of E for the task's targets: damped least squares from several seeds, solutions
outside the joint limits (minus a margin) discarded, the one closest to q_near kept (seed,
'Approaching phase': q_f = IK(x_des)). The Pinocchio model is built once and passed in."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hicgen.tasks.geometry import Workspace


class NoIKSolution(RuntimeError):
    pass


class IKSolver:
    def __init__(self, model: pin.Model, frame: str, ws: Workspace):
        self.model, self.data, self.frame, self.ws = model, model.createData(), frame, ws
        self.fid = model.getFrameId(frame)

    def solve(self, ws_p_E, ws_R_E, q_near, rng: np.random.Generator, n_seeds: int = 12, tol: float = 1e-10,
              margin: float = 0.05) -> np.ndarray:
        """q with E at the ws pose, within the joint limits (minus margin, rad), closest to q_near."""
        model, data, fid = self.model, self.data, self.fid
        target = pin.SE3(self.ws.b_R_ws @ np.asarray(ws_R_E, float), self.ws.to_b(ws_p_E))
        lo, hi = model.lowerPositionLimit + margin, model.upperPositionLimit - margin
        q_near = np.asarray(q_near, float)
        seeds = [q_near] + [rng.uniform(lo, hi) for _ in range(n_seeds)]
        solutions, I6 = [], np.eye(6)
        for q in seeds:
            q = q.copy()
            for _ in range(200):
                pin.framesForwardKinematics(model, data, q)
                err = pin.log6(data.oMf[fid].actInv(target)).vector
                if err @ err < tol**2:
                    break
                J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL)
                J = pin.Jlog6(data.oMf[fid].actInv(target)) @ J
                JJt = J @ J.T
                dq = J.T @ np.linalg.solve(JJt + 1e-6 * I6, err)
                v = q_near - q
                try:  # exact null-space projection of the pull toward q_near (J (I - J+ J) = 0)
                    v = v - J.T @ np.linalg.solve(JJt, J @ v)
                except np.linalg.LinAlgError:
                    v = v - np.linalg.pinv(J) @ (J @ v)
                q = q + dq + 0.1 * v
            if err @ err < tol**2 and np.all(q >= lo) and np.all(q <= hi):
                solutions.append(q)
        if not solutions:
            raise NoIKSolution(f"no IK solution within the joint limits (margin {margin} rad) for frame "
                               f"{self.frame!r} at ws position {np.round(np.asarray(ws_p_E, float), 4).tolist()}")
        return min(solutions, key=lambda s: np.linalg.norm(s - q_near))


def solve_ik(cfg, ws_p_E, ws_R_E, q_near, rng: np.random.Generator, **kwargs) -> np.ndarray:
    """One-off IK from a config (builds the model: use IKSolver in loops and tasks)."""
    from hicgen.robot import Robot

    return IKSolver(Robot.of(cfg).model, cfg.frames.end_effector, Workspace.from_config(cfg)).solve(
        ws_p_E, ws_R_E, q_near, rng, **kwargs)
