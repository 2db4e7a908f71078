"""The dense end of hic_tau in the generated C (hicgen/codegen/dense.py): for any number of joints, both
null-space tasks, structural zeros and constants in its inputs, its four-lane and one-lane C equals the graph
of hic_law.dense_end bit for bit where the inputs are finite and nothing overflows (-0 and +0 equal), and
otherwise is non-finite wherever the graph is (and possibly elsewhere); the barrier that makes it so
(hic_law.opaque) is needed, and the constants it cannot cover are refused (dense.folds)."""

import ctypes as ct
import re
import subprocess

import casadi as ca
import numpy as np
import pytest

from conftest import cpu_has_avx2
from hicgen.codegen import dense, emit, vtrig
from hicgen.codegen.build import BASE_FLAGS, WARNINGS
from hicgen.symbolic import hic_law
from hicgen.symbolic.linalg import min_of

M = 6
TIP = 0.000191389  # the LWR4+'s tip link inertia about its axis: P B P^T's constant first pivot


def _functions(n: int, elbow: bool, barrier: bool = True, constant_column: float = 0.0):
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
    if constant_column:  # an entry of P B P^T's first column that is a constant (parallel last joints)
        Af[1, 0] = Af[0, 1] = constant_column * TIP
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
    elif trial % 4 == 2:  # zeros, signed zeros and a non-finite wrench entry (0 inf where J_S has its zeros)
        kw["hg"][0], kw["rhs"][1] = -0.0, 0.0
        kw["w_S"][trial % 3] = [np.nan, np.inf, -np.inf][(trial // 4) % 3]
    elif trial % 4 == 3:
        kw["A"] *= 1e-150  # tiny pivots
    return kw


def _agree(got, want) -> bool:
    """dense.py's claim where an input is non-finite or an intermediate overflows: where both are finite,
    equal (the sign of zero aside); where the graph's value is not finite, the C's is not either. The C may be
    non-finite where the graph is finite (0 x inf in a product the graph leaves out)."""
    both = np.isfinite(want) & np.isfinite(got)
    return bool(np.all(got[both] == want[both]) and not np.any(np.isfinite(got[~np.isfinite(want)])))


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
    if "-mavx2" in flags and not cpu_has_avx2():
        pytest.skip("an AVX2 build needs a CPU with AVX2 to run")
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
            else:  # a non-finite input, or 1e150-size intermediates
                assert _agree(g, w), (n, elbow, trial, g, w)
        if trial % 4 == 2:  # a non-finite input: the torque has a non-finite entry (the runtime brakes on it)
            assert not np.all(np.isfinite(got[0])), (n, elbow, trial, got[0])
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


def test_a_constant_the_barrier_cannot_cover_is_refused(tmp_path):
    """copysign(c, c) is c: a constant input of the dense end is folded anyway ((L_10 r_0) A_i0 where the kernel
    computes (A_i0 r_0) L_10), and the C differs from the graph; dense.folds names such constants, and the
    generator then runs the scalar law in every body. The shipped robots have none: their laws use the kernel."""
    n = 7
    front, public = _functions(n, False, constant_column=0.37)
    assert dense.folds(front, n, M, False) == [f"dense_A[1, 0] = {0.37 * TIP!r}"]
    plain, _ = _functions(n, False)
    assert dense.folds(plain, n, M, False) == []  # zeros, the tip pivot and the +-1 of J_S pass
    lib = _library(tmp_path, front, public, n, False, ("-O2",))
    rng = np.random.default_rng(4)
    differ = sum(not all(np.array_equal(g, w) for g, w in zip(_call(lib, public, kw), _graph(public, kw)))
                 for kw in (_inputs(public, rng, 0) for _ in range(40)))
    assert differ > 0


def test_the_shipped_laws_use_the_kernel(shipped):
    robot, ctrl = shipped
    law = (ctrl.gen_dir / f"{ctrl.manifest['prefix']}_law.c").read_text()
    assert ctrl.manifest["functions"]["hic_tau"]["dense_kernel"] is True
    assert law.count("the dense end of the law, four lanes at a time") == 1


_ARR = r"(hk_\w+?|hz|hj)"


def _replay(lines, written, w):
    """The kernel's statements replayed entry by entry: every entry of its arrays read is written before (by the
    front, a zero store or the kernel itself). Returns the entries read first (should be none)."""
    done, bad = set(written), []
    for line in lines:
        if re.match(r"\s*(casadi_real|hicgen_vd) ", line):  # a declaration
            continue
        loads = [(a, int(i), w if "COPY(" in line else 1)
                 for a, i in re.findall(rf"HICGEN_COPY1?\(&\w+, {_ARR} \+ (\d+), sizeof", line)]
        stores = [(a, int(i), w if "COPY(" in line else 1)
                  for a, i in re.findall(rf"HICGEN_COPY1?\({_ARR} \+ (\d+), &\w+, sizeof", line)]
        assigned = re.match(rf"\s*{_ARR}\[(\d+)\]\s*=(?!=)", line)
        rhs = line[assigned.end():] if assigned else line
        scalars = [(a, int(i), 1) for a, i in re.findall(rf"\b{_ARR}\[(\d+)\]", rhs)]
        for a, i, k in loads + scalars:
            bad += [f"{a}[{j}]" for j in range(i, i + k) if (a, j) not in done]
        for a, i, k in stores:
            done |= {(a, j) for j in range(i, i + k)}
        if assigned:
            done.add((assigned.group(1), int(assigned.group(2))))
    return bad


@pytest.mark.parametrize("elbow", [False, True])
def test_every_entry_the_kernel_reads_is_written_first(elbow):
    """Both lane widths, 1 to 12 joints: the front's outputs, the zero stores and the kernel's own writes cover
    every entry the kernel reads (a 4-lane load reads its padding lanes too); a dropped zero store shows."""
    for n in range(1, 13):
        front, public = _functions(n, elbow)
        t = dense.tail(public, front, n, M, elbow)
        written = {(lv[:lv.index("[")], int(lv[lv.index("[") + 1:-1])) for lvs in t.lvalues for lv in lvs}
        zero = [(a, int(i)) for line in t.decls for a, i in re.findall(rf"{_ARR}\[(\d+)\]=0\.;", line)]
        wide = t.lines[t.lines.index("#if HICGEN_TRIG_LANES == 4") + 1:t.lines.index("#else")]
        narrow = t.lines[t.lines.index("#else") + 1:t.lines.index("#endif")]
        for lines, w in ((wide, dense.LANES), (narrow, 1)):
            assert _replay(lines, written | set(zero), w) == [], (n, elbow, w)
        if zero:  # the check sees a missing zero store
            assert _replay(wide, written | set(zero[1:]), dense.LANES) != [], (n, elbow)


def test_a_robot_whose_constants_would_fold_gets_the_scalar_law(robot, primitives_dir, tmp_path, monkeypatch):
    """generate(): where dense.folds names a constant, hic_tau has no kernel in any body, the manifest says so,
    and the law is still its graph bit for bit (the shipped robots have none: folds is made to name one)."""
    from hicgen.artifacts import primitives_key
    from hicgen.codegen.generate import generate
    from hicgen.controller import Controller, load_controller
    from test_vtrig import _inputs, _same

    monkeypatch.setattr(dense, "folds", lambda front, n, m, elbow: ["dense_A[1, 0] = 0.1"])
    gen = tmp_path / "gen"
    manifest = generate(robot, primitives_dir, gen, primitives_key(robot))
    assert manifest["functions"]["hic_tau"]["dense_kernel"] is False
    law = (gen / f"{manifest['prefix']}_law.c").read_text()
    assert "the dense end of the law" not in law and "_wide(" not in law
    ctrl, graph = Controller(gen, check_sources=False), load_controller(gen, backend="casadi")
    rng = np.random.default_rng(8)
    spec = ctrl.manifest["functions"]["hic_tau"]
    for trial in range(20):
        kw = _inputs(spec, rng, trial, robot.n)
        assert _same(ctrl.law.call("hic_tau", **kw), graph.law.call("hic_tau", **kw)), trial
