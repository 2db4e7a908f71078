"""Euler ZYX (R = Rz(psi) Ry(theta) Rx(phi), Phi = (psi, theta, phi)) per docs/law.md "Euler ZYX".

The cos_min guard: where 1/cos(theta) appears, cos(theta) becomes c_bar = max(cos(theta), cos_min);
T, T^-1 and T_dot are all written with c_bar in place of cos(theta) (sin(theta) unchanged).
cos_min=None means no guard (the exact maps, valid for |theta| < pi/2).
"""

from __future__ import annotations

import numpy as np


def wrap(a):
    """wrap(a) = atan2(sin a, cos a), elementwise (law.md, "Angle wrap")."""
    a = np.asarray(a, dtype=float)
    return np.arctan2(np.sin(a), np.cos(a))


def Rx(a: float) -> np.ndarray:
    """Elementary rotation about x."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def Ry(a: float) -> np.ndarray:
    """Elementary rotation about y."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def Rz(a: float) -> np.ndarray:
    """Elementary rotation about z."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def R_zyx(Phi) -> np.ndarray:
    """R_ZYX(Phi) = Rz(psi) Ry(theta) Rx(phi) (seed, "Notation": ws_R_ee = R_ZYX(Phi))."""
    psi, theta, phi = Phi
    return Rz(psi) @ Ry(theta) @ Rx(phi)


def zyx_from_R(R) -> np.ndarray:
    """Phi = (atan2(R10, R00), atan2(-R20, sqrt(R00^2 + R10^2)), atan2(R21, R22)) (law.md), cos(theta) >= 0."""
    R = np.asarray(R, dtype=float)
    psi = np.arctan2(R[1, 0], R[0, 0])
    theta = np.arctan2(-R[2, 0], np.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2))
    phi = np.arctan2(R[2, 1], R[2, 2])
    return np.array([psi, theta, phi])


def c_bar(theta: float, cos_min: float | None) -> float:
    """c_bar = max(cos(theta), cos_min), or cos(theta) when unguarded (law.md, "Guard")."""
    c = float(np.cos(theta))
    return c if cos_min is None else max(c, float(cos_min))


def T(Phi, cos_min: float | None = None) -> np.ndarray:
    """omega = T(Phi) Phi_dot, T = [[0, -s_psi, c_psi c_th], [0, c_psi, s_psi c_th], [1, 0, -s_th]] (law.md)."""
    psi, theta, _ = Phi
    cp, sp = np.cos(psi), np.sin(psi)
    ct, st = c_bar(theta, cos_min), np.sin(theta)
    return np.array([[0.0, -sp, cp * ct], [0.0, cp, sp * ct], [1.0, 0.0, -st]])


def T_inv(Phi, cos_min: float | None = None) -> np.ndarray:
    """T^-1 = [[c_psi s_th/c_th, s_psi s_th/c_th, 1], [-s_psi, c_psi, 0], [c_psi/c_th, s_psi/c_th, 0]] (law.md)."""
    psi, theta, _ = Phi
    cp, sp = np.cos(psi), np.sin(psi)
    ct, st = c_bar(theta, cos_min), np.sin(theta)
    return np.array([[cp * st / ct, sp * st / ct, 1.0], [-sp, cp, 0.0], [cp / ct, sp / ct, 0.0]])


def T_dot(Phi, Phi_dot, cos_min: float | None = None) -> np.ndarray:
    """T_dot = dT/dt along (Phi, Phi_dot) (law.md "T_dot is the time derivative of T"), c_th -> c_bar."""
    psi, theta, _ = Phi
    psi_d, theta_d, _ = Phi_dot
    cp, sp = np.cos(psi), np.sin(psi)
    ct, st = c_bar(theta, cos_min), np.sin(theta)
    return np.array(
        [
            [0.0, -cp * psi_d, -sp * ct * psi_d - cp * st * theta_d],
            [0.0, -sp * psi_d, cp * ct * psi_d - sp * st * theta_d],
            [0.0, 0.0, -ct * theta_d],
        ]
    )
