"""Issue 11's levers, one at a time on top of each other, each measured: SX operations, x86 instructions
(callgrind), ns per call and the deviation from the reference.

The law is rebuilt from hicgen.symbolic with each lever switched off by putting back what it replaced
(the old forms are here, nowhere else): 0 = today's law (inputs and the in-graph damped fallback of
today) with the forms of 4ba75ee (Pinocchio primitives, wrap by atan2(sin, cos), libm fmax/fmin,
y * (1/d) that casadi turns into y / d, joints eliminated base first); then the chain primitives (one shared forward pass), the floor wrap, selects for max/min,
reciprocal products, the tip-first elimination with the exact zero of J_S's tip column. Each variant's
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
from hicgen.codegen.cfix import internalize_helpers, mark_unused_parameters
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


LEVERS = ["chain primitives (one forward pass for C qd and the drifts)", "wrap by floor (was atan2(sin, cos))",
          "selects for max/min (were libm fmax/fmin calls)", "reciprocal products (were y / d divisions)",
          "tip-first LDL^T of B + exact zero J_S tip column"]


@contextlib.contextmanager
def _levers(k: int):
    """The law with the first k levers on."""
    saved = [(euler, "wrap"), (hic_law, "wrap"), (null_space, "wrap"), (hic_law, "min_of"), (derivation, "min_of"),
             (euler, "branchless_max"),
             (euler.RateMap, "of_R"), (linalg, "reciprocal"), (euler, "reciprocal"), (hic_law, "tip_first")]
    old = [(m, a, m.__dict__[a]) for m, a in saved]
    try:
        if k < 2:
            euler.wrap = hic_law.wrap = null_space.wrap = _old_wrap
        if k < 3:
            hic_law.min_of = derivation.min_of = _old_min_of
            euler.branchless_max = ca.fmax
            euler.RateMap.of_R = classmethod(_old_of_R)
        if k < 4:
            linalg.reciprocal = euler.reciprocal = lambda x: 1 / x
        if k < 5:
            hic_law.tip_first = lambda x: x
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


def variants(robot, primitives_dir: Path, tmp: Path) -> list[tuple[str, ca.Function]]:
    """(label, hic_tau) for 0..len(LEVERS) levers on, named lever<k>_hic_tau."""
    out = []
    generic = _chain_dir(robot, Path(primitives_dir), tmp, generic_J=True)
    for k in range(len(LEVERS) + 1):
        with _levers(k):
            d = Derivation(robot, generic if k < 5 else primitives_dir, prefix=f"lever{k}_")
            d.prims = Primitives(generic if k < 5 else primitives_dir, source="chain" if k >= 1 else "pinocchio")
            out.append(("4ba75ee's forms (today's inputs and damping)" if k == 0 else f"+ {LEVERS[k - 1]}", d.hic_tau()))
    with _without_fallback():
        out.append((WITHOUT_FALLBACK, Derivation(robot, primitives_dir, prefix="nofallback_").hic_tau()))
    return out


WITHOUT_FALLBACK = "(for comparison) today's law without the damped fallback: one 6x6 LDL^T (mu = 0 always)"


@contextlib.contextmanager
def _without_fallback():
    """The inner loop with mu = 0 whatever the pivot: its LDL^T is the exact one the pivot test already
    factors (cse shares it), so the second 6x6 factorization of the in-graph fallback disappears. Equal to the
    law where the pivot is at or above pivot_bound (every bench state); not a law to ship."""
    keep = hic_law.inner_loop_tau
    hic_law.inner_loop_tau = lambda h, J, Bf, w, op, a, g0, mu: keep(h, J, Bf, w, op, a, g0, 0.0)
    try:
        yield
    finally:
        hic_law.inner_loop_tau = keep


def measure(robot, primitives_dir: Path, ref, states: list[dict], keys, time_fn: Path, build: Path,
            batches: int = 200, calls: int = 64) -> list[dict]:
    build.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        vs = variants(robot, primitives_dir, tmp)
        cg = ca.CodeGenerator("levers.c", {"casadi_int": "long long int"})
        for _, f in vs:
            cg.add(f)
        cg.generate(str(build) + "/")
        src = build / "levers.c"
        src.write_text(internalize_helpers(mark_unused_parameters(src.read_text())))
        so = build / "liblevers.so"
        subprocess.run(["gcc", *WARNINGS, *BASE_FLAGS, "-O2", "-shared", "-o", str(so), str(src), "-lm"], check=True)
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
