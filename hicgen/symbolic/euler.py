"""Euler ZYX angles Phi = (psi, theta, phi), R = Rz(psi) Ry(theta) Rx(phi), and their rate maps."""

from __future__ import annotations

import math

import casadi as ca

from hicgen.symbolic.linalg import reciprocal

TWO_PI = 2.0 * math.pi


def wrap(a):
    """Angle wrapped to [-pi, pi): a - 2 pi floor(a / 2 pi + 1/2), the same angle as atan2(sin a, cos a)
    (docs/law.md; the two differ only at the boundary, -pi here) for a tenth of its cost: one floor
    instead of sin, cos and atan2 (~300 x86 instructions per angle)."""
    return a - TWO_PI * ca.floor(a * (1.0 / TWO_PI) + 0.5)


def branchless_max(a, b):
    """max(a, b) as a select (a > b ? a : b): C's fmax is a libm call, and every call spills all live
    xmm registers of the law; equal to fmax(a, b) unless b is NaN."""
    return ca.if_else(a > b, a, b)


def zyx_from_R(R):
    """Phi and cos(theta) >= 0 from a rotation matrix (theta in [-pi/2, pi/2])."""
    cos_theta = ca.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2)
    Phi = ca.vertcat(ca.atan2(R[1, 0], R[0, 0]), ca.atan2(-R[2, 0], cos_theta), ca.atan2(R[2, 1], R[2, 2]))
    return Phi, cos_theta


class RateMap:
    """T(Phi) with omega = T Phi_dot, its inverse and derivative; 1/cos(theta) guarded by c_bar >= cos_min."""

    def __init__(self, Phi, cos_theta, cos_min, trig=None):
        """trig = (sin psi, cos psi, sin theta) when already known (see of_R), else from Phi."""
        psi, theta = Phi[0], Phi[1]
        self.c_bar = branchless_max(cos_theta, cos_min)
        self.s_psi, self.c_psi, self.s_theta = trig if trig is not None else (ca.sin(psi), ca.cos(psi), ca.sin(theta))

    @classmethod
    def of_R(cls, R, cos_min):
        """(Phi, cos theta, RateMap) of a rotation, the sines and cosines read off R instead of
        recomputed from the angles: sin psi = R10 / cos theta, cos psi = R00 / cos theta,
        sin theta = -R20 (four transcendental calls fewer; 0 / tiny = 0 at the exact singularity)."""
        Phi, cos_theta = zyx_from_R(R)
        inv_den = reciprocal(cos_theta + 1e-300)  # max(cos_theta, 1e-300) for cos_theta >= 0 (a sqrt) above 1e-284
        return Phi, cos_theta, cls(Phi, cos_theta, cos_min, (R[1, 0] * inv_den, R[0, 0] * inv_den, -R[2, 0]))

    def T(self):
        sp, cp, st, ct = self.s_psi, self.c_psi, self.s_theta, self.c_bar
        return ca.vertcat(ca.horzcat(0, -sp, cp * ct), ca.horzcat(0, cp, sp * ct), ca.horzcat(1, 0, -st))

    def T_inv(self):
        sp, cp, st = self.s_psi, self.c_psi, self.s_theta
        cp_ct, sp_ct = cp * reciprocal(self.c_bar), sp * reciprocal(self.c_bar)
        return ca.vertcat(ca.horzcat(cp_ct * st, sp_ct * st, 1), ca.horzcat(-sp, cp, 0), ca.horzcat(cp_ct, sp_ct, 0))

    def T_dot(self, Phi_dot):
        sp, cp, st, ct = self.s_psi, self.c_psi, self.s_theta, self.c_bar
        psi_d, theta_d = Phi_dot[0], Phi_dot[1]
        return ca.vertcat(
            ca.horzcat(0, -cp * psi_d, -sp * psi_d * ct - cp * st * theta_d),
            ca.horzcat(0, -sp * psi_d, cp * psi_d * ct - sp * st * theta_d),
            ca.horzcat(0, 0, -ct * theta_d),
        )
