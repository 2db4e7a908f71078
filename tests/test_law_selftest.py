"""The law's self-test (<P>_law_selftest, run by <P>_init): the library's law on built-in inputs against the
outputs of the verified .casadi graph, computed at generation. Exact for the library's own builds; within the
tolerance, and reported as not exact, for a build that rounds differently (FMA); refused at init for a law
object that is not the verified one."""

import ctypes as ct
import re
import shutil

import numpy as np
import pytest

from conftest import cpu_has_v3
from hicgen import runtime_spec
from hicgen.codegen.generate import selftest_cases
from hicgen.controller import Controller, ProvenanceError
from hicgen.symbolic import euler


@pytest.mark.parametrize("opt", [None, ("-O2", "-DHICGEN_NO_CPU_CLONES"), ("-O2", "-DHICGEN_SCALAR_TRIG"), ("-O0",)],
                         ids=["default", "generic", "scalar_trig", "O0"])
def test_the_librarys_builds_pass_the_selftest_bit_for_bit(shipped, opt):
    robot, ctrl = shipped
    c = ctrl if opt is None else Controller(ctrl.gen_dir, opt=opt)
    assert c.law_selftest() == (0, 0.0)
    assert c.runtime().status == 0


def test_the_selftest_data_is_the_graphs_own_and_covers_every_function(shipped):
    """The expected outputs embedded in the runtime are the .casadi graph's on the embedded inputs."""
    robot, ctrl = shipped
    src = (ctrl.gen_dir / f"{ctrl.manifest['prefix']}.c").read_text()
    graph = Controller(ctrl.gen_dir, backend="casadi")
    for name, spec in ctrl.manifest["functions"].items():
        ins = [float.fromhex(x) for x in re.search(rf"selftest_in_{name}_\[\d+\] = {{ ([^}}]*) }}", src).group(1).split(", ")]
        outs = [float.fromhex(x) for x in re.search(rf"selftest_out_{name}_\[\d+\] = {{ ([^}}]*) }}", src).group(1).split(", ")]
        kw, at = {}, 0
        for i in spec["inputs"]:
            n = i["rows"] * i["cols"]
            kw[i["name"]], at = np.array(ins[at:at + n]), at + n
        assert at == len(ins)
        got = graph.law.call(name, **kw)
        flat = np.concatenate([np.asarray(got[o["name"]], dtype=float).ravel(order="F") for o in spec["outputs"]])
        assert flat.tobytes() == np.array(outs).tobytes(), name
        assert np.all(np.isfinite(outs)) and np.ptp(outs) > 0


@pytest.mark.skipif(not cpu_has_v3(), reason="an FMA build needs a CPU with FMA to run")
def test_an_fma_build_is_within_the_tolerance_and_reported_as_not_exact(shipped):
    """-ffp-contract=fast with FMA: the same law to ~1e-15, not its bits; init accepts it."""
    robot, ctrl = shipped
    c = Controller(ctrl.gen_dir, opt=("-O2", "-march=x86-64-v3", "-ffp-contract=fast"))
    code, err = c.law_selftest()
    assert code == 1 and 0.0 < err < 1e-13, (code, err)
    assert c.runtime().status == 0


@pytest.mark.parametrize("edit", ["digit", "infinite"])
def test_a_law_of_another_generation_is_refused_at_init(shipped, tmp_path, monkeypatch, edit):
    """One constant of hic_tau's body changed (a link parameter off in its 4th digit, or made infinite: the
    outputs non-finite): the provenance check of the Python loader would refuse the folder; a C program
    linking such a law object would not. The runtime's own check does: init returns LAW_SELFTEST |
    NOT_INITIALIZED, a step then gives zero torque, and the loader says why."""
    robot, ctrl = shipped
    P = ctrl.manifest["prefix"]
    gen = tmp_path / "gen"
    shutil.copytree(ctrl.gen_dir, gen)
    law = gen / f"{P}_law.c"
    src = law.read_text()
    core = src.index("HICGEN_INLINE int casadi_f", src.index("#define HICGEN_CPU_CLONES"))
    # the first literal of the body that is a model constant (wrap's 1 / 2 pi is not: a small change of it
    # leaves the wrapped angles of the test's inputs as they are)
    m = next(m for m in re.compile(r"(?<![\w.])0\.(\d{4,})\b").finditer(src, src.index("{", core))
             if float(m.group(0)) != 1.0 / euler.TWO_PI)
    digits = m.group(1)
    if edit == "digit":
        law.write_text(src[:m.start(1)] + digits[:3] + str((int(digits[3]) + 5) % 10) + digits[4:] + src[m.end(1):])
    else:
        law.write_text(src[:m.start()] + "(1e308*1e308)" + src[m.end():])
    monkeypatch.setattr(Controller, "_check_files", lambda self: None)
    bad = Controller(gen, check_sources=False)
    code, err = bad.law_selftest()
    assert code == 2 and err > runtime_spec.SELFTEST_TOL, (code, err)
    if edit == "infinite":
        assert err == np.inf
    with pytest.raises(ProvenanceError, match="self-test"):
        bad.runtime()
    buf = (ct.c_char * ctrl.manifest["controller_size"])()
    params = bad._structs[0]()
    ct.memmove(ct.byref(params), ct.byref(ctrl.runtime()._p), ct.sizeof(params))
    status = bad._runtime_functions["init"](buf, ct.byref(params), None)
    bits = bad.status_bits
    assert status == (1 << bits["LAW_SELFTEST"]) | (1 << bits["NOT_INITIALIZED"])
    q, w, tau = np.full(robot.n, 0.3), np.zeros(6), np.full(robot.n, 7.0)
    ref = bad._structs[1]()
    dp = ct.POINTER(ct.c_double)
    st = bad._runtime_functions["step_hic"](buf, q.ctypes.data_as(dp), w.ctypes.data_as(dp), ct.byref(ref),
                                            tau.ctypes.data_as(dp))
    assert st & (1 << bits["NOT_INITIALIZED"]) and np.all(tau == 0.0)


