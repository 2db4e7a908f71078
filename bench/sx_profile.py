"""Where the SX instructions of hic_tau go, block by block (for `make bench`).

Rebuilds the hic_tau graph from hicgen.symbolic the way hicgen/symbolic/derivation.py does, but
stops after each block: F_k = Function(inputs, outputs of blocks 1..k) with cse, and the block's
cost is n_ops(F_k) - n_ops(F_{k-1}) (operations only: inputs, outputs and constants excluded), i.e.
what the block adds once everything before it is shared. The sum is the operation count of the
generated hic_tau (checked against the Derivation's own function).
"""

from __future__ import annotations

from collections import Counter

import casadi as ca

from hicgen.symbolic import elementary, hic_law, operational_space
from hicgen.symbolic.derivation import Derivation, _symbols, hic_inputs
from hicgen.symbolic.linalg import ldl_forward, ldl_raised, ldl_solve, min_of, scale_rows, symmetric_product
from hicgen.symbolic.primitives import Primitives

_OPS = {getattr(ca, k): k[3:].lower() for k in dir(ca) if k.startswith("OP_") and isinstance(getattr(ca, k), int)}
_NOT_OPS = {"input", "output", "const", "parameter"}


def op_mix(f: ca.Function) -> Counter:
    """{op name: count} of an SX Function's algorithm, without inputs, outputs and constants."""
    c = Counter(_OPS.get(f.instruction_id(k), str(f.instruction_id(k))) for k in range(f.n_instructions()))
    return Counter({k: v for k, v in c.items() if k not in _NOT_OPS})


def _lower(L, m):
    return ca.vertcat(*[L[r][c] for r in range(m) for c in range(r)])


