"""Khatib's null-space command gamma_0 for the arm's internal motion (seed, 'Design of gamma_0')."""

from __future__ import annotations

import casadi as ca

from hicgen.symbolic.euler import RateMap, wrap


def gamma_0_posture(B, q, qd, null_q, null_K, null_D):
    """Joint posture: gamma_0 = B (K (q_null - q) - D qd), so the projected motion is the joint-space
    acceleration K (q_null - q) - D qd filtered by the dynamically consistent null projector.

    Returns (gamma_0, cos_theta_null = 1, B^-1 gamma_0: the joint acceleration, so the law needs no solve)."""
    qdd_null = null_K * (null_q - q) - null_D * qd
    return B @ qdd_null, ca.SX(1.0), qdd_null


def gamma_0_elbow(prims, null_frames, q, qd, b_p_E, k_z, k_att, k_d, z_offset, phi_des, cos_min):
    """The seed's task: gamma_0 = J_im^T (K_p (x_im,des - x_im) - K_d xdot_im) on the position frame's
    altitude (held z_offset above E) and the attitude frame's third ZYX angle (held at phi_des: the
    seed's 0 is convention-dependent; with the LWR4+ URDF's frames the arm plane is vertical at pi).

    Returns (gamma_0, cos_theta of the attitude frame, None: B^-1 gamma_0 is not known without a solve)."""
    L4, L5 = null_frames
    b_p_L4, _ = prims.pose(L4, q)
    _, b_R_L5 = prims.pose(L5, q)
    Phi_L5, cos_theta_L5, rates_L5 = RateMap.of_R(b_R_L5, cos_min)
    T_inv = rates_L5.T_inv()
    # J_im = [J_v(L4); T^-1 J_w(L5)], never formed: J_im qd and J_im^T w through its two factors
    J_v4, J_w5 = prims.J(L4, q)[0:3, :], prims.J(L5, q)[3:6, :]
    e_z = b_p_E[2] + z_offset - b_p_L4[2]
    e_att = wrap(phi_des - Phi_L5[2])
    wrench = -k_d * ca.vertcat(J_v4 @ qd, T_inv @ (J_w5 @ qd))
    wrench[2] = wrench[2] + k_z * e_z
    wrench[5] = wrench[5] + k_att * e_att
    return J_v4.T @ wrench[0:3] + J_w5.T @ (T_inv.T @ wrench[3:6]), cos_theta_L5, None
