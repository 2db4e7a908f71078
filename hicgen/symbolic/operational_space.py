"""Operational state of E in ws, analytic Jacobian J_A = A J_S, its drift, and Lambda_S^-1 (seed, inner loop)."""

from __future__ import annotations

import dataclasses

import casadi as ca

from hicgen.symbolic.euler import RateMap
from hicgen.symbolic.linalg import blkdiag, skew


@dataclasses.dataclass
class OperationalState:
    x: ca.SX              # [ws_p_E; Phi] (6)
    xd: ca.SX             # J_A qdot (6)
    cos_theta: ca.SX      # cos(theta) of ws_R_E, before the guard
    A: ca.SX              # J_A = A b_J_S (6x6)
    A_inv: ca.SX          # explicit inverse of A (6x6)
    Jdot_A_qdot: ca.SX    # (6)
    rates: RateMap
    T: ca.SX              # the ZYX rate map (3x3)
    ws_R_b: ca.DM         # base axes to ws axes (constant)
    r: ca.SX              # b_p_E - b_p_S

    def A_inv_times(self, v):
        """A^-1 v without forming A^-1 = [[I, [r]x], [0, I]] blkdiag(ws_R_b, ws_R_b)^T blkdiag(I, T): the three
        factors applied in turn (T's zeros and the constant rotation used as they are)."""
        w_lin = self.ws_R_b.T @ v[0:3]
        w_ang = self.ws_R_b.T @ (self.T @ v[3:6])
        return ca.vertcat(w_lin + skew(self.r) @ w_ang, w_ang)


def operational_state(prims, frames, ws_R_b, b_p_ws, q, qd, cos_min) -> OperationalState:
    """x, xdot, J_A and Jdot_A qdot of E in ws (seed: J_A = blkdiag(I, T^-1) ws_J_E)."""
    S, E = frames.sensor, frames.end_effector
    b_p_E, b_R_E = prims.pose(E, q)
    b_p_S, _ = prims.pose(S, q)
    b_J_S = prims.J(S, q)
    ws_p_E = ws_R_b @ (b_p_E - b_p_ws)
    Phi, cos_theta, rates = RateMap.of_R(ws_R_b @ b_R_E, cos_min)
    T, T_inv = rates.T(), rates.T_inv()

    r = b_p_E - b_p_S
    I3, Z3 = ca.SX.eye(3), ca.SX.zeros(3, 3)
    shift_S_to_E = ca.vertcat(ca.horzcat(I3, -skew(r)), ca.horzcat(Z3, I3))      # b_J_E = shift b_J_S
    shift_E_to_S = ca.vertcat(ca.horzcat(I3, skew(r)), ca.horzcat(Z3, I3))
    rot_ws = blkdiag(ws_R_b, ws_R_b)
    A = blkdiag(I3, T_inv) @ rot_ws @ shift_S_to_E
    A_inv = shift_E_to_S @ rot_ws.T @ blkdiag(I3, T)

    ws_twist_E = rot_ws @ (shift_S_to_E @ (b_J_S @ qd))
    Phi_dot = T_inv @ ws_twist_E[3:6]
    xd = ca.vertcat(ws_twist_E[0:3], Phi_dot)
    ws_Jdot_qdot_E = rot_ws @ prims.Jdot_qdot(E, q, qd)
    Jdot_A_qdot = ca.vertcat(
        ws_Jdot_qdot_E[0:3],
        T_inv @ (ws_Jdot_qdot_E[3:6] - rates.T_dot(Phi_dot) @ Phi_dot),
    )
    return OperationalState(ca.vertcat(ws_p_E, Phi), xd, cos_theta, A, A_inv, Jdot_A_qdot, rates, T, ws_R_b, r)
