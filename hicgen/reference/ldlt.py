"""Unpivoted LDL^T of a symmetric matrix (the factorization of J_S B^-1 J_S^T, law.md "pivot_min" and "Damping")."""

from __future__ import annotations

import numpy as np


def ldlt_unpivoted(M) -> tuple[np.ndarray, np.ndarray]:
    """M = L diag(D) L^T, L unit lower triangular, no pivoting (column by column, Crout order).

    A zero pivot leaves inf/NaN in the entries below it, as the same arithmetic would in C.
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    L, D = np.eye(n), np.zeros(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(n):
            D[j] = M[j, j] - np.sum(L[j, :j] ** 2 * D[:j])
            for i in range(j + 1, n):
                L[i, j] = (M[i, j] - np.sum(L[i, :j] * L[j, :j] * D[:j])) / D[j]
    return L, D


def ldlt_raised(M, bound: float, value: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The law's damped factorization (law.md "Damping"): LDL^T column by column, each pivot under `bound`
    raised to at least `value` (a NaN one set to `value`) before the column below it is divided. Returns
    (L, D, D_raw), D the pivots used, D_raw as computed; L diag(D) L^T = M + diag(D - D_raw)."""
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    L, D, D_raw = np.eye(n), np.zeros(n), np.zeros(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        for j in range(n):
            D_raw[j] = M[j, j] - L[j, :j] ** 2 @ D[:j]
            D[j] = D_raw[j] if D_raw[j] >= bound else (D_raw[j] if D_raw[j] > value else value)
            L[j + 1:, j] = (M[j + 1:, j] - (L[j + 1:, :j] * L[j, :j]) @ D[:j]) / D[j]
    return L, D, D_raw
