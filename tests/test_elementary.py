"""sin, cos and atan2 written out in SX (hicgen/symbolic/elementary.py): accuracy against long-double libm,
the edge semantics its docstring states, the lowering pass, and that no generated library calls libm's
trigonometric functions."""

import subprocess

import casadi as ca
import numpy as np
import pytest

from hicgen.symbolic import elementary as el

x_sym, y_sym = ca.SX.sym("x"), ca.SX.sym("y")
SINCOS = ca.Function("sincos", [x_sym], list(el.sincos(x_sym)), {"cse": True})
ATAN2 = ca.Function("atan2", [y_sym, x_sym], [el.atan2(y_sym, x_sym)], {"cse": True})


def _sincos(x):
    s, c = SINCOS.map(len(x))(np.asarray(x, float))
    return np.array(s).ravel(), np.array(c).ravel()


def _atan2(y, x):
    return np.array(ATAN2.map(len(x))(np.asarray(y, float), np.asarray(x, float))).ravel()


def _ulps(a, ref):
    """|a - ref| in units of the last place of ref (ref in long double, rounded to double for the unit)."""
    ref = np.asarray(ref, np.longdouble)
    return np.abs(np.asarray(a, np.longdouble) - ref) / np.spacing(np.abs(ref.astype(np.float64)))


PI_LD = np.longdouble("3.14159265358979323846264338327950288")  # pi to long double (np.pi is the double)


def _near_multiples_of_pio2(rng, n, kmax):
    k = rng.integers(-kmax, kmax + 1, n).astype(np.longdouble)
    x = (k * (PI_LD / 2)).astype(np.float64)  # the doubles nearest k pi/2: the reduction's hard cases
    return x + rng.integers(-3, 4, n) * np.spacing(np.abs(x) + 1e-300)


@pytest.mark.parametrize("span, bound", [(4.0, 1.5), (1e3, 2.5), (1e6, 2.5)])
def test_sin_and_cos_within_a_few_ulp_of_long_double_libm(span, bound):
    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-span, span, 40000), np.linspace(-span, span, 4001),
                        rng.uniform(-1e-3, 1e-3, 2000), [0.0, -0.0, 1e-310, -1e-310, np.pi / 4, -np.pi / 4]])
    x = x[np.abs(x) < el.X_MAX]
    s, c = _sincos(x)
    xl = x.astype(np.longdouble)
    us, uc = _ulps(s, np.sin(xl)), _ulps(c, np.cos(xl))
    print(f"\n|x| <= {span:g}: sin {us.max():.2f} ulp, cos {uc.max():.2f} ulp")
    assert us.max() <= bound and uc.max() <= bound


def test_sin_and_cos_near_multiples_of_pi_over_2_keep_their_absolute_accuracy():
    """Where sin or cos is tiny, ulps of the result are meaningless; what the law sees is absolute error."""
    rng = np.random.default_rng(2)
    x = _near_multiples_of_pio2(rng, 20000, 600000)
    x = x[np.abs(x) < el.X_MAX]
    x = np.concatenate([x, [45.553093477052, -45.553093477052]])  # the double nearest a multiple of pi/2 below 1e6
    s, c = _sincos(x)
    xl = x.astype(np.longdouble)
    err = max(np.abs(s - np.sin(xl)).max(), np.abs(c - np.cos(xl)).max())
    print(f"\nabsolute error near k pi/2, |x| < 1e6: {float(err):.2e}")
    assert err < 1e-15
    # where the result is tiny, its relative error stays small too (the reduction is exact to ~1e-37 of pi/2)
    tiny = np.abs(np.sin(xl)) < 1e-9
    assert tiny.sum() > 100
    rel = np.abs(s[tiny] - np.sin(xl[tiny])) / np.abs(np.sin(xl[tiny]))
    assert float(rel.max()) < 1e-15, float(rel.max())


def test_sin_and_cos_edge_semantics():
    s, c = _sincos([np.nan, np.inf, -np.inf, el.X_MAX, -2e6, 1e300, -1.7e308, 0.0])
    assert np.isnan(s[:3]).all() and np.isnan(c[:3]).all()          # NaN and inf give NaN, like libm
    assert np.array_equal(s[3:7], np.zeros(4)) and np.array_equal(c[3:7], np.ones(4))  # beyond X_MAX: as 0
    assert s[7] == 0.0 and c[7] == 1.0
    assert np.all(np.abs(_sincos(np.linspace(-1e6 + 1, 1e6 - 1, 20001))[0]) <= 1.0)


