"""The joint inputs' sin and cos computed first, four lanes at a time (hicgen/codegen/vtrig.py): the C equals
the law's .casadi graph bit for bit on every function of every shipped robot, also at the edges of sincos
(NaN, inf, the 1e6 clamp, ties of the reduction, tiny and denormal inputs), and so does its one-lane build;
the hoisting pass moves exactly the flushed inputs' sin and cos; the cores stay out of the library's API."""

import re
import subprocess

import casadi as ca
import numpy as np
import pytest

from conftest import cpu_has_v3
from hicgen.codegen import vtrig
from hicgen.controller import Controller, load_controller
from hicgen.symbolic import elementary as el

SCALAR = ("-O2", "-DHICGEN_SCALAR_TRIG")


def _edge_angles(rng, n):
    """Joint angles where sincos has its edges: the clamp, NaN/inf, the reduction's ties and hard cases."""
    inv = el._INV_PIO2
    ties = np.array([(m + 0.5) / inv for m in range(-40, 40)])       # x 2/pi near a half-integer
    ties = np.concatenate([ties, np.nextafter(ties, np.inf), np.nextafter(ties, -np.inf)])
    special = np.array([np.nan, np.inf, -np.inf, el.X_MAX, -el.X_MAX, np.nextafter(el.X_MAX, 0), 2e6, 1e300, -0.0,
                        0.0, 1e-310, -5e-324, 9.9e-61, 1e-59, np.pi / 4, -np.pi / 4, np.pi / 2, np.pi, 1e5, -99999.3])
    pool = np.concatenate([ties, special, rng.uniform(-4, 4, 40), rng.uniform(-1e6, 1e6, 20)])
    return rng.choice(pool, n)


def _inputs(spec, rng, trial, n):
    kw = {i["name"]: rng.normal(0.0, 1.0, i["rows"] * i["cols"]) for i in spec["inputs"]}
    kw.update({p: np.array([v]) for p, v in (("pivot_bound", 1e-6), ("mu_fallback", 1e-3), ("cos_min", 0.05))
               if p in kw})
    if trial % 2:
        kw["q"] = _edge_angles(rng, n)
    return kw


def _same(a, b):
    return all(np.array_equal(np.asarray(a[o]), np.asarray(b[o]), equal_nan=True) for o in a)


def test_the_c_law_equals_its_casadi_graph_bit_for_bit_at_the_edges_of_sincos(shipped):
    robot, ctrl = shipped
    graph = load_controller(ctrl.gen_dir, backend="casadi")
    rng = np.random.default_rng(11)
    compared = 0
    for name, spec in ctrl.manifest["functions"].items():
        for trial in range(40):
            kw = _inputs(spec, rng, trial, robot.n)
            a, b = ctrl.law.call(name, **kw), graph.law.call(name, **kw)
            assert _same(a, b), (name, trial, kw["q"], {o: (a[o], b[o]) for o in a if not _same({o: a[o]}, {o: b[o]})})
            compared += 1
    assert compared == 40 * len(ctrl.manifest["functions"])


def test_the_one_lane_build_equals_the_vector_build_bit_for_bit(shipped):
    robot, ctrl = shipped
    scalar = Controller(ctrl.gen_dir, opt=SCALAR)
    rng = np.random.default_rng(12)
    for name, spec in ctrl.manifest["functions"].items():
        for trial in range(30):
            kw = _inputs(spec, rng, trial, robot.n)
            assert _same(ctrl.law.call(name, **kw), scalar.law.call(name, **kw)), (name, trial)


