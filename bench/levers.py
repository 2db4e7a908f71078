"""Issue 11's levers, one at a time on top of each other, each measured: SX operations, x86 instructions
(callgrind), ns per call and the deviation from the reference.

The law is rebuilt from hicgen.symbolic with each lever switched off by putting back what it replaced
(the old forms are here, nowhere else): 0 = today's inputs and the in-graph damping as first written
(the exact LDL^T for the pivot, then that of Lambda_S^-1 + mu I) with the forms of 4ba75ee (Pinocchio primitives, wrap by atan2(sin, cos), libm fmax/fmin,
y * (1/d) that casadi turns into y / d, joints eliminated base first); then the chain primitives (one shared forward pass), the floor wrap, selects for max/min,
reciprocal products, the tip-first elimination with the exact zero of J_S's tip column, one LDL^T with
its short pivots raised, J_S B^-1 gamma_0 without a solve for the posture task, sin, cos and atan2 written
out in SX instead of libm calls, and the joint inputs' sin and cos computed first, vectorized. Each variant's
hic_tau is generated with casadi, post-processed like the law (hicgen.codegen.cfix) and compiled -O2.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from hicgen.codegen.build import BASE_FLAGS, WARNINGS
from hicgen.codegen import dense, vtrig
from hicgen.codegen.cfix import guard_arithmetic, internalize_helpers, mark_unused_parameters
from hicgen.exporter import chain
from hicgen.symbolic import derivation, euler, hic_law, linalg, null_space
from hicgen.symbolic.derivation import Derivation
from hicgen.symbolic.primitives import Primitives


# ---------------------------------------------------------------- the replaced forms
def _old_wrap(a):
    return ca.atan2(ca.sin(a), ca.cos(a))


def _old_min_of(values):
    out = values[0]
    for v in values[1:]:
        out = ca.fmin(out, v)
    return out


def _old_of_R(cls, R, cos_min):
    Phi, cos_theta = euler.zyx_from_R(R)
    den = ca.fmax(cos_theta, 1e-300)
    return Phi, cos_theta, cls(Phi, cos_theta, cos_min, (R[1, 0] / den, R[0, 0] / den, -R[2, 0]))


def _generic_jacobian(self, name):
    i, _, _ = self._frame(name)
    p_F, _ = self.pose(name)
    J = ca.SX.zeros(6, self.n)
    for j in range(1, i + 1):
        z = chain.matvec(self.oR[j], ca.SX(self.joints[j].axis))
        if self.joints[j].kind == "R":
            J[0:3, j - 1] = chain.cross(z, p_F - self.op[j])
            J[3:6, j - 1] = z
        else:
            J[0:3, j - 1] = z
    return J


def _two_factorizations(b_J_S, B_factor, pivot_bound=None, pivot_value=None):
    """The damping before the raised LDL^T: the exact Lambda_S^-1 factored for its smallest pivot, then
    Lambda_S^-1 + mu_fallback I factored again when that pivot is short (both always evaluated)."""
    L_B, d_B = B_factor
    Y = linalg.ldl_forward(L_B, hic_law.tip_first(b_J_S.T))
    W = linalg.scale_rows(Y, d_B)
    G = linalg.symmetric_product(Y, W)
    _, d_exact = linalg.ldl(G)
    if pivot_bound is None:
        return Y, W, linalg.ldl(G), d_exact
    mu = ca.if_else(derivation.min_of(d_exact) >= pivot_bound, 0.0, pivot_value)
    return Y, W, linalg.ldl(G + mu * ca.SX.eye(6)), d_exact


def _posture_by_substitution(B, q, qd, null_q, null_K, null_D):
    gamma_0, cos_null, _ = _posture_shortcut(B, q, qd, null_q, null_K, null_D)
    return gamma_0, cos_null, None  # J_S B^-1 gamma_0 by the forward substitution of gamma_0


_posture_shortcut = null_space.gamma_0_posture

LEVERS = ["chain primitives (one forward pass for C qd and the drifts)", "wrap by floor (was atan2(sin, cos))",
          "selects for max/min (were libm fmax/fmin calls)", "reciprocal products (were y / d divisions)",
          "tip-first LDL^T of B + exact zero J_S tip column",
          "one LDL^T of Lambda_S^-1 with short pivots raised (was: exact LDL^T, then that of Lambda_S^-1 + mu I)",
          "posture task: J_S B^-1 gamma_0 = J_S qdd_null (was: a forward substitution of gamma_0 = B qdd_null)",
          "sin, cos, atan2 written out in SX (were libm sincos/atan2 calls)",
          "the joint inputs' sin and cos first, and the atan2 together, 4 lanes at a time; the body written from the SX "
          "instructions, pointers read once, depth-first (hicgen/codegen/vtrig.py, emit.py; were scalar SX in casadi's C)",
          "the dense end (LDL^T of B, Y, W, the Gram product, the raised LDL^T, solve, tau) as a kernel after the law's "
          "front, its inputs through copysign(x, x) (hicgen/codegen/dense.py; was scalar)"]
INLINE_TRIG = len(LEVERS) - 2  # the lever number of hicgen/symbolic/elementary.py (Derivation's inline_trig)
VTRIG = len(LEVERS) - 1  # the lever of hicgen/codegen/vtrig.py: the same graph, its C wrapped
DENSE = len(LEVERS)  # the lever of hicgen/codegen/dense.py: the graph with hic_law.opaque, its C front + kernel


@contextlib.contextmanager
def _levers(k: int):
    """The law with the first k levers on."""
    saved = [(euler, "wrap"), (hic_law, "wrap"), (null_space, "wrap"), (derivation, "min_of"),
             (euler, "branchless_max"), (euler.RateMap, "of_R"), (linalg, "reciprocal"), (euler, "reciprocal"),
             (hic_law, "tip_first"), (hic_law, "lambda_S_factor"), (null_space, "gamma_0_posture"), (hic_law, "opaque")]
    old = [(m, a, m.__dict__[a]) for m, a in saved]
    try:
        if k < DENSE:  # the barrier is the dense kernel's: before it, the law's dense end as casadi simplifies it
            hic_law.opaque = lambda x: x
        if k < 2:
            euler.wrap = hic_law.wrap = null_space.wrap = _old_wrap
        if k < 3:
            derivation.min_of = _old_min_of
            euler.branchless_max = ca.fmax
            euler.RateMap.of_R = classmethod(_old_of_R)
        if k < 4:
            linalg.reciprocal = euler.reciprocal = lambda x: 1 / x
        if k < 5:
            hic_law.tip_first = lambda x: x
        if k < 6:
            hic_law.lambda_S_factor = _two_factorizations
        if k < 7:
            null_space.gamma_0_posture = _posture_by_substitution
        yield
    finally:
        for m, a, v in old:
            setattr(m, a, v)


def _chain_dir(robot, primitives_dir: Path, tmp: Path, generic_J: bool) -> Path:
    """The primitives folder, its chain_J_* without the on-axis zero when generic_J."""
    if not generic_J:
        return primitives_dir
    out = tmp / "prims_generic_J"
    shutil.copytree(primitives_dir, out)
    urdf = tmp / "robot.urdf"
    urdf.write_text(robot.urdf_text)  # the imported URDF the exporter reads (hicgen.exporter.export_primitives)
    keep = chain.Chain.jacobian
    chain.Chain.jacobian = _generic_jacobian
    try:
        for f in chain.chain_functions(urdf, robot.cfg.exported_frames()):
            if f.name().startswith(chain.PREFIX + "J_"):
                f.save(str(out / f"{f.name()}.casadi"))
    finally:
        chain.Chain.jacobian = keep
    return out


def _ops(f: ca.Function) -> int:
    skip = (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST)
    return sum(1 for k in range(f.n_instructions()) if f.instruction_id(k) not in skip)


def variants(robot, primitives_dir: Path, tmp: Path) -> tuple[list[tuple[str, ca.Function]], dict]:
    """(label, hic_tau) for 0..len(LEVERS) levers on, named lever<k>_hic_tau, and the vtrig.wrap cores of
    the last (its graph is the one before; its C computes the joint sincos first, like the generated law)."""
    out, cores = [], {}
    generic = _chain_dir(robot, Path(primitives_dir), tmp, generic_J=True)
    for k in range(len(LEVERS) + 1):
        with _levers(k if k == DENSE else min(k, VTRIG - 1)):
            d = Derivation(robot, generic if k < 5 else primitives_dir, prefix=f"lever{k}_", inline_trig=k >= INLINE_TRIG)
            d.prims = Primitives(generic if k < 5 else primitives_dir, source="chain" if k >= 1 else "pinocchio")
            f = d.hic_tau()
            out.append(("4ba75ee's forms (today's inputs, the two-factorization damping)" if k == 0 else f"+ {LEVERS[k - 1]}", f))
            if k == VTRIG:
                core, hoisted = d.core("hic_tau")
                cores[f.name()] = vtrig.core_spec(f, core, hoisted)
            elif k == DENSE:
                front, hoisted = d.hic_front()
                tail = dense.tail(f, front, robot.n, 6, robot.cfg.null_space.task == "elbow")
                cores[f.name()] = vtrig.core_spec(f, front, hoisted, tail, scalar=d.core("hic_tau"))
    with _without_fallback(), _levers(VTRIG - 1):  # compiled as casadi writes it: no barrier
        out.append((WITHOUT_FALLBACK, Derivation(robot, primitives_dir, prefix="nofallback_").hic_tau()))
    return out, cores


WITHOUT_FALLBACK = "(for comparison) today's law without the damping: no pivot raised, whatever its value"


@contextlib.contextmanager
def _without_fallback():
    """The inner loop's LDL^T without the pivot selects: equal to the law where every pivot is at or above
    pivot_bound (every bench state); what the damping costs. Not a law to ship."""
    keep = hic_law.lambda_S_factor
    hic_law.lambda_S_factor = lambda J, Bf, bound=None, value=None: keep(J, Bf)
    try:
        yield
    finally:
        hic_law.lambda_S_factor = keep


def measure(robot, primitives_dir: Path, ref, states: list[dict], keys, time_fn: Path, build: Path,
            batches: int = 200, calls: int = 64) -> list[dict]:
    build.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        vs, cores = variants(robot, primitives_dir, tmp)
        cg = ca.CodeGenerator("levers.c", {"casadi_int": "long long int", "with_header": True})
        for _, f in vs:
            cg.add(f)
        for spec in cores.values():
            cg.add(spec["function"])
            if spec.get("scalar") is not None:
                cg.add(spec["scalar"])
        cg.generate(str(build) + "/")
        src = build / "levers.c"
        wrapped, _ = vtrig.wrap(src.read_text(), (build / "levers.h").read_text(), cores)
        src.write_text(guard_arithmetic(internalize_helpers(mark_unused_parameters(wrapped))))
        so = build / "liblevers.so"
        # every row one body, the one the default build dispatches on this machine kind: AVX2 (no FMA), no
        # CPU clones (the dense lever's kernel runs where the body is compiled for AVX: vtrig._dense_wrapper)
        subprocess.run(["gcc", *WARNINGS, *BASE_FLAGS, "-O2", "-mavx2", "-DHICGEN_NO_CPU_CLONES", "-shared", "-o", str(so),
                        str(src), "-lm"], check=True)
        inputs = tmp / "states.f64"
        np.concatenate([np.concatenate([np.ravel(kw[k]).astype(float) for k in keys]) for kw in states]).tofile(inputs)
        K = str(len(states))
        groups = []
        for _, f in vs:
            groups += [f.name(), str(so), f.name(), str(inputs), K]
        js = tmp / "t.json"
        subprocess.run([str(time_fn), str(js), str(batches), str(calls), *groups], check=True)
        times = json.loads(js.read_text())
        irs = {}
        if shutil.which("valgrind"):
            for _, f in vs:
                tot = []
                for n in (500, 3000):
                    out = tmp / f"cg.{n}"
                    subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", str(time_fn), str(tmp / "x.json"),
                                    "1", str(n), f.name(), str(so), f.name(), str(inputs), K], check=True, capture_output=True)
                    tot.append(next(int(line.split()[1]) for line in out.read_text().splitlines()
                                    if line.startswith(("totals:", "summary:"))))
                irs[f.name()] = (tot[1] - tot[0]) / (2 * (3000 - 500))  # warm-up + timed batch: 2 n calls
    refs = [ref.hic_tau(**kw) for kw in states]
    conds = np.array([np.linalg.cond(r["Lambda_S"]) for r in refs])
    rows = []
    for label, f in vs:
        dev = []
        for kw, r in zip(states, refs):
            tau = np.array(f(*[kw[k] for k in keys])[0]).ravel()
            dev.append(np.linalg.norm(tau - r["tau"]) / np.linalg.norm(r["tau"]))
        dev = np.array(dev)
        rows.append(dict(lever=label, sx_ops=_ops(f), sx_instructions=f.n_instructions(),
                         callgrind_instructions=irs.get(f.name()),
                         median_ns=float(np.median(times[f.name()]["ns_per_call"])),
                         max_rel_dev_cond_le_1e6=float(dev[conds <= 1e6].max()) if (conds <= 1e6).any() else None,
                         max_rel_dev=float(dev.max())))
    return rows
