"""The cheap forms the law uses for speed equal the textbook ones: wrap, reciprocal, selects for max/min,
and the tip-first LDL^T of B (hicgen/symbolic/euler.py, linalg.py, hic_law.py)."""

import math

import casadi as ca
import numpy as np
import pytest

from hicgen.symbolic.euler import branchless_max, wrap
from hicgen.symbolic.hic_law import joint_space_factor, lambda_S_factor, tip_first
from hicgen.symbolic.linalg import ldl_forward, ldl_raised, ldl_solve, min_of, reciprocal

x, y = ca.SX.sym("x"), ca.SX.sym("y")


def _f(expr, *args):
    return ca.Function("f", list(args), [expr])


def test_wrap_is_the_atan2_angle():
    f = _f(wrap(x), x)
    rng = np.random.default_rng(0)
    for a in np.r_[rng.uniform(-20, 20, 2000), [0.0, 1e-300, -1e-300, 3.0, -3.0]]:
        w, ref = float(f(a)), math.atan2(math.sin(a), math.cos(a))
        assert -math.pi <= w < math.pi
        assert abs(w - ref) < 8e-15 * max(1.0, abs(a)), a
    assert float(f(math.pi)) == -math.pi  # the boundary: [-pi, pi), where atan2 gives +pi


def test_reciprocal_is_one_over_x_bit_for_bit_and_stays_a_product():
    f = _f(reciprocal(x), x)
    rng = np.random.default_rng(1)
    with np.errstate(over="ignore"):  # 1 / 5e-324 = inf, both ways
        for v in np.r_[10.0 ** rng.uniform(-300, 300, 500) * rng.choice([-1, 1], 500), [5e-324, 2.2e-308, 1.0]]:
            assert float(f(v)) == np.float64(1.0) / v
    g = ca.Function("g", [x, y], [y * reciprocal(x), 3 * y * reciprocal(x)], {"cse": True})
    ops = [g.instruction_id(k) for k in range(g.n_instructions())]
    assert ops.count(ca.OP_DIV) == 1  # casadi would rewrite y * (1 / x) as y / x, a division per product


def test_selects_equal_max_and_min():
    fmax = _f(branchless_max(x, y), x, y)
    a, b, c = ca.SX.sym("a"), ca.SX.sym("b"), ca.SX.sym("c")
    fmin = ca.Function("fmin", [a, b, c], [min_of([a, b, c])])
    rng = np.random.default_rng(2)
    for _ in range(500):
        u = rng.normal(size=3) * 10.0 ** rng.integers(-5, 5)
        assert float(fmax(u[0], u[1])) == max(u[0], u[1])
        assert float(fmin(*u)) == min(u)
    for bad in (ca.OP_FMIN, ca.OP_FMAX):  # no libm fmin/fmax call left in the generated C
        assert bad not in [fmax.instruction_id(k) for k in range(fmax.n_instructions())]
        assert bad not in [fmin.instruction_id(k) for k in range(fmin.n_instructions())]


@pytest.mark.parametrize("n", [6, 7])
def test_tip_first_factor_solves_B(n):
    """P B P^T = L D L^T: B^-1 x = P (P B P^T)^-1 P x and J B^-1 J^T = Y^T D^-1 Y, against numpy."""
    rng = np.random.default_rng(n)
    A = rng.normal(size=(n, n))
    B_num = A @ A.T + n * np.eye(n)
    J_num = rng.normal(size=(6, n))
    v_num = rng.normal(size=n)
    B, J, v = ca.SX.sym("B", n, n), ca.SX.sym("J", 6, n), ca.SX.sym("v", n)
    L, d = joint_space_factor(B)
    Y, W, _, _ = lambda_S_factor(J, (L, d))
    Binv_v = tip_first(ldl_solve(L, d, tip_first(v)))
    JBinv_v = W.T @ ldl_forward(L, tip_first(v))
    f = ca.Function("f", [B, J, v], [Binv_v, Y.T @ W, JBinv_v])
    got = [np.array(o) for o in f(B_num, J_num, v_num)]
    Binv = np.linalg.inv(B_num)
    assert np.allclose(got[0].ravel(), Binv @ v_num, rtol=1e-12, atol=1e-14)
    assert np.allclose(got[1], J_num @ Binv @ J_num.T, rtol=1e-12, atol=1e-14)
    assert np.allclose(got[2].ravel(), J_num @ Binv @ v_num, rtol=1e-12, atol=1e-14)
    # the elimination order is the reversal: the first pivot is B's last diagonal entry
    assert float(ca.Function("d0", [B], [d[0]])(B_num)) == B_num[n - 1, n - 1]


def test_raised_ldl_factors_the_matrix_plus_a_diagonal_on_its_short_pivots_only():
    """ldl_raised (the law's damping, docs/law.md): L D L^T = M + diag(D - D_raw), D_raw >= bound kept,
    short ones raised to at least the value (negative and NaN ones set to it), against the reference's numpy
    version."""
    from hicgen.reference import ldlt_raised
    rng = np.random.default_rng(3)
    M_sym, bound, value = ca.SX.sym("M", 6, 6), ca.SX.sym("b"), ca.SX.sym("v")
    L, d, d_raw = ldl_raised(M_sym, bound, value)
    f = ca.Function("f", [M_sym, bound, value], [ca.vertcat(*[ca.horzcat(*[L[i][j] if i > j else float(i == j)
                                                                          for j in range(6)]) for i in range(6)]),
                                                  ca.vertcat(*d), ca.vertcat(*d_raw)])
    raised_seen = 0
    for k in range(40):
        U = rng.normal(size=(6, 6))
        s = np.exp(rng.uniform(-9, 1, 6)) if k % 2 else np.r_[np.ones(5), 0.0]  # ill-conditioned or singular
        M = U @ np.diag(s) @ U.T
        b, v = 10.0 ** rng.uniform(-8, -2), 10.0 ** rng.uniform(-4, -1)
        L_n, D_n, D_raw_n = (np.array(o) for o in f(M, b, v))
        D_n, D_raw_n = D_n.ravel(), D_raw_n.ravel()
        L_r, D_r, D_raw_r = ldlt_raised(M, b, v)
        assert np.allclose(L_n, L_r, rtol=1e-9, atol=1e-9) and np.allclose(D_n, D_r, rtol=1e-9, atol=1e-15)
        short = ~(D_raw_n >= b)
        assert np.array_equal(short, ~(D_raw_r >= b))
        assert np.array_equal(D_n[short], np.maximum(D_raw_n[short], v)) and np.array_equal(D_n[~short], D_raw_n[~short])
        E = D_n - D_raw_n
        assert np.all(E[~short] == 0.0) and np.all(E >= 0.0)
        assert np.allclose(L_n @ np.diag(D_n) @ L_n.T, M + np.diag(E), rtol=0, atol=1e-12 * max(1.0, np.abs(M).max()))
        raised_seen += int(np.any(E > 0))
    assert raised_seen >= 10  # the property is tested where the damping acts, not only on exact factorizations
    # NaN pivots are replaced (a NaN input then shows in L, where the runtime sees it), never kept
    _, D_nan, _ = (np.array(o) for o in f(np.full((6, 6), np.nan), 1e-6, 1e-3))
    assert np.all(D_nan.ravel() == 1e-3)
