"""Hybrid impedance outer loop (Anderson & Spong 1988) and the operational-space inner loop (seed)."""

from __future__ import annotations

import casadi as ca

from hicgen.symbolic.euler import wrap
from hicgen.symbolic.linalg import ldl, ldl_forward, ldl_raised, ldl_solve, scale_rows, symmetric_product


def a_cmd(x, xd, ws_F, x_des, xd_des, xdd_des, F_des, s, K, D, c, K_f, B_f):
    """Impedance on x, y, Phi (with the -F term on translations), direct force control, blended by s."""
    e = ca.vertcat(x_des[0:3] - x[0:3], wrap(x_des[3:6] - x[3:6]))
    a_pos = xdd_des + D * (xd_des - xd) + K * e
    a_pos[0:3] = a_pos[0:3] - c * ws_F
    a_force = -B_f * xd[0:3] + K_f * (F_des - ws_F)
    return ca.vertcat((1 - s) * a_pos[0:3] + s * a_force, a_pos[3:6])


def tip_first(x):
    """The rows (joints) of x in the factor's order, the tip joint first: P x with P the reversal (P = P^T = P^-1)."""
    return x[list(reversed(range(x.size1()))), :]


def joint_space_factor(B):
    """LDL^T (L_B, d_B) of P B P^T, the joint-space inertia with the joints eliminated tip first: the tip
    joint's column of J_S is the sparsest (no linear part when S is on its axis, a flange or F/T sensor),
    so the forward substitutions and the Gram product below skip its zeros. B^-1 x = P (P B P^T)^-1 P x."""
    return ldl(tip_first(tip_first(B).T).T)


def lambda_S_factor(b_J_S, B_factor, pivot_bound=None, pivot_value=None):
    """Y = L_B^-1 P J_S^T, W = D_B^-1 Y and the LDL^T of Lambda_S^-1 = Y^T W = J_S B^-1 J_S^T, each pivot under
    pivot_bound replaced by pivot_value (docs/law.md "Damping"; none replaced: the exact law). Returns
    (Y, W, (L, d), d_raw): d the pivots used, d_raw as computed."""
    L_B, d_B = B_factor
    Y = ldl_forward(L_B, tip_first(b_J_S.T))                     # L_B^-1 P J_S^T (n x 6)
    W = scale_rows(Y, d_B)                                       # D_B^-1 L_B^-1 J_S^T
    L, d, d_raw = ldl_raised(symmetric_product(Y, W), pivot_bound, pivot_value)
    return Y, W, (L, d), d_raw


def opaque(x):
    """x, entry by entry, as copysign(x, x): the identity (NaN and the sign of zero included) that casadi does
    not simplify through. The law's dense end takes its inputs through it, so casadi's simplifier cannot fold
    their structure into it (it re-associates constant factors: (c y) k -> (c k) y where c y is an entry of B
    and k the tip pivot's reciprocal, a constant) and the graph computes what the generated C's dense kernel
    computes, operation for operation (hicgen/codegen/dense.py); emit.py writes it as a copy."""
    return ca.copysign(x, x)


def dense_ports(B, b_J_S, h, op, a, gamma_0, Binv_gamma_0=None) -> dict:
    """The inputs of the law's dense end (dense_end), each through `opaque`: dense_A = P B P^T, dense_J = J_S,
    dense_hg = h + gamma_0 and dense_rhs, the right-hand side of the 6x6 solve, A^-1 (a - Jdot_A qdot) -
    J_S B^-1 gamma_0 when the null-space task knows B^-1 gamma_0 (the posture task: J_S (B^-1 gamma_0), no
    substitution), else its first term and dense_g = P gamma_0 (the dense end forms J_S B^-1 gamma_0)."""
    out = dict(dense_A=opaque(tip_first(tip_first(B).T).T), dense_J=opaque(b_J_S), dense_hg=opaque(h + gamma_0))
    if Binv_gamma_0 is None:
        out.update(dense_rhs=opaque(op.A_inv_times(a - op.Jdot_A_qdot)), dense_g=opaque(tip_first(gamma_0)))
    else:
        out.update(dense_rhs=opaque(op.A_inv_times(a - op.Jdot_A_qdot) - b_J_S @ Binv_gamma_0))
    return out


def dense_end(ports, w_S, pivot_bound=None, pivot_value=None):
    """tau = h + J_S^T (Lambda_A a - Lambda_A Jdot_A qdot + w_S) + (I - J_S^T Jbar_S^T) gamma_0 from dense_ports.

    With J_A = A J_S: Lambda_A = Lambda_S A^-1, Lambda_S^-1 = J_S B^-1 J_S^T (its damped factorization);
    one 6x6 LDL^T serves both terms: tau = h + gamma_0 + J_S^T (w_S + Lambda_S (A^-1 (a - Jdot_A qdot) -
    J_S B^-1 gamma_0)). With P B P^T = L_B D_B L_B^T and Y = L_B^-1 P J_S^T: J_S B^-1 J_S^T = Y^T D_B^-1 Y
    (upper triangle once) and J_S B^-1 gamma_0 = Y^T D_B^-1 L_B^-1 P gamma_0: forward substitutions only.
    Returns (tau, B_factor, Lambda_factor, d_raw): (L_B, d_B) = ldl(P B P^T), the factor of Lambda_S^-1 as
    lambda_S_factor gives it."""
    J = ports["dense_J"]
    B_factor = ldl(ports["dense_A"])
    _, W, Lambda_factor, d_raw = lambda_S_factor(J, B_factor, pivot_bound, pivot_value)
    rhs = ports["dense_rhs"]
    if "dense_g" in ports:
        rhs = rhs - W.T @ ldl_forward(B_factor[0], ports["dense_g"])
    wrench = ldl_solve(*Lambda_factor, rhs)
    return ports["dense_hg"] + J.T @ (w_S + wrench), B_factor, Lambda_factor, d_raw


def inner_loop_blocks(b_J_S, B_factor, op, Lambda_factor):
    """Lambda_A = Lambda_S A^-1 and the null projector I - J_S^T Jbar_S^T from the law's own factorization,
    for inspection only (the law never forms them)."""
    Lambda_A = ldl_solve(*Lambda_factor, op.A_inv)
    Binv_JT = tip_first(ldl_solve(*B_factor, tip_first(b_J_S.T)))  # B^-1 J_S^T
    Jbar_S_T = ldl_solve(*Lambda_factor, Binv_JT.T)                # Lambda_S J_S B^-1
    return dict(Lambda_A=Lambda_A, null_projector=ca.SX.eye(b_J_S.size2()) - b_J_S.T @ Jbar_S_T)
