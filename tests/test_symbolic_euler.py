"""The symbolic Euler ZYX maps (hicgen.symbolic.euler) equal Pinocchio's rpy numerics."""

import casadi as ca
import numpy as np
import pinocchio as pin

from hicgen.symbolic.euler import RateMap, wrap, zyx_from_R

Phi_s, Phid_s, R_s = ca.SX.sym("Phi", 3), ca.SX.sym("Phid", 3), ca.SX.sym("R", 3, 3)
_cos = ca.SX.sym("c")
_rates = RateMap(Phi_s, ca.cos(Phi_s[1]), 1e-9)
T_f = ca.Function("T", [Phi_s], [_rates.T()])
T_inv_f = ca.Function("T_inv", [Phi_s], [_rates.T_inv()])
T_dot_f = ca.Function("T_dot", [Phi_s, Phid_s], [_rates.T_dot(Phid_s)])
extract_f = ca.Function("zyx", [R_s], list(zyx_from_R(R_s)))


def test_rate_maps_equal_pinocchio_rpy_jacobians():
    """pin's rpy = (roll, pitch, yaw) = (phi, theta, psi): our columns are pin's reversed (WORLD frame)."""
    rng = np.random.default_rng(0)
    for _ in range(100):
        Phi = np.r_[rng.uniform(-np.pi, np.pi), rng.uniform(-1.4, 1.4), rng.uniform(-np.pi, np.pi)]
        Phid = rng.normal(0, 1, 3)
        rpy, rpyd = Phi[::-1], Phid[::-1]
        J = pin.rpy.computeRpyJacobian(rpy, pin.WORLD)
        assert np.allclose(np.array(T_f(Phi)), J[:, ::-1], atol=1e-14)
        assert np.allclose(np.array(T_inv_f(Phi)), pin.rpy.computeRpyJacobianInverse(rpy, pin.WORLD)[::-1, :],
                           atol=1e-12)
        Jd = pin.rpy.computeRpyJacobianTimeDerivative(rpy, rpyd, pin.WORLD)
        assert np.allclose(np.array(T_dot_f(Phi, Phid)), Jd[:, ::-1], atol=1e-13)


def test_extraction_inverts_Rz_Ry_Rx():
    rng = np.random.default_rng(1)
    for _ in range(100):
        Phi = np.r_[rng.uniform(-np.pi, np.pi), rng.uniform(-1.5, 1.5), rng.uniform(-np.pi, np.pi)]
        R = pin.rpy.rpyToMatrix(Phi[::-1])
        out, cos_theta = extract_f(R)
        assert np.allclose(np.array(out).ravel(), Phi, atol=1e-12)
        assert abs(float(cos_theta) - np.cos(Phi[1])) < 1e-12


def test_guard_keeps_T_inv_finite_and_exact_inverse():
    g = RateMap(Phi_s, _cos, 0.05)
    f = ca.Function("g", [Phi_s, _cos], [g.T_inv(), g.T() @ g.T_inv()])
    T_inv, I = f(np.r_[0.3, np.pi / 2, -0.2], 0.0)  # exactly singular: the guard uses 0.05
    assert np.all(np.isfinite(np.array(T_inv))) and np.allclose(np.array(I), np.eye(3), atol=1e-12)


def test_wrap_maps_to_minus_pi_pi():
    a = ca.SX.sym("a")
    f = ca.Function("w", [a], [wrap(a)])
    for x in np.linspace(-10, 10, 101):
        y = float(f(x))
        assert -np.pi <= y <= np.pi and abs(np.sin(y) - np.sin(x)) < 1e-12 and abs(np.cos(y) - np.cos(x)) < 1e-12
