"""The reference's Euler ZYX maps (hicgen/reference/euler.py) against Pinocchio's rpy module and finite differences.

Pinocchio's rpy = (r, p, y) = (phi, theta, psi) with R = Rz(y) Ry(p) Rx(r): our Phi = (psi, theta, phi) is
rpy reversed, so T = J_rpy[:, ::-1], T^-1 = J_rpy^-1[::-1, :]. The angular velocity omega of law.md is in
the parent's axes (base/ws), i.e. Pinocchio's reference frame WORLD (= LOCAL_WORLD_ALIGNED), not LOCAL.
"""

import numpy as np
import pinocchio as pin
import pytest

from hicgen.reference.euler import R_zyx, T, T_dot, T_inv, c_bar, wrap, zyx_from_R

N_SAMPLES = 200


def random_Phi(rng, theta_max=np.pi / 2 - 1e-3):
    return np.array([rng.uniform(-np.pi, np.pi), rng.uniform(-theta_max, theta_max), rng.uniform(-np.pi, np.pi)])


@pytest.fixture
def rng():
    return np.random.default_rng(20170517)


def test_R_zyx_is_pinocchio_rpy(rng):
    for _ in range(N_SAMPLES):
        Phi = random_Phi(rng)
        assert np.allclose(R_zyx(Phi), pin.rpy.rpyToMatrix(Phi[::-1]), atol=1e-14, rtol=0)


def test_extraction_round_trip(rng):
    err = 0.0
    for _ in range(N_SAMPLES):
        Phi = random_Phi(rng)
        R = pin.rpy.rpyToMatrix(Phi[::-1])  # built by Pinocchio, not by our R_zyx
        Phi_back = zyx_from_R(R)
        err = max(err, np.max(np.abs(wrap(Phi_back - Phi))))
        assert np.cos(Phi_back[1]) >= 0.0
    assert err < 1e-12, err


def test_extraction_of_a_non_rotation_fails_round_trip():
    # A guard against a vacuous round trip: transposing R must change the angles (not a symmetric formula).
    Phi = np.array([0.3, -0.4, 1.1])
    assert not np.allclose(zyx_from_R(R_zyx(Phi).T), Phi)


def test_T_is_pinocchio_world_rpy_jacobian(rng):
    err, err_local = 0.0, 0.0
    for _ in range(N_SAMPLES):
        Phi = random_Phi(rng)
        rpy = Phi[::-1]
        J_world = pin.rpy.computeRpyJacobian(rpy, pin.WORLD)[:, ::-1]
        J_lwa = pin.rpy.computeRpyJacobian(rpy, pin.LOCAL_WORLD_ALIGNED)[:, ::-1]
        J_local = pin.rpy.computeRpyJacobian(rpy, pin.LOCAL)[:, ::-1]
        err = max(err, np.max(np.abs(T(Phi) - J_world)), np.max(np.abs(T(Phi) - J_lwa)))
        err_local = max(err_local, np.max(np.abs(T(Phi) - J_local)))
    assert err < 1e-14, err
    assert err_local > 1e-2  # omega of law.md is in parent axes: LOCAL does not match


def test_T_inv_is_pinocchio_inverse(rng):
    err = 0.0
    for _ in range(N_SAMPLES):
        Phi = random_Phi(rng, theta_max=1.4)
        J_inv = pin.rpy.computeRpyJacobianInverse(Phi[::-1], pin.WORLD)[::-1, :]
        err = max(err, np.max(np.abs(T_inv(Phi) - J_inv)) / max(1.0, np.max(np.abs(J_inv))))
    assert err < 1e-13, err


def test_T_dot_is_pinocchio_time_derivative(rng):
    err = 0.0
    for _ in range(N_SAMPLES):
        Phi, Phi_dot = random_Phi(rng), rng.normal(size=3)
        Jd = pin.rpy.computeRpyJacobianTimeDerivative(Phi[::-1], Phi_dot[::-1], pin.WORLD)[:, ::-1]
        err = max(err, np.max(np.abs(T_dot(Phi, Phi_dot) - Jd)))
    assert err < 1e-13, err


@pytest.mark.parametrize("cos_min", [None, 0.05, 0.5])
def test_T_inv_times_T_is_identity(rng, cos_min):
    # With the guard active (cos theta < cos_min) T and T^-1 are both written with c_bar: still inverses.
    err = 0.0
    for _ in range(N_SAMPLES):
        Phi = random_Phi(rng)
        err = max(err, np.max(np.abs(T_inv(Phi, cos_min) @ T(Phi, cos_min) - np.eye(3))))
        err = max(err, np.max(np.abs(T(Phi, cos_min) @ T_inv(Phi, cos_min) - np.eye(3))))
    assert err < 1e-9 if cos_min is None else err < 1e-13, err


def test_T_dot_is_finite_difference_of_T(rng):
    h, err = 1e-6, 0.0
    for _ in range(N_SAMPLES):
        Phi0, Phi_dot = random_Phi(rng, theta_max=1.4), rng.normal(size=3)
        fd = (T(Phi0 + h * Phi_dot) - T(Phi0 - h * Phi_dot)) / (2 * h)
        err = max(err, np.max(np.abs(T_dot(Phi0, Phi_dot) - fd)))
    assert err < 1e-8, err


def test_T_maps_euler_rates_to_angular_velocity(rng):
    # omega from the rotation itself: [omega]x = R_dot R^T, R_dot by central difference along Phi(t).
    h, err = 1e-6, 0.0
    for _ in range(N_SAMPLES):
        Phi0, Phi_dot = random_Phi(rng), rng.normal(size=3)
        R0 = pin.rpy.rpyToMatrix(Phi0[::-1])
        R_dot = (pin.rpy.rpyToMatrix((Phi0 + h * Phi_dot)[::-1]) - pin.rpy.rpyToMatrix((Phi0 - h * Phi_dot)[::-1])) / (2 * h)
        W = R_dot @ R0.T
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        err = max(err, np.max(np.abs(T(Phi0) @ Phi_dot - omega)))
    assert err < 1e-8, err


def test_guard_only_acts_below_cos_min(rng):
    cos_min = 0.1
    for _ in range(N_SAMPLES):
        Phi, Phi_dot = random_Phi(rng), rng.normal(size=3)
        if np.cos(Phi[1]) >= cos_min:
            assert np.array_equal(T_inv(Phi, cos_min), T_inv(Phi))
            assert np.array_equal(T_dot(Phi, Phi_dot, cos_min), T_dot(Phi, Phi_dot))
        else:
            assert c_bar(Phi[1], cos_min) == cos_min
            Ti = T_inv(Phi, cos_min)
            assert np.all(np.isfinite(Ti)) and np.max(np.abs(Ti)) <= 2.0 / cos_min + 1.0
    # at the singularity itself the guarded inverse stays bounded
    Ti = T_inv(np.array([0.3, np.pi / 2, -0.2]), cos_min)
    assert np.all(np.isfinite(Ti)) and np.max(np.abs(Ti)) <= 1.0 / cos_min + 1e-12


def test_wrap(rng):
    a = rng.uniform(-50, 50, size=1000)
    w = wrap(a)
    assert np.all(w <= np.pi) and np.all(w >= -np.pi)
    assert np.allclose(np.cos(w), np.cos(a), atol=1e-12) and np.allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert np.allclose(wrap(a + 2 * np.pi * rng.integers(-5, 5, size=a.size)), w, atol=1e-9)
    assert wrap(3 * np.pi / 2) == pytest.approx(-np.pi / 2)
