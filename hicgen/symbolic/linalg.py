"""Small dense factorizations on SX, written out (casadi's inv/solve on SX lose 50-500x accuracy)."""

from __future__ import annotations

import casadi as ca


def reciprocal(x):
    """1/x as 2/(2x), which is 1/x bit for bit (2x is exact for |x| < 8.9e307) but which casadi does not fold into
    the products it multiplies: it rewrites y * (1/x) as y / x, a division per product (divsd has ~4x
    the throughput cost of mulsd). One division per pivot, products after it."""
    return 2.0 / (2.0 * x)


def ldl(A):
    """Unpivoted LDL^T of a symmetric positive definite A: returns (L unit lower, d pivots)."""
    L, d, _ = ldl_raised(A)
    return L, d


def ldl_raised(A, bound=None, value=None):
    """Unpivoted LDL^T in which every pivot under `bound` is raised to at least `value` as its column is
    factored (a modified Cholesky factorization in the manner of Gill and Murray): L diag(d) L^T =
    A + diag(d - d_raw) exactly, d - d_raw >= 0, nonzero on the short pivots only, zero when none is short.
    Returns (L, d, d_raw): d the pivots used, d_raw as computed before. Without a bound, d = d_raw: the
    plain factorization. A NaN pivot compares false and becomes `value` (the runtime reports the input)."""
    n = A.size1()
    L = [[None] * n for _ in range(n)]
    d, d_raw = [None] * n, [None] * n
    for j in range(n):
        d_raw[j] = A[j, j] - sum((L[j][k] ** 2 * d[k] for k in range(j)), ca.SX(0))
        d[j] = d_raw[j] if bound is None else ca.if_else(ca.logic_or(d_raw[j] >= bound, d_raw[j] > value), d_raw[j], value)
        inv_d = reciprocal(d[j])  # one division per column, products below
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0))) * inv_d
    return L, d, d_raw


def ldl_solve(L, d, B):
    """Solve (L diag(d) L^T) X = B column by column."""
    n = len(d)
    cols = []
    for c in range(B.size2()):
        y = [None] * n
        for i in range(n):
            y[i] = B[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
        x = [None] * n
        for i in reversed(range(n)):
            x[i] = y[i] * reciprocal(d[i]) - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
        cols.append(ca.vertcat(*x))
    return ca.horzcat(*cols)


def ldl_forward(L, B):
    """L^-1 B for a unit lower-triangular L (forward substitution), column by column."""
    n = len(L)
    cols = []
    for c in range(B.size2()):
        y = [None] * n
        for i in range(n):
            y[i] = B[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))
        cols.append(ca.vertcat(*y))
    return ca.horzcat(*cols)


def scale_rows(Y, d):
    """diag(d)^-1 Y: one reciprocal per row, then products."""
    inv = [reciprocal(d[k]) for k in range(len(d))]
    return ca.vertcat(*[Y[k, :] * inv[k] for k in range(len(d))])


def symmetric_product(Y, W):
    """Y^T W when it is known to be symmetric: the upper triangle computed once and mirrored."""
    m = Y.size2()
    G = ca.SX.zeros(m, m)
    for i in range(m):
        for j in range(i, m):
            G[i, j] = ca.dot(Y[:, i], W[:, j])
            G[j, i] = G[i, j]
    return G


def skew(r):
    """[r]x such that [r]x v = r x v."""
    return ca.vertcat(ca.horzcat(0, -r[2], r[1]), ca.horzcat(r[2], 0, -r[0]), ca.horzcat(-r[1], r[0], 0))


def blkdiag(A, B):
    return ca.diagcat(A, B)


def min_of(values):
    """The smallest value, by selects (v < out ? v : out) rather than C's fmin (a libm call that makes
    the compiler spill every live register around it); equal to fmin for non-NaN values."""
    out = values[0]
    for v in values[1:]:
        out = ca.if_else(v < out, v, out)
    return out