def test_selftest_cases_are_reproducible(robot, primitives_dir):
    """The same inputs give the same embedded data (generated files are byte-identical)."""
    from hicgen.symbolic.derivation import Derivation

    named = Derivation(robot, primitives_dir, prefix=f"{robot.cfg.name}_").functions()
    assert selftest_cases(named) == selftest_cases(named)


def _rounding():
    """(fegetround, fesetround, FE_TOWARDZERO) of the C library (x86-64 glibc), or None."""
    import ctypes.util
    import platform

    if platform.machine() != "x86_64" or platform.libc_ver()[0] != "glibc":
        return None
    libm = ct.CDLL(ctypes.util.find_library("m"))
    libm.fegetround.restype = ct.c_int
    libm.fesetround.argtypes = [ct.c_int]
    return libm.fegetround, libm.fesetround, 0xC00


@pytest.mark.parametrize("opt", [None, ("-O2", "-DHICGEN_FENV_FPU")], ids=["mxcsr", "fenv"])
def test_steps_and_selftest_round_to_nearest_whatever_the_callers_mode(shipped, opt):
    """The law's exact roundings (the 1.5 * 2^52 shift of its sin and cos) assume round to nearest. A caller's
    thread that rounds toward zero gets other bits from the bare law functions; the runtime's steps and the
    self-test set round to nearest for their duration (MXCSR on x86, fenv elsewhere) and give the same bits."""
    fe = _rounding()
    if fe is None:
        pytest.skip("needs glibc's fesetround on x86-64")
    get, set_, toward_zero = fe
    robot, ctrl = shipped
    c = ctrl if opt is None else Controller(ctrl.gen_dir, opt=opt)
    nearest = get()
    q0 = 0.5 * (np.asarray(robot.q_lower) + np.asarray(robot.q_upper)) + 0.2
    x_des = np.asarray(c.law.call("forward_kinematics", q=q0)["x"], dtype=float).ravel()
    qs = [q0 + 0.01 * np.sin(0.05 * k + np.arange(robot.n)) for k in range(40)]
    w = np.zeros(6)

    def run(mode):
        rt = c.runtime()
        out = []
        for q in qs:
            set_(mode)
            try:
                tau, st = rt.step_hic(q, w, x_des, F_des=[0.0, 0.0, -5.0], s=[0.0, 0.0, 1.0])
            finally:
                set_(nearest)
            out.append(tau)
        return np.array(out)

    a, b = run(nearest), run(toward_zero)
    assert a.tobytes() == b.tobytes()
    set_(toward_zero)
    try:
        code = c.law_selftest()
        bare = c.law.call("hic_tau", **_hic_inputs(c, q0, x_des))
    finally:
        set_(nearest)
    assert code == (0, 0.0)
    ref = c.law.call("hic_tau", **_hic_inputs(c, q0, x_des))
    assert np.asarray(bare["tau"]).tobytes() != np.asarray(ref["tau"]).tobytes()  # the mode matters to the law


def _hic_inputs(c, q0, x_des):
    rng = np.random.default_rng(3)
    spec = c.manifest["functions"]["hic_tau"]
    kw = {i["name"]: rng.normal(0.0, 0.5, i["rows"] * i["cols"]) for i in spec["inputs"]}
    kw.update(q=q0 + 0.3, pivot_bound=np.array([1e-6]), mu_fallback=np.array([1e-3]), cos_min=np.array([0.05]))
    return kw


def test_a_clang_build_passes_the_selftest_bit_for_bit(shipped):
    """docs/runtime.md's claim for clang: its build of the same sources is exact too."""
    if shutil.which("clang") is None:
        pytest.skip("clang is not installed (CI installs it)")
    from hicgen.codegen.build import build_library

    robot, ctrl = shipped
    P = ctrl.manifest["prefix"]
    so = build_library(ctrl.gen_dir, f"hicgen_{P}", cc="clang", log=lambda m: None)
    f = getattr(ct.CDLL(str(so)), f"{P}_law_selftest")
    f.restype = ct.c_uint32
    err = ct.c_double(-1.0)
    assert f(ct.byref(err)) == 0 and err.value == 0.0
