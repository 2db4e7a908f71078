"""Multi-rate option, measured against the exact law (issue 11, lever 5; the exact law stays the default).

The slow part, refreshed every k steps: B(q) of the arm, its LDL^T, Y = L_B^-1 J_S^T, W = D_B^-1 Y, the
smallest pivot of the exact Lambda_S^-1 and the LDL^T of Lambda_S^-1 + mu I with the law's damping choice
(hicgen.symbolic.hic_law.lambda_S_factor: its short pivots raised to mu_fallback, docs/law.md "Damping").
The fast part, every step: everything else (kinematics, C qd, the outer loop, gamma_0 (posture: with the
slow part's B), the right-hand side, the 6x6 solve, tau) with the last factors. Built here from
hicgen.symbolic the way derivation.hic_graph assembles the law, generated with casadi and compiled like
the law; not part of the generated controller.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import casadi as ca
import numpy as np

from hicgen.codegen.build import BASE_FLAGS, WARNINGS
from hicgen.codegen.cfix import internalize_helpers, mark_unused_parameters
from hicgen.symbolic import elementary, hic_law, operational_space
from hicgen.symbolic.derivation import Derivation, _symbols, hic_inputs
from hicgen.symbolic.linalg import ldl_forward, ldl_solve

SLOW_INPUTS = ("q", "pivot_bound", "mu_fallback")


def _unpack(F, n):
    """Inverse of the packing in functions(): L_B (lower), d_B, B (n x n), W (n x 6), L (lower), d."""
    k = 0

    def take(m):
        nonlocal k
        out = F[k:k + m]
        k += m
        return out

    def lower(m):
        L = [[None] * m for _ in range(m)]
        for r in range(m):
            for c in range(r):
                L[r][c] = take(1)
        return L

    L_B = lower(n)
    d_B = [take(1) for _ in range(n)]
    B = ca.reshape(take(n * n), n, n)
    W = ca.reshape(take(6 * n), n, 6)
    L = lower(6)
    d = [take(1) for _ in range(6)]
    return L_B, d_B, B, W, L, d


def functions(robot, primitives_dir):
    """(exact hic_tau, slow factor(q, pivot_bound, mu_fallback), fast hic_tau_fast(inputs..., factors))."""
    d = Derivation(robot, primitives_dir)
    p, fr, n = d.prims, robot.cfg.frames, d.n
    i = _symbols(hic_inputs(d.null_task), n)
    q, qd = elementary.flush_tiny(i["q"]), elementary.flush_tiny(i["qd"])  # as the law (hicgen/symbolic/derivation.py)

    # slow: B and the Lambda_S factorization with the law's damping choice
    J_S = p.J(fr.sensor, q)
    B = p.M_arm(q)
    L_B, d_B = hic_law.joint_space_factor(B)
    _, W, (L, dd), _ = hic_law.lambda_S_factor(J_S, (L_B, d_B), i["pivot_bound"], i["mu_fallback"])
    packed = ca.vertcat(*[L_B[r][c] for r in range(n) for c in range(r)], *d_B, ca.vec(B), ca.vec(W),
                        *[L[r][c] for r in range(6) for c in range(r)], *dd)
    slow = elementary.lower(ca.Function("slow_factor", [i[k] for k in SLOW_INPUTS], [packed], list(SLOW_INPUTS),
                                        ["factors"], {"cse": True}))  # sin, cos, atan2 written out, as the law

    # fast: the rest, with the factors as an input
    F = ca.SX.sym("factors", packed.size1())
    L_Bf, _, Bf, Wf, Lf, ddf = _unpack(F, n)
    op = operational_space.operational_state(p, fr, d.ws_R_b, d.b_p_ws, q, qd, i["cos_min"])
    ws_F = d.ws_R_b @ i["w_S"][0:3]
    a = hic_law.a_cmd(op.x, op.xd, ws_F, i["x_des"], i["xd_des"], i["xdd_des"], i["F_des"], i["s"], i["K"], i["D"],
                      i["c"], i["K_f"], i["B_f"])
    b_p_E, _ = p.pose(fr.end_effector, q)
    gamma_0, _, Binv_gamma_0 = d._gamma_0(i, q, qd, Bf, b_p_E)
    JBinv_gamma_0 = (Wf.T @ ldl_forward(L_Bf, hic_law.tip_first(gamma_0)) if Binv_gamma_0 is None
                     else J_S @ Binv_gamma_0)
    rhs = op.A_inv_times(a - op.Jdot_A_qdot) - JBinv_gamma_0
    tau = d._h(q, qd, arm=True) + gamma_0 + J_S.T @ (i["w_S"] + ldl_solve(Lf, ddf, rhs))
    fast = elementary.lower(ca.Function("fast_hic_tau", [*i.values(), F], [tau], [*i, "factors"], ["tau"], {"cse": True}))
    ins, outs, _ = d.hic_graph()
    exact = elementary.lower(ca.Function("exact_hic_tau", list(ins.values()), [outs["tau"]], list(ins), ["tau"],
                                         {"cse": True}))
    return exact, slow, fast


def build(exact, slow, fast, out_dir: Path, opt=("-O2",)) -> Path:
    """The three functions as one C file, post-processed like the law (cfix), compiled to a .so."""
    out_dir.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator("multirate.c", {"casadi_int": "long long int"})
    for f in (exact, slow, fast):
        cg.add(f)
    cg.generate(str(out_dir) + "/")
    src = out_dir / "multirate.c"
    src.write_text(internalize_helpers(mark_unused_parameters(src.read_text())))
    so = out_dir / "libmultirate.so"
    subprocess.run(["gcc", *WARNINGS, *BASE_FLAGS, *opt, "-shared", "-o", str(so), str(src), "-lm"], check=True)
    return so


def deviation(exact, slow, fast, path_states: list[dict], keys, ks=(2, 5, 10, 20)) -> dict:
    """Max relative torque deviation ||tau_k - tau|| / ||tau|| along a 1 kHz path, factors k steps old at most."""
    taus = [np.array(exact(*[kw[key] for key in keys])).ravel() for kw in path_states]
    out = {}
    for k in ks:
        dev, factors = [], None
        for t, kw in enumerate(path_states):
            if t % k == 0:
                factors = slow(*[kw[key] for key in SLOW_INPUTS])
            tau_k = np.array(fast(*[kw[key] for key in keys], factors)).ravel()
            dev.append(np.linalg.norm(tau_k - taus[t]) / max(np.linalg.norm(taus[t]), 1e-300))
        out[str(k)] = dict(max_rel_dev=float(np.max(dev)), median_rel_dev=float(np.median(dev)))
    return out