def hic_blocks(robot, primitives_dir, source: str | None = None) -> dict:
    """source: the primitives the law is built from, "chain" (the default when exported) or "pinocchio"."""
    d = Derivation(robot, primitives_dir, cse=True)
    if source is not None:
        d.prims = Primitives(primitives_dir, source=source)
    p, fr, n = d.prims, robot.cfg.frames, d.n
    elbow = d.null_task == "elbow"
    i = _symbols(hic_inputs(d.null_task), n)
    q, qd = elementary.flush_tiny(i["q"]), elementary.flush_tiny(i["qd"])  # as the law: entries below 1e-60 taken as 0
    ins = list(i.values())
    L4, L5 = robot.cfg.null_space.frames() if elbow else (None, None)

    blocks: list[tuple[str, list]] = []
    b_p_E, b_R_E = p.pose(fr.end_effector, q)
    b_p_S, _ = p.pose(fr.sensor, q)
    poses = [b_p_E, b_R_E, b_p_S]
    if elbow:
        poses += [p.pose(L4, q)[0], p.pose(L5, q)[1]]
    blocks.append(("frame poses E, S" + (", L4, L5" if elbow else "") + " (forward kinematics)", poses))
    J_S = p.J(fr.sensor, q)
    blocks.append(("Jacobians J_S" + (", J_L4 (v rows), J_L5 (w rows)" if elbow else ""),
                   [J_S] + ([p.J(L4, q)[0:3, :], p.J(L5, q)[3:6, :]] if elbow else [])))
    blocks.append(("drift Jdot_E qd (classical acceleration)", [p.Jdot_qdot(fr.end_effector, q, qd)]))
    h = d._h(q, qd, arm=True)  # the HIC law inverts the arm up to S (docs/law.md)
    blocks.append(("C(q, qd) qd of the arm (RNEA)" + (" + G" if d.gravity_in_law else ""), [h]))
    B = p.M_arm(q)
    blocks.append(("B(q) of the arm (CRBA)", [B]))
    op = operational_space.operational_state(p, fr, d.ws_R_b, d.b_p_ws, q, qd, i["cos_min"])
    blocks.append(("operational state: Euler ZYX, T, x, xd, Jdot_A qd", [op.x, op.xd, op.T, op.Jdot_A_qdot]))
    ws_F = d.ws_R_b @ i["w_S"][0:3]
    a = hic_law.a_cmd(op.x, op.xd, ws_F, i["x_des"], i["xd_des"], i["xdd_des"], i["F_des"], i["s"], i["K"], i["D"],
                      i["c"], i["K_f"], i["B_f"])
    blocks.append(("outer loop a_cmd (HIC)", [a, ws_F]))
    gamma_0, cos_null, Binv_gamma_0 = d._gamma_0(i, q, qd, B, b_p_E)
    blocks.append((f"null space gamma_0 ({d.null_task})", [gamma_0, cos_null]))
    L_B, d_B = hic_law.joint_space_factor(B)
    blocks.append((f"LDL^T of B ({n}x{n})", [_lower(L_B, n), ca.vertcat(*d_B)]))
    Y = ldl_forward(L_B, hic_law.tip_first(J_S.T))
    blocks.append(("Y = L_B^-1 J_S^T (forward substitution, 6 columns)", [Y]))  # P J_S^T: tip joint first
    W = scale_rows(Y, d_B)
    G = symmetric_product(Y, W)
    blocks.append(("J_S B^-1 J_S^T = Y^T D_B^-1 Y (upper triangle)", [ca.vertcat(*[G[r, c] for r in range(6)
                                                                                   for c in range(r + 1)])]))
    L, dd, d_raw = ldl_raised(G, i["pivot_bound"], i["mu_fallback"])
    pivot_min = min_of(d_raw)
    blocks.append(("LDL^T of Lambda_S^-1 (6x6), short pivots raised, + pivot_min", [_lower(L, 6), ca.vertcat(*dd),
                                                                                     pivot_min]))
    JBinv_gamma_0 = (W.T @ ldl_forward(L_B, hic_law.tip_first(gamma_0)) if Binv_gamma_0 is None
                     else J_S @ Binv_gamma_0)
    rhs = op.A_inv_times(a - op.Jdot_A_qdot) - JBinv_gamma_0
    wrench = ldl_solve(L, dd, rhs)
    tau = h + gamma_0 + J_S.T @ (i["w_S"] + wrench)
    blocks.append(("rhs, 6x6 solve, tau = h + gamma_0 + J_S^T (w_S + wrench)", [tau]))

    rows, outs, prev, prev_mix, prev_raw = [], [], 0, Counter(), Counter()
    for name, exprs in blocks:
        outs += exprs
        raw = ca.Function("f", ins, outs, {"cse": True})
        f = elementary.lower(raw) if d.inline_trig else raw  # what the generated law compiles: sin, cos, atan2 written out
        mix, raw_mix = op_mix(f), op_mix(raw)
        total = sum(mix.values())
        delta, raw_delta = mix - prev_mix, raw_mix - prev_raw
        rows.append(dict(block=name, sx_ops=total - prev, transcendental=sum(raw_delta[k] for k in ("sin", "cos", "atan2", "sqrt")),
                         divisions=delta["div"]))
        prev, prev_mix, prev_raw = total, mix, raw_mix
    f_law = d.hic_tau()
    full = op_mix(f_law)
    rows.append(dict(block="(correction: intermediates exposed for this profile only)", sx_ops=sum(full.values()) - prev,
                     transcendental=0, divisions=0))
    return dict(source=p.source, blocks=rows, total_ops=sum(full.values()), generated_hic_tau_ops=sum(full.values()),
                n_instructions=f_law.n_instructions(), generated_hic_tau_op_mix=dict(full.most_common()),
                note="block = operations added once every earlier block is shared (cse); inputs, outputs, constants excluded; "
                     "transcendental = the sin, cos, atan2 and sqrt of the block's math (sin, cos and atan2 are written out "
                     "in SX arithmetic by hicgen/symbolic/elementary.py and counted in sx_ops)")
