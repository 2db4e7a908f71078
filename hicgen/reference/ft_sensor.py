"""F/T payload model of the seed ("Estimation of unknowns quantities"), law.md "F/T payload compensation"."""

from __future__ import annotations

import numpy as np


def skew(v) -> np.ndarray:
    """[v]x such that [v]x w = v x w."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def H_of_g(g) -> np.ndarray:
    """H(g) = [[g, 0, I, 0], [0, -[g]x, 0, I]] (6 x 10), theta = [m, m c, b_f, b_tau] (seed, H(s_g(q)) theta)."""
    g = np.asarray(g, dtype=float)
    H = np.zeros((6, 10))
    H[0:3, 0] = g
    H[0:3, 4:7] = np.eye(3)
    H[3:6, 1:4] = -skew(g)
    H[3:6, 7:10] = np.eye(3)
    return H


def ft_estimate(H_list, w_list) -> np.ndarray:
    """theta_hat = [H(q^1); ...; H(q^n)]^+ [w_m^1; ...; w_m^n] (seed), by np.linalg.lstsq."""
    H_n = np.vstack([np.asarray(H, dtype=float) for H in H_list])
    w_n = np.concatenate([np.asarray(w, dtype=float).reshape(6) for w in w_list])
    theta, *_ = np.linalg.lstsq(H_n, w_n, rcond=None)
    return theta