def test_atan2_within_a_few_ulp_of_long_double_libm_over_every_quadrant():
    rng = np.random.default_rng(3)
    n = 60000
    y = rng.normal(size=n) * np.exp(rng.uniform(-30, 30, n))
    x = rng.normal(size=n) * np.exp(rng.uniform(-30, 30, n))
    th = rng.uniform(-np.pi, np.pi, n)   # unit vectors: what the law's rotation entries give
    wide = rng.normal(size=(2, n)) * np.exp(rng.uniform(-690, 690, (2, n)))  # |x|, |y| from 1e-300 to 1e300
    y = np.concatenate([y, np.sin(th), wide[0], [1.0, -1.0, 3.0, 1e-300, 1e300, -1.7e308, 5e-324]])
    x = np.concatenate([x, np.cos(th), wide[1], [1.0, -1.0, 1.0, 1.0, 1e-300, 1.7e308, -1.0]])
    u = _ulps(_atan2(y, x), np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble)))
    print(f"\natan2: {u.max():.2f} ulp (numpy's libm atan2: "
          f"{_ulps(np.arctan2(y, x), np.arctan2(y.astype(np.longdouble), x.astype(np.longdouble))).max():.2f})")
    assert u.max() <= 2.5


def test_atan2_edge_semantics():
    y = np.array([0.0, 0.0, 1.0, -1.0, 0.0, -0.0, 0.0, -0.0, np.nan, 1.0, 2.0, -2.0])
    x = np.array([1.0, -1.0, 0.0, 0.0, 0.0, 1.0, -0.0, -1.0, 1.0, np.nan, -2.0, -2.0])
    want = np.array([0.0, np.pi, np.pi / 2, -np.pi / 2, 0.0, 0.0, 0.0, np.pi, np.nan, np.nan, 3 * np.pi / 4, -3 * np.pi / 4])
    got = _atan2(y, x)
    assert np.allclose(got, want, rtol=1e-15, atol=0.0, equal_nan=True), (got, want)
    zeros = (want == 0.0)
    assert not np.signbit(got[zeros]).any(), got[zeros]  # +0, as documented (C gives -0 for atan2(-0, x > 0))
    assert np.isnan(_atan2([np.inf, 1.0, -np.inf], [1.0, np.inf, np.inf])).all()  # documented: inf gives NaN


def test_lower_replaces_every_trig_op_and_keeps_everything_else():
    q = ca.SX.sym("q", 4)
    outs = [ca.vertcat(ca.sin(q[0]) * ca.cos(q[0]) + ca.atan2(q[1], q[2]), ca.cos(q[1]) / (1 + q[3] ** 2)),
            ca.sin(q), ca.sqrt(ca.fabs(q[3])) + ca.floor(q[2]) - ca.if_else(q[0] > q[1], q[2], q[3])]
    f = ca.Function("f", [q], outs, ["q"], ["a", "b", "c"], {"cse": True})
    g = el.lower(f)
    ops = {g.instruction_id(k) for k in range(g.n_instructions())}
    assert not ops & {ca.OP_SIN, ca.OP_COS, ca.OP_TAN, ca.OP_ATAN2}
    assert (g.name(), g.name_in(), g.name_out()) == (f.name(), f.name_in(), f.name_out())
    assert [g.sparsity_out(i) == f.sparsity_out(i) for i in range(3)] == [True] * 3
    rng = np.random.default_rng(4)
    for _ in range(200):
        v = rng.uniform(-3, 3, 4)
        for a, b in zip(f(v), g(v)):
            assert np.allclose(np.array(a), np.array(b), rtol=4e-16, atol=4e-16)
    # without trig the function is rebuilt operation for operation: bit-identical results
    h = ca.Function("h", [q], [outs[2], q[0] * q[1] - q[2]], {"cse": True})
    hl = el.lower(h)
    assert hl.n_instructions() == h.n_instructions()
    for _ in range(50):
        v = rng.normal(size=4)
        assert all(np.array_equal(np.array(a), np.array(b)) for a, b in zip(h(v), hl(v)))


def test_sin_and_cos_of_one_argument_share_their_reduction():
    x = ca.SX.sym("x")
    both = el.lower(ca.Function("f", [x], [ca.sin(x) + ca.cos(x)]))
    one = el.lower(ca.Function("g", [x], [ca.sin(x)]))
    assert both.n_instructions() <= one.n_instructions() + 5   # sin alone needs both kernels (quadrants 1, 3)


