"""The dense end of hic_tau in the generated C (hicgen/codegen/dense.py): for any number of joints, both
null-space tasks, structural zeros and constants in its inputs, its four-lane and one-lane C equals the graph
of hic_law.dense_end bit for bit (-0 and +0 equal, NaN where the graph has NaN), and the barrier that makes
it so (hic_law.opaque) is needed: without it casadi folds constant factors and the C differs."""

import ctypes as ct
import subprocess

import casadi as ca
import numpy as np
import pytest

from hicgen.codegen import dense, emit, vtrig
from hicgen.codegen.build import BASE_FLAGS, WARNINGS
from hicgen.symbolic import hic_law
from hicgen.symbolic.linalg import min_of

M = 6
TIP = 0.000191389  # the LWR4+'s tip link inertia about its axis: P B P^T's constant first pivot


def _functions(n: int, elbow: bool, barrier: bool = True):
    """(front, public) on free inputs shaped as the law's ports: J_S with two structural zeros and a constant
    1 and 0 (a base joint's axis), P B P^T with a constant tip pivot and a column c * y (as a symmetric link
    makes them). front: the ports; public: tau and pivot_min from them (dense_end, as the law builds it)."""
    A = ca.SX.sym("A", ca.Sparsity.lower(n))
    cells = [(r, c) for c in range(n) for r in range(M) if not (c == n - 1 and r < 2)]  # the tip column's
    J = ca.SX.sym("J", ca.Sparsity.triplet(M, n, [r for r, _ in cells], [c for _, c in cells]))  # linear part: zeros
    ins = dict(A=A, J=J, hg=ca.SX.sym("hg", n), rhs=ca.SX.sym("rhs", M))
    if elbow:
        ins["g"] = ca.SX.sym("g", n)
    ins.update(w_S=ca.SX.sym("w_S", M), pivot_bound=ca.SX.sym("pivot_bound"), mu_fallback=ca.SX.sym("mu_fallback"))
    Af = ca.SX(n, n)
    for i in range(n):
        for j in range(i + 1):
            Af[i, j] = Af[j, i] = A[i, j]
    Af[0, 0] = TIP  # the tip link's inertia about its axis: a constant
    for i in range(1, n):
        Af[i, 0] = Af[0, i] = TIP * A[i, 0]
    Jf = ca.SX(J)
    Jf[M - 1, 0], Jf[M - 2, 0] = 1.0, 0.0  # the base joint's axis
    view = hic_law.opaque if barrier else (lambda x: x)
    ports = dict(dense_A=view(Af), dense_J=view(Jf), dense_hg=view(ins["hg"]), dense_rhs=view(ins["rhs"]))
    if elbow:
        ports["dense_g"] = view(ins["g"])
    tau, _, _, d_raw = hic_law.dense_end(ports, ins["w_S"], ins["pivot_bound"], ins["mu_fallback"])
    public = ca.Function("pub", list(ins.values()), [tau, min_of(d_raw)], list(ins), ["tau", "pivot_min"])
    fports = dict(ports, dense_A=ca.tril(ports["dense_A"]))
    front = ca.Function("front", list(ins.values()), list(fports.values()), list(ins), list(fports))
    return front, public


def _library(tmp_path, front, public, n, elbow, flags):
    tail = dense.tail(public, front, n, M, elbow)
    body = emit.body(front, reorder=False, tail=tail)
    src = "\n".join([
        "#include <math.h>", "#define casadi_real double",
        "static inline casadi_real casadi_sq(casadi_real x) { return x*x; }",
        vtrig.prelude(sincos=False, atan2=False, dense=True),
        "int kernel(const casadi_real** arg, casadi_real** res) {", *body, "}",
        # the stack the kernel will use filled with NaN first: a read of an entry it did not write shows
        "__attribute__((noinline)) static void poison(void) {",
        "  volatile unsigned char junk[1 << 16]; unsigned i;",
        "  for (i = 0; i < sizeof junk; ++i) junk[i] = 0xff;", "}",
        "int kernel_poisoned(const casadi_real** arg, casadi_real** res) { poison(); return kernel(arg, res); }", ""])
    c = tmp_path / f"k{n}{int(elbow)}.c"
    c.write_text(src)
    so = c.with_suffix(".so")
    subprocess.run(["gcc", *WARNINGS, *BASE_FLAGS, *flags, "-shared", str(c), "-o", str(so), "-lm"], check=True)
    lib = ct.CDLL(str(so))
    lib.kernel_poisoned.restype = ct.c_int
    return lib


def _spd(n, rng):
    """A's entries (column by column, the lower triangle) such that the matrix _functions builds from them, with
    its constant tip pivot TIP and first column TIP * A[i, 0], is positive definite, as an inertia is."""
    R = rng.normal(size=(n, n))
    S = R @ R.T + n * np.eye(n)
    S *= TIP / S[0, 0]
    S[1:, 0] /= TIP
    return np.array([S[i, j] for j in range(n) for i in range(j, n)])