def test_every_function_computes_the_joint_sincos_first_and_the_cores_stay_private(shipped):
    robot, ctrl = shipped
    prefix = ctrl.manifest["prefix"]
    law = (ctrl.gen_dir / f"{prefix}_law.c").read_text()
    header = (ctrl.gen_dir / f"{prefix}_law.h").read_text()
    for name, spec in ctrl.manifest["functions"].items():
        body = vtrig.bodies(law)[spec["c_name"]]
        # hic_tau's body takes the dense kernel's width (vtrig._dense_wrapper): its gather is in {body}_wide
        head = f"HICGEN_INLINE int {body}_wide(" if name == "hic_tau" else f"static int {body}("
        text = law[law.index(head):]
        text = text[:text.index("\n}\n")]
        gathered = [int(k) for k in re.findall(r"x\[\d+\] = arg\[0\] \? arg\[0\]\[(\d+)\] : 0;  /\* q\[\1\] \*/", text)]
        assert gathered == sorted(set(gathered)) and gathered, (name, gathered)  # joint angles, in order
        assert spec["vector_sincos"] == [f"q[{k}]" for k in gathered], name  # the manifest says which
        lanes = -(-len(gathered) // vtrig.LANES) * vtrig.LANES
        assert "hicgen_sincos(x + i, s + i, c + i)" in text and f"casadi_real x[{lanes}]" in text, name
        if name in ("hic_tau", "forward_kinematics"):  # the end effector's pose depends on every joint
            assert gathered == list(range(robot.n)), (name, gathered)
    assert "_vtrig_core" not in header and "vtrig_core" not in law
    exported = subprocess.run(["nm", "-D", "--defined-only", ctrl.provenance["library"]], capture_output=True,
                              text=True, check=True).stdout
    assert "vtrig" not in exported and "hicgen_sincos" not in exported


def test_hoisting_moves_exactly_the_sin_and_cos_of_flushed_input_entries():
    q, v = ca.SX.sym("q", 3), ca.SX.sym("v", 2)
    qf = el.flush_tiny(q)
    outs = [ca.sin(qf[2]) * ca.cos(qf[0]) + ca.sin(q[1]) + v[0] * ca.cos(qf[2]),  # q[1] unflushed: stays scalar
            ca.atan2(q[0], v[1]) + ca.cos(2 * qf[0])]                               # 2 q[0]: stays scalar
    f = ca.Function("f", [v, q], outs, ["v", "q"], ["a", "b"])
    full = el.lower(f)
    core, hoisted = el.lower(f, hoist=True)
    assert hoisted == [(1, 0), (1, 2)]
    assert core.name_in() == ["v", "q", "vtrig_sin", "vtrig_cos"] and core.name_out() == f.name_out()
    rng = np.random.default_rng(13)
    sincos = ca.Function("sc", [x := ca.SX.sym("x")], list(el.sincos(el.flush_tiny(x))))
    for _ in range(200):
        vv, qq = rng.normal(size=2), np.concatenate([rng.uniform(-5, 5, 2), _edge_angles(rng, 1)])
        s, c = zip(*[[float(t) for t in sincos(qq[k])] for _, k in hoisted])
        a, b = full(vv, qq), core(vv, qq, np.array(s), np.array(c))
        assert all(np.array_equal(np.array(x), np.array(y), equal_nan=True) for x, y in zip(a, b))
    # a function without trigonometry of its inputs hoists nothing (and is generated as before)
    g = ca.Function("g", [v], [ca.sin(v[0] * v[1])])
    assert el.lower(g, hoist=True)[1] == []


def test_the_prelude_constants_are_elementarys_own():
    """The C literals read back as the exact doubles of elementary.py (a typo would break the bit identity)."""
    text = vtrig.prelude()
    for v in (el._INV_PIO2, el._P1, el._P2, el._P2T, el.ROUND_SHIFT, el.TINY, el.X_MAX, *el._S, *el._C):
        assert vtrig._c(v) in text and float(vtrig._c(v)) == v


def test_wrap_refuses_a_source_without_the_named_functions():
    with pytest.raises(ValueError, match="no casadi entry point"):
        vtrig.wrap("int main(void) { return 0; }\n", "", {"f": dict(core="f_vtrig_core")})


def test_the_bit_identity_check_sees_a_reassociated_reduction(robot, primitives_dir, tmp_path, monkeypatch):
    """The comparison above can fail: with the prelude's reduction reassociated, x - (k P1 + k P2) - k P2T, a
    change of an ulp here and there, the generated C no longer equals the graph."""
    from hicgen.artifacts import primitives_key
    from hicgen.codegen.generate import generate

    bad = vtrig._PRELUDE.replace("r = ((x - k * @P1@) - k * @P2@) - k * @P2T@;", "r = (x - (k * @P1@ + k * @P2@)) - k * @P2T@;")
    assert bad != vtrig._PRELUDE
    monkeypatch.setattr(vtrig, "_PRELUDE", bad)
    generate(robot, primitives_dir, tmp_path / "gen", primitives_key(robot))
    ctrl = Controller(tmp_path / "gen", check_sources=False)
    graph = load_controller(tmp_path / "gen", backend="casadi", check_sources=False)
    rng = np.random.default_rng(14)
    differ = sum(not _same(ctrl.law.call("forward_kinematics", **kw), graph.law.call("forward_kinematics", **kw))
                 for kw in (dict(q=rng.uniform(-1e4, 1e4, robot.n)) for _ in range(200)))
    assert differ > 0


LANE_MAIN = r"""
#include <stdio.h>
#include <stdlib.h>
int main(int argc, char** argv) {
  long n = argc > 3 ? atol(argv[3]) : 0, i;
  double *x = malloc(sizeof(double) * n), *out = malloc(sizeof(double) * 2 * n);
  FILE* f = fopen(argv[1], "rb");
  if (!f || fread(x, sizeof(double), (size_t)n, f) != (size_t)n) return 2;
  fclose(f);
  for (i = 0; i < n; i += HICGEN_TRIG_LANES) hicgen_sincos(x + i, out + i, out + n + i);
  f = fopen(argv[2], "wb");
  if (!f || fwrite(out, sizeof(double), (size_t)(2 * n), f) != (size_t)(2 * n)) return 3;
  fclose(f);
  return 0;
}
"""


def _lane_values():
    """Every edge of sincos(flush_tiny(x)), and their neighbours: TINY, the denormals, +-0, the 1e6 clamp, the
    ties of both roundings (x 2/pi and k/4 near half-integers), multiples of pi/2, NaN, +-inf."""
    inv = el._INV_PIO2
    edges = [el.TINY, 1e-310, 5e-324, 0.0, el.X_MAX, 1.0, np.pi / 4, np.pi / 2, 3.0, 1e5]
    edges += [(m + 0.5) / inv for m in range(-200, 200)] + [m / inv for m in range(-200, 200)]
    edges += [(4 * m + 2) / inv for m in range(-50, 50)]  # k = 4m + 2: j = +-2 by the tie of round(k/4)
    x = np.array(edges)
    x = np.concatenate([x, -x])
    near = np.concatenate([x] + [np.nextafter(x, t) for t in (np.inf, -np.inf)])
    near = np.concatenate([near, np.nextafter(np.nextafter(near, np.inf), np.inf)])
    rng = np.random.default_rng(15)
    more = np.concatenate([rng.uniform(-4, 4, 4000), rng.uniform(-1.1e6, 1.1e6, 4000), [np.nan, np.inf, -np.inf, 2e6]])
    x = np.concatenate([near, more])
    return np.concatenate([x, np.zeros(-len(x) % vtrig.LANES)])


def _kernel_exe(tmp_path, cc, flags, main, sincos, atan2):
    """The prelude's kernels as the law's source has them (after cfix.GUARD) with a driver `main`, built by cc:
    gcc with the law's flags, clang without -ffp-contract=off (the guard's pragma must do that job)."""
    import shutil

    from hicgen.codegen.build import BASE_FLAGS, WARNINGS
    from hicgen.codegen.cfix import GUARD

    if not shutil.which(cc):
        pytest.skip(f"{cc} not installed (.ci/run installs it)")
    if "-march=x86-64-v3" in flags and not cpu_has_v3():
        flags = ()  # the CPU cannot run the v3 build: the generic vector build is checked twice
    src, exe = tmp_path / "kernel.c", tmp_path / "kernel"
    src.write_text("#include <math.h>\n" + GUARD + "#include <string.h>\n#define casadi_real double\n"
                   + vtrig.prelude(sincos=sincos, atan2=atan2) + main)
    base = BASE_FLAGS if cc == "gcc" else [f for f in BASE_FLAGS if f != "-ffp-contract=off"]
    subprocess.run([cc, *WARNINGS, *base, "-O2", *flags, str(src), "-o", str(exe), "-lm"], check=True)
    return exe


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("flags", [(), ("-march=x86-64-v3",), ("-DHICGEN_SCALAR_TRIG",)],
                         ids=["vector-generic", "vector-v3", "one-lane"])
def test_each_lane_equals_the_graphs_sincos_bit_for_bit(tmp_path, flags, cc):
    """hicgen_sincos alone, lane by lane, against casadi's evaluation of sincos(flush_tiny(x)) on every edge
    (the whole-law comparisons above could hide a wrong flush of a tiny angle in sums of O(1) terms), as the
    law's source has it (after cfix.GUARD), by gcc and by clang (GNU vectors in both; clang contracts a*b+c
    by default, which the guard's pragma turns off: without it 646 of these lanes differ under -march=x86-64-v3)."""
    exe = _kernel_exe(tmp_path, cc, flags, LANE_MAIN, sincos=True, atan2=False)
    x = _lane_values()
    x.tofile(tmp_path / "x.f64")
    subprocess.run([str(exe), str(tmp_path / "x.f64"), str(tmp_path / "y.f64"), str(len(x))], check=True)
    got = np.fromfile(tmp_path / "y.f64")
    s, c = got[:len(x)], got[len(x):]
    sym = ca.SX.sym("x")
    sc = ca.Function("sc", [sym], list(el.sincos(el.flush_tiny(sym)))).map(len(x))
    s_ref, c_ref = (np.array(v).ravel() for v in sc(x))
    bad = ~((s == s_ref) | (np.isnan(s) & np.isnan(s_ref))) | ~((c == c_ref) | (np.isnan(c) & np.isnan(c_ref)))
    assert not bad.any(), (x[bad][:5], s[bad][:5], s_ref[bad][:5], c[bad][:5], c_ref[bad][:5])
    assert np.isnan(s[np.isnan(x)]).all() and np.array_equal(s[np.abs(x) < el.TINY], np.zeros((np.abs(x) < el.TINY).sum()))
    assert len(x) > 10000


@pytest.mark.parametrize("flag", ["-ffast-math", "-Ofast", "-fassociative-math", "-mfpmath=387"])
def test_the_law_refuses_to_compile_with_reassociating_math(shipped, flag):
    """-ffast-math would fold the 1.5 * 2^52 shift of the reduction away (sin 0, cos 1 for every joint), and x87
    evaluation (FLT_EVAL_METHOD 2) would widen it: the law's source stops the build with a message
    (hicgen/codegen/cfix.py GUARD)."""
    from hicgen.codegen.build import BASE_FLAGS

    robot, ctrl = shipped
    law = ctrl.gen_dir / f"{ctrl.manifest['prefix']}_law.c"
    extra = ["-fno-signed-zeros", "-fno-trapping-math"] if flag == "-fassociative-math" else []
    r = subprocess.run(["gcc", "-std=c99", *BASE_FLAGS, flag, *extra, "-fsyntax-only", str(law)], capture_output=True, text=True)
    message = "evaluated in double" if flag == "-mfpmath=387" else "must not be compiled with -ffast-math"  # x87
    assert r.returncode != 0 and message in r.stderr, r.stderr[-500:]
    ok = subprocess.run(["gcc", "-std=c99", *BASE_FLAGS, "-fsyntax-only", str(law)], capture_output=True, text=True)
    assert ok.returncode == 0, ok.stderr[-500:]


@pytest.mark.parametrize("n", [1, 5, 9])
def test_wrap_on_any_number_of_joints_equals_the_graph(tmp_path, n):
    """A chain-like function of n joint angles (1, one vector with padding, more than two vectors), a second
    input that is not hoisted and a NULL input pointer: generated, wrapped, compiled and called through
    casadi's C API, bit for bit the lowered graph."""
    import ctypes as ct

    from hicgen.codegen.build import BASE_FLAGS, WARNINGS
    from hicgen.codegen.cfix import guard_arithmetic, internalize_helpers, mark_unused_parameters

    q, v = ca.SX.sym("q", n), ca.SX.sym("v", 2)
    qf = el.flush_tiny(q)
    acc, outs = ca.SX(1.0), []
    for k in range(n):  # a product of rotations' entries, like a chain's forward kinematics
        acc = acc * ca.cos(qf[k]) - v[0] * ca.sin(qf[k])
        outs.append(acc + ca.sin(v[1]))
    # n atan2 (emit.py's batch over 1, 2 or 3 passes of 4 lanes), one of them an output itself, one with a
    # constant argument (stays written out), and every scalar operation emit.py writes, on inputs with ties
    ats = [ca.atan2(outs[k], v[0] - outs[k - 1] if k else v[1]) for k in range(n)]
    ops = ca.vertcat(outs[0] < v[0], outs[0] <= v[0], outs[0] == v[0], ca.logic_or(outs[0] > 0, v[1] < 0),
                     ca.logic_and(outs[0] > 0, v[1] < 0), ca.logic_not(v[0] > 0), ca.if_else(v[0] > v[1], outs[0], 0.0),
                     -outs[0], outs[0] ** 2, 2 * v[0], ca.fabs(v[1]), ca.sqrt(ca.fabs(v[1])), ca.floor(v[0]),
                     outs[0] / v[1])
    const_y = ca.vertcat(ca.atan2(0 * v[0], 1 / v[0]), ca.atan2(0 * v[0], 1 / v[1]))  # atan2(0, +-inf) at v = (0, -0)
    raw = ca.Function("g", [q, v], [ca.vertcat(*outs, *ats[1:]) + ca.sum1(ops), ats[0], const_y], ["q", "v"],
                      ["y", "a", "z"])
    full = el.lower(raw)
    core, hoisted = el.lower(raw, hoist=True, keep_atan2=True)
    from hicgen.codegen import emit

    assert bool(emit.graph(core)[2]) == (n > 0)
    assert hoisted == [(0, k) for k in range(n)]
    cg = ca.CodeGenerator("g_law.c", {"with_header": True, "casadi_int": "long long int"})
    cg.add(full)
    cg.add(core)
    cg.generate(str(tmp_path) + "/")
    src, hdr = vtrig.wrap((tmp_path / "g_law.c").read_text(), (tmp_path / "g_law.h").read_text(),
                          {"g": vtrig.core_spec(full, core, hoisted)})
    (tmp_path / "g_law.c").write_text(clone_src := guard_arithmetic(internalize_helpers(mark_unused_parameters(src))))
    assert "g_vtrig_core" not in clone_src and "g_vtrig_core" not in hdr
    assert clone_src.count("hicgen_atan2(ty + i, tx + i, tt + i)") == 1
    so = tmp_path / "libg.so"
    subprocess.run(["gcc", *WARNINGS, *BASE_FLAGS, "-O2", "-shared", str(tmp_path / "g_law.c"), "-o", str(so), "-lm"], check=True)
    lib = ct.CDLL(str(so))
    rng = np.random.default_rng(16)
    for trial in range(60):
        qq, vv = _edge_angles(rng, n), rng.normal(size=2)
        if trial % 3 == 1:
            vv = np.array([1.0, 1.0])  # ties of the comparisons; v[1] = v[0]
        elif trial % 3 == 2:
            vv = np.array([0.0, -0.0])
        y, a, z = np.full(n + n - 1, 7.0), np.full(1, 7.0), np.full(2, 7.0)
        P = ct.POINTER(ct.c_double)
        args = (P * 2)(qq.ctypes.data_as(P), None if trial % 5 == 0 else vv.ctypes.data_as(P))
        dropped = trial % 4 if trial % 4 < 3 else None  # a NULL output pointer: its results are dropped
        res = (P * 3)(*(None if k == dropped else o.ctypes.data_as(P) for k, o in enumerate((y, a, z))))
        assert lib.g(args, res, None, None, 0) == 0
        want = full(qq, np.zeros(2) if trial % 5 == 0 else vv)
        for k, (got, exp) in enumerate(zip((y, a, z), want)):
            if k == dropped:
                assert np.all(got == 7.0), (n, trial)  # untouched
            else:
                assert np.array_equal(got, np.array(exp).ravel(), equal_nan=True), (n, trial)


def test_the_law_built_by_clang_equals_the_gcc_build_bit_for_bit(shipped, tmp_path):
    """A user's clang build of the generated sources (one generic body: clang has no target_clones here; the
    vectors and the guard's no-contraction pragma as in gcc's) gives gcc's bits on every function, at the
    edges of sincos too."""
    import ctypes as ct
    import shutil

    from hicgen.codegen.build import build_library
    from hicgen.controller import CLaw

    if not shutil.which("clang"):
        pytest.skip("clang not installed (.ci/run installs it)")
    robot, ctrl = shipped
    so = build_library(ctrl.gen_dir, f"hicgen_{ctrl.manifest['prefix']}", cc="clang", build=tmp_path, log=lambda m: None)
    law = CLaw(ctrl.manifest, ct.CDLL(str(so)))
    rng = np.random.default_rng(17)
    for name, spec in ctrl.manifest["functions"].items():
        for trial in range(30):
            kw = _inputs(spec, rng, trial, robot.n)
            assert _same(ctrl.law.call(name, **kw), law.call(name, **kw)), (name, trial)


ATAN2_MAIN = r"""
#include <stdio.h>
#include <stdlib.h>
int main(int argc, char** argv) {
  long n = argc > 3 ? atol(argv[3]) : 0, i;
  double *yx = malloc(sizeof(double) * 2 * n), *out = malloc(sizeof(double) * n);
  FILE* f = fopen(argv[1], "rb");
  if (!f || fread(yx, sizeof(double), (size_t)(2 * n), f) != (size_t)(2 * n)) return 2;
  fclose(f);
  for (i = 0; i < n; i += HICGEN_TRIG_LANES) hicgen_atan2(yx + i, yx + n + i, out + i);
  f = fopen(argv[2], "wb");
  if (!f || fwrite(out, sizeof(double), (size_t)n, f) != (size_t)n) return 3;
  fclose(f);
  return 0;
}
"""


def _atan2_values():
    """(y, x) on atan2's edges: signed zeros, tiny and denormal, |y| = |x|, the 7/16 reduction boundary and its
    neighbours, every octant, huge, infinite and NaN arguments, magnitudes from 1e-300 to 1e300."""
    rng = np.random.default_rng(18)
    base = [0.0, 1e-310, 5e-324, 1e-300, 1.0, 0.4375, 7.0, 1e300, np.inf, np.nan]
    pairs = [(a, b) for a in base for b in base]
    pairs += [(0.4375 * x, x) for x in (1.0, 3.0, 1e-200, 1e200)] + [(x, x) for x in (2.0, 1e-5, 1e5)]
    y, x = (np.array(v) for v in zip(*pairs))
    y = np.concatenate([y, np.nextafter(y, np.inf), np.nextafter(y, -np.inf)])
    x = np.concatenate([x, x, x])
    sy, sx = rng.choice([-1.0, 1.0], (2, len(y)))
    y, x = np.concatenate([y, y * sy, -y]), np.concatenate([x, x * sx, -x])
    mag = 10.0 ** rng.uniform(-300, 300, (2, 6000))
    y = np.concatenate([y, mag[0] * rng.choice([-1.0, 1.0], 6000), rng.normal(size=4000)])
    x = np.concatenate([x, mag[1] * rng.choice([-1.0, 1.0], 6000), rng.normal(size=4000)])
    pad = -len(y) % vtrig.LANES
    return np.concatenate([y, np.zeros(pad)]), np.concatenate([x, np.ones(pad)])


@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("flags", [(), ("-march=x86-64-v3",), ("-DHICGEN_SCALAR_TRIG",)],
                         ids=["vector-generic", "vector-v3", "one-lane"])
def test_each_atan2_lane_equals_the_graphs_atan2_bit_for_bit(tmp_path, flags, cc):
    """hicgen_atan2 (hicgen/codegen/emit.py batches the law's atan2 into it) lane by lane against casadi's
    evaluation of elementary.atan2 on every edge, signs of zero compared too."""
    exe = _kernel_exe(tmp_path, cc, flags, ATAN2_MAIN, sincos=False, atan2=True)
    y, x = _atan2_values()
    np.concatenate([y, x]).tofile(tmp_path / "yx.f64")
    subprocess.run([str(exe), str(tmp_path / "yx.f64"), str(tmp_path / "t.f64"), str(len(y))], check=True)
    got = np.fromfile(tmp_path / "t.f64")
    ys, xs = ca.SX.sym("y"), ca.SX.sym("x")
    want = np.array(ca.Function("a", [ys, xs], [el.atan2(ys, xs)]).map(len(y))(y, x)).ravel()
    same = (got.view(np.int64) == want.view(np.int64)) | (np.isnan(got) & np.isnan(want))  # bits: -0 is not +0
    assert same.all(), (y[~same][:5], x[~same][:5], got[~same][:5], want[~same][:5])
    assert len(y) > 10000


def test_the_atan2_of_hic_tau_and_the_forward_kinematics_are_computed_together(shipped):
    """emit.py: each function with atan2 computes them in one hicgen_atan2 batch, after the instructions their
    arguments need, and the law source calls no scalar atan2 (the whole-law bit identity above covers the
    values)."""
    robot, ctrl = shipped
    law = (ctrl.gen_dir / f"{ctrl.manifest['prefix']}_law.c").read_text()
    # hic_tau's Euler angles (+ elbow) in its front and in its whole core (the bodies without AVX run it:
    # vtrig._dense_wrapper), the FK's
    assert law.count("hicgen_atan2(ty + i, tx + i, tt + i)") == 3
    assert "atan2(a" not in law and "=atan2(" not in law


def _core_bodies(law: str) -> list[str]:
    """The bodies emit.py wrote (the inlined cores with an atan2 batch) of a law source."""
    out = []
    for m in re.finditer(r"^HICGEN_INLINE int casadi_f\d+\(const casadi_real\*\* arg, .*\{\n", law, re.M):
        body = law[m.end():law.index("\n}\n", m.end())]
        if "hicgen_atan2(" in body:
            out.append(body)
    return out


def test_the_emitted_bodies_read_each_input_and_output_pointer_once(shipped):
    """emit.py: a pointer per input and output, read at the top (NULL: zeros, or a scratch array), not
    casadi's test and branch at every entry read and written."""
    robot, ctrl = shipped
    bodies = _core_bodies((ctrl.gen_dir / f"{ctrl.manifest['prefix']}_law.c").read_text())
    assert len(bodies) == 3  # hic_tau's front (with the dense kernel) and whole core, forward_kinematics
    for body in bodies:
        reads = re.findall(r"arg\[(\d+)\]", body)
        writes = re.findall(r"res\[(\d+)\]", body)
        assert reads and len(reads) == 2 * len(set(reads))  # `xi = arg[i] ? arg[i] : zeros`, once
        assert writes and len(writes) == 2 * len(set(writes))
        assert "if (res[" not in body and "]? arg[" not in body
        for i in set(reads):
            assert re.search(rf"x{i}\[\d+\]", body)
        for i in set(writes):
            assert re.search(rf"r{i}\[\d+\]=", body)


def _long_lived(order, deps, atan2, ins, span=16):
    first, last = {}, {}
    for pos, k in enumerate(order):
        for kk in (atan2 if k == -1 else [k]):
            first[kk] = pos
        for j in ([j for a in atan2 for j in deps[a]] if k == -1 else deps[k]):
            last[j] = pos
    return sum(1 for k in first if k in last and last[k] - first[k] > span
               and ins[k][0] not in (ca.OP_CONST, ca.OP_INPUT))


def test_the_schedule_is_a_topological_order_with_fewer_long_lived_values(robot, primitives_dir):
    """emit.schedule: every instruction once, after the instructions it reads, the atan2 batch after its
    arguments; in hic_tau fewer values live across more than 16 statements than in casadi's order (what the
    order is for; its effect on x86 instructions is measured in bench/README.md)."""
    from hicgen.codegen import emit
    from hicgen.symbolic.derivation import Derivation

    d = Derivation(robot, primitives_dir)
    d.functions()
    for name in ("hic_tau", "forward_kinematics"):
        core, _ = d.core(name)
        ins, deps, atan2 = emit.graph(core)
        order = emit.order(ins, deps, atan2)
        flat = [j for k in order for j in (atan2 if k == -1 else [k])]
        assert sorted(flat) == list(range(len(ins)))
        at = {k: pos for pos, k in enumerate(flat)}
        assert all(at[j] < at[k] for k in range(len(ins)) for j in deps[k])
        if name == "hic_tau":  # against casadi's order in both parts
            needed = set(order[:order.index(-1)])
            plain = ([k for k in range(len(ins)) if k in needed] + [-1]
                     + [k for k in range(len(ins)) if k not in needed and k not in set(atan2)])
            assert _long_lived(order, deps, atan2, ins) < _long_lived(plain, deps, atan2, ins)
