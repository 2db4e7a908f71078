"""F/T payload compensation (seed, 'Estimation of unknown quantities'): w_meas = H(s_g) theta - w_hand."""

from __future__ import annotations

import casadi as ca

from hicgen.symbolic.linalg import blkdiag, skew


def regressor(s_g):
    """H(s_g) (6 x 10), theta = [m, m c, b_f, b_tau]: f = m s_g + b_f, tau = -[s_g]x (m c) + b_tau."""
    I3, Z3 = ca.SX.eye(3), ca.SX.zeros(3, 3)
    return ca.vertcat(ca.horzcat(s_g, Z3, I3, Z3), ca.horzcat(ca.SX.zeros(3, 1), -skew(s_g), Z3, I3))


def contact_wrench(b_R_S, g_b, w_meas, theta):
    """w_S (base axes, at S) = blkdiag(b_R_S, b_R_S) (H(s_g) theta - w_meas)."""
    s_g = b_R_S.T @ g_b
    return blkdiag(b_R_S, b_R_S) @ (regressor(s_g) @ theta - w_meas)