def _inputs(public, rng, trial):
    kw = {public.name_in(i): rng.normal(0.0, 1.0, public.nnz_in(i)) for i in range(public.n_in())}
    kw["pivot_bound"], kw["mu_fallback"] = np.array([1e-6]), np.array([1e-3])
    kw["A"] = _spd(public.size1_in(0), rng)
    if trial % 4 == 1:  # a pivot raised: a rank-deficient J_S
        kw["J"][: public.nnz_in(1) // 2] = 0.0
    elif trial % 4 == 2:  # zeros, signed zeros and a NaN in the inputs
        kw["hg"][0], kw["rhs"][1], kw["w_S"][2] = -0.0, 0.0, np.nan
    elif trial % 4 == 3:
        kw["A"] *= 1e-150  # tiny pivots
    return kw


def _agree(got, want) -> bool:
    """dense.py's claim: equal (the sign of zero aside) where the graph's value is finite; where it is not,
    non-finite too (0 x inf in a product the graph leaves out can make a NaN where the graph has inf)."""
    finite = np.isfinite(want)
    return bool(np.all(got[finite] == want[finite]) and not np.any(np.isfinite(got[~finite])))


def _call(lib, public, kw):
    P = ct.POINTER(ct.c_double)
    ins = [np.ascontiguousarray(kw[public.name_in(i)], float) for i in range(public.n_in())]
    outs = [np.full(public.nnz_out(o), 7.0) for o in range(public.n_out())]
    arg = (P * len(ins))(*(x.ctypes.data_as(P) for x in ins))
    res = (P * len(outs))(*(o.ctypes.data_as(P) for o in outs))
    assert lib.kernel_poisoned(arg, res) == 0
    return outs


def _graph(public, kw):
    return [np.array(o.nonzeros(), float) for o in public.call([ca.DM(public.sparsity_in(i), kw[public.name_in(i)])
                                                                 for i in range(public.n_in())])]


@pytest.mark.parametrize("n", [1, 2, 5, 7, 9])
@pytest.mark.parametrize("elbow", [False, True])
@pytest.mark.parametrize("flags", [("-O2", "-mavx2"), ("-O2",), ("-O2", "-DHICGEN_SCALAR_TRIG"), ("-O1", "-mavx2")])
def test_the_kernel_equals_the_graph_bit_for_bit(tmp_path, n, elbow, flags):
    """The four-lane kernel (AVX2 as the dispatched clone compiles it, and SSE2) and its one-lane form
    (-DHICGEN_SCALAR_TRIG)."""
    front, public = _functions(n, elbow)
    lib = _library(tmp_path, front, public, n, elbow, flags)
    rng = np.random.default_rng(n + 10 * elbow)
    ties = 0
    for trial in range(60):
        kw = _inputs(public, rng, trial)
        if trial % 8 == 4:  # a tie of the raise: pivot_bound at the smallest pivot, mu_fallback above it
            low = _graph(public, kw)[1][0]
            if low > 1e-6:  # a full-rank J_S (n >= 6)
                kw["pivot_bound"], kw["mu_fallback"] = np.array([low]), np.array([10.0 * low])
                ties += 1
        got, want = _call(lib, public, kw), _graph(public, kw)
        for g, w in zip(got, want):
            if trial % 4 < 2:  # finite inputs, no overflow: bit for bit
                assert np.array_equal(g, w), (n, elbow, trial, g, w)
            else:  # a NaN input, or 1e150-size intermediates: equal where finite, non-finite where not
                assert _agree(g, w), (n, elbow, trial, g, w)
    assert ties > 0 or n < M


def test_without_the_barrier_casadi_folds_and_the_kernel_differs(tmp_path):
    """The gate above sees the failure it names: without hic_law.opaque, casadi re-associates the tip pivot's
    constant reciprocal into the column c * y ((c y) k -> (c k) y) and the C, which multiplies as the
    algorithm says, is off in the last bits."""
    x = ca.SX.sym("x")
    assert str((3 * x) * 4) == "(12*x)" and "copysign" in str(hic_law.opaque(3 * x) * 4)
    n = 7
    front, public = _functions(n, False, barrier=False)
    lib = _library(tmp_path, front, public, n, False, ("-O2",))
    rng = np.random.default_rng(3)
    differ = 0
    for trial in range(40):
        kw = _inputs(public, rng, 0)
        got, want = _call(lib, public, kw), _graph(public, kw)
        differ += not all(np.array_equal(g, w) for g, w in zip(got, want))
    assert differ > 0


def test_emit_writes_the_barrier_as_a_copy_and_refuses_another_copysign():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [hic_law.opaque(x * y) + x])
    body = "\n".join(emit.body(f, reorder=False))
    assert "copysign" not in body
    g = ca.Function("g", [x, y], [ca.copysign(x, y)])
    with pytest.raises(ValueError, match="copysign of two values"):
        emit.body(g)


def test_the_tail_refuses_a_front_that_misses_a_port_or_an_output():
    front, public = _functions(3, False)
    outs = [front.name_out(i) for i in range(front.n_out())]
    ins = front.sx_in()
    short = ca.Function("short", ins, front.call(ins)[:-1], front.name_in(), outs[:-1])
    with pytest.raises(ValueError, match="dense_rhs"):
        dense.tail(public, short, 3, M, False)
    pub2 = ca.Function("pub2", public.sx_in(), public.call(public.sx_in()) + [ca.SX(1)], public.name_in(),
                       ["tau", "pivot_min", "extra"])
    with pytest.raises(ValueError, match="extra"):
        dense.tail(pub2, front, 3, M, False)
