"""Unpivoted LDL^T of a symmetric matrix (the factorization of J_S B^-1 J_S^T + mu I, law.md "pivot_min")."""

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
