"""Calibration poses for any arm (issue 9): from random candidates within the joint limits (with a
margin) that keep the whole chain a clearance above the configured table, greedily pick the poses
that minimise the condition number of the stacked F/T regressor [H(s_g(q_1)); ...; H(s_g(q_n))],
each reachable from the previous one by a joint-space move that keeps the clearance. Deterministic
for a given random generator."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from hicgen.tasks.ft_calibration import SensorGravity, regressor
from hicgen.tasks.geometry import TaskGeometry, Workspace


class ChainPoints:
    """Points along the robot's links (joint origins, segments between them, out to the named frames),
    in ws coordinates, for clearance checks."""

    def __init__(self, model: pin.Model, ws: Workspace, frames: tuple[str, ...], per_segment: int = 4):
        self.model, self.data, self.ws = model, model.createData(), ws
        self.fids = [model.getFrameId(f) for f in frames]
        self.u = np.linspace(0.0, 1.0, per_segment + 1)[1:, None]

    def __call__(self, q) -> np.ndarray:
        m, d = self.model, self.data
        pin.framesForwardKinematics(m, d, np.asarray(q, float))
        segs = [(d.oMi[m.parents[j]].translation, d.oMi[j].translation) for j in range(1, m.njoints)]
        segs += [(d.oMi[m.frames[f].parentJoint].translation, d.oMf[f].translation) for f in self.fids]
        pts = np.vstack([a + self.u * (b - a) for a, b in segs])
        return self.ws.from_b(pts)


def clear_of_table(points_ws: np.ndarray, geometry: TaskGeometry, clearance: float) -> bool:
    """Every point over the table (footprint inflated by `clearance`) at least `clearance` above its top."""
    over = geometry.on_table(points_ws[:, :2], clearance)
    return bool(np.all(points_ws[over, 2] >= clearance))


def stacked_condition(Hs: list[np.ndarray], eps: float = 1e-3) -> float:
    """Condition number of the stacked regressor, with eps I rows so rank-deficient stacks compare."""
    sv = np.linalg.svd(np.vstack(Hs + [eps * np.eye(10)]), compute_uv=False)
    return float(sv[0] / sv[-1])


def choose_calibration_poses(model: pin.Model, ws: Workspace, geometry: TaskGeometry, frames: tuple[str, ...],
                             sensor_frame: str, q_start, n: int, rng: np.random.Generator, spread: float,
                             candidates: int, clearance: float, margin: float,
                             path_checks: int = 6) -> tuple[list[np.ndarray], float]:
    """(poses, condition number of their stacked regressor); poses[0] is q_start.

    spread: candidates are q_start + U(-spread, spread) per joint (rad), clipped to the limits minus
    `margin` (rad); clearance (m) above the configured table for every chain point, also at
    `path_checks` intermediate configurations of each move."""
    points, s_g = ChainPoints(model, ws, frames), SensorGravity(model, sensor_frame)
    lo, hi = model.lowerPositionLimit + margin, model.upperPositionLimit - margin
    q_start = np.asarray(q_start, float)
    if np.any(q_start < lo) or np.any(q_start > hi) or not clear_of_table(points(q_start), geometry, clearance):
        raise ValueError("calibration start pose is outside the joint limits (with margin) or too close to the table")
    cand = np.clip(q_start + rng.uniform(-spread, spread, (candidates, model.nq)), lo, hi)
    cand = [q for q in cand if clear_of_table(points(q), geometry, clearance)]
    H_cand = [regressor(s_g(q)) for q in cand]
    poses, Hs = [q_start], [regressor(s_g(q_start))]

    def path_clear(a, b) -> bool:
        return all(clear_of_table(points(a + u * (b - a)), geometry, clearance)
                   for u in np.linspace(0.0, 1.0, path_checks + 2)[1:-1])

    while len(poses) < n and cand:
        order = np.argsort([stacked_condition(Hs + [H]) for H in H_cand])
        pick = next((j for j in order if path_clear(poses[-1], cand[j])), None)
        if pick is None:
            break
        poses.append(cand.pop(pick))
        Hs.append(H_cand.pop(pick))
    if len(poses) < n:
        raise ValueError(f"only {len(poses)} of {n} calibration poses found within the limits and "
                         f"{clearance} m above the table (raise calibration_candidates or calibration_spread)")
    return poses, float(np.linalg.cond(np.vstack(Hs)))