def test_no_generated_library_calls_libm_trigonometry(shipped):
    """The generated law's results do not depend on the libm it is linked with: no sin, cos, sincos,
    tan or atan2 symbol is imported by the library (sqrt and floor are single instructions or exact)."""
    robot, ctrl = shipped
    lib = ctrl.provenance["library"]
    undefined = subprocess.run(["nm", "-u", "-D", lib], capture_output=True, text=True, check=True).stdout.split()
    names = {u.split("@")[0] for u in undefined}
    assert not names & {"sin", "cos", "sincos", "tan", "atan", "atan2", "asin", "acos"}, sorted(names)
    law = (ctrl.gen_dir / f"{ctrl.manifest['prefix']}_law.c").read_text()
    for fn in ("sin(", "cos(", "atan2("):
        assert f" {fn}" not in law and f"={fn}" not in law and f"({fn}" not in law, fn


def test_flush_tiny_sets_entries_below_1e_60_to_zero_and_keeps_nan():
    v = ca.SX.sym("v", 9)
    f = ca.Function("f", [v], [el.flush_tiny(v)])
    x = np.array([1e-59, -1e-59, 9.9e-61, 3e-79, -1e-310, 5e-324, 0.0, np.nan, 1.0])
    y = np.array(f(x)).ravel()
    assert np.array_equal(y[:7], [1e-59, -1e-59, 0.0, 0.0, 0.0, 0.0, 0.0]) and np.isnan(y[7]) and y[8] == 1.0
    # above the threshold one input's fourth power (the cos kernel's r^4, four velocity factors) stays normal
    assert (el.TINY ** 4) > np.finfo(float).tiny * 1e60


def test_tiny_joint_inputs_are_taken_as_zero_by_every_law_function_and_nan_stays_nan(shipped):
    """elementary.flush_tiny on q and qd (hicgen/symbolic/derivation.py): denormal or tiny entries give the
    result of exact zeros, bit for bit (no denormal arithmetic, bench/README.md "The law alone over adversarial
    inputs"); a NaN entry still gives NaN."""
    robot, ctrl = shipped
    rng = np.random.default_rng(6)
    checked = 0
    for name, spec in ctrl.manifest["functions"].items():
        names = [i["name"] for i in spec["inputs"]]
        for k in ("q", "qd"):
            if k not in names:
                continue
            for trial in range(6):
                kw = {i["name"]: rng.normal(0.0, 1.0, i["rows"] * i["cols"]) for i in spec["inputs"]}
                kw.update({p: np.array([v]) for p, v in (("pivot_bound", 1e-6), ("mu_fallback", 1e-3), ("cos_min", 0.05))
                           if p in kw})
                idx = rng.choice(robot.n, 3, replace=False)
                zero, tiny, nan = (dict(kw, **{k: kw[k].copy()}) for _ in range(3))
                zero[k][idx] = 0.0
                tiny[k][idx] = [1e-310, -5e-324, 9e-61, 3e-79, -2e-81, 1e-160][trial % 6]
                nan[k][idx[0]] = np.nan
                a, b = ctrl.law.call(name, **zero), ctrl.law.call(name, **tiny)
                for o in a:
                    assert np.array_equal(np.asarray(a[o]), np.asarray(b[o])), (name, k, o)
                assert any(np.isnan(np.asarray(v)).any() for v in ctrl.law.call(name, **nan).values()), (name, k)
                checked += 1
    assert checked >= 6 * 5


def _ops(f):
    return [f.instruction_id(k) for k in range(f.n_instructions())]


def test_the_quadrant_and_octant_are_chosen_without_selects_or_equality_tests():
    """docs/law.md: no data-dependent branch. gcc compiles `==` and `c ? x : 0` into branches; sin/cos keep one
    select (the |x| >= 1e6 clamp, the same branch for every sane input) and no ==; atan2 no select and one ==
    (v == 0, true only for x = y = 0)."""
    s, a = _ops(SINCOS), _ops(ATAN2)
    assert s.count(ca.OP_EQ) == 0 and s.count(ca.OP_IF_ELSE_ZERO) == 1, (s.count(ca.OP_EQ), s.count(ca.OP_IF_ELSE_ZERO))
    assert a.count(ca.OP_IF_ELSE_ZERO) == 0 and a.count(ca.OP_EQ) == 1
    assert ca.OP_FLOOR not in s  # k and its quadrant are rounded by the 1.5 * 2^52 shift (no libm floor)
