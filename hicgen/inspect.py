"""`hicgen inspect`: each block of the derivation, its inputs, shape, sparsity and SX instruction
count (before and after cse), and a Markdown report that states the implemented equation of every
block and checks it against the numeric reference over many states inside the robot's limits."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from hicgen.robot import Robot
from hicgen.symbolic.derivation import Derivation

# Block -> the equation as implemented (docs/law.md), LaTeX
EQUATIONS = {
    "B": r"B(q) = \mathrm{CRBA}(q) \text{ of the arm up to } S \text{ (the payload past the sensor is environment)}",
    "C_qdot": r"C(q,\dot q)\dot q = \mathrm{RNEA}(q, \dot q, 0) \text{ without gravity, arm up to } S",
    "Phi": r"{}^{ws}R_E = R_z(\psi) R_y(\theta) R_x(\phi),\ \Phi = (\psi, \theta, \phi),\ \cos\theta \ge 0",
    "T": r"{}^{ws}\omega = T(\Phi)\dot\Phi,\ \cos\theta \to \bar c = \max(\cos\theta, c_{min})",
    "J_A": r"J_A = A\,J_S,\ A = \mathrm{blkdiag}(I, T^{-1})\,\mathrm{blkdiag}({}^{ws}R_b, {}^{ws}R_b)\begin{bmatrix} I & -[r]_\times \\ 0 & I\end{bmatrix},\ r = p_E - p_S",
    "Jdot_A_qdot": r"\dot J_A\dot q = \mathrm{blkdiag}(0, -T^{-1}\dot T T^{-1})\,{}^{ws}J_E\dot q + \mathrm{blkdiag}(I, T^{-1})\,{}^{ws}(\dot J_E \dot q)",
    "a_cmd": r"a_{pos} = \ddot x_d + D(\dot x_d - \dot x) + K e - c\,{}^{ws}F,\ a_{F} = -B_f \dot x + K_f (F_{des} - {}^{ws}F),\ a = (1-s) a_{pos} + s\,a_F \text{ on } x,y,z",
    "gamma_0": r"\gamma_0 = B\,(K_{null}(q_{null} - q) - D_{null}\dot q) \text{ (posture) or } J_{im}^T (K_p e_{im} - K_d J_{im}\dot q) \text{ (elbow)}",
    "Lambda_A": r"\Lambda_A = \Lambda_S A^{-1},\ \Lambda_S^{-1} = J_S B^{-1} J_S^T + E,\ E = \mathrm{diag}(d - d_{raw}),\ d_j = \max(d_{raw,j}, \mu_{fallback}) \text{ if } d_{raw,j} < \text{pivot\_min}",
    "null_projector": r"I - J_S^T \bar J_S^T,\ \bar J_S = B^{-1} J_S^T \Lambda_S",
    "tau": r"\tau = C\dot q\,[+G] + J_S^T(\Lambda_A (a - \dot J_A \dot q) + w_S) + (I - J_S^T \bar J_S^T)\gamma_0",
}


def sample_states(robot: Robot, n: int = 40, seed: int = 0, margin: float = 0.1) -> list[dict]:
    """Law inputs at random states inside the joint limits (with margin), away from the Euler
    singularity (cos theta >= 0.2), with the config's gains and random rates, wrenches and references."""
    from hicgen.reference import ReferenceLaw

    rng = np.random.default_rng(seed)
    ref = ReferenceLaw(robot)
    p = robot.params
    null = {k: (p[k] if p[k].size > 1 else p[k][0]) for k in p if k.startswith("null_")}
    out, tries = [], 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        q = rng.uniform(robot.q_lower + margin, robot.q_upper - margin)
        x = ref.forward_kinematics(q)["x"]
        if np.cos(x[4]) < 0.2:
            continue
        out.append(dict(q=q, qd=rng.normal(0, 0.3, robot.n), w_S=rng.normal(0, 5, 6), x_des=x + rng.normal(0, 0.02, 6),
                        xd_des=rng.normal(0, 0.1, 6), xdd_des=rng.normal(0, 0.1, 6), F_des=np.r_[0.0, 0.0, -5.0],
                        s=np.r_[0.0, 0.0, 1.0], K=p["K"], D=p["D"], c=p["c"], K_f=p["K_f"], B_f=p["B_f"], **null,
                        pivot_bound=p["pivot_min"][0], mu_fallback=p["mu_fallback"][0], cos_min=p["cos_min"][0]))
    return out


def block_table(robot: Robot, primitives_dir: Path) -> list[dict]:
    d = Derivation(robot, primitives_dir)
    inputs, _, blocks = d.hic_graph()
    blocks = {"B": d.prims.M_arm(inputs["q"]), "C_qdot": d.prims.C_qdot_arm(inputs["q"], inputs["qd"]), **blocks}
    syms = list(inputs.values())
    rows = []
    for name, expr in blocks.items():
        used = {s.name() for s in ca.symvar(expr)}
        ins = [k for k, v in inputs.items() if any(v[j].name() in used for j in range(v.numel()))]
        raw = ca.Function(name, syms, [expr], {"cse": False})
        cse = ca.Function(name, syms, [expr], {"cse": True})
        sp = expr.sparsity()
        rows.append(dict(block=name, inputs=ins, shape=f"{sp.size1()}x{sp.size2()}", nnz=sp.nnz(),
                         n_before=raw.n_instructions(), n_after=cse.n_instructions(), function=cse,
                         input_names=list(inputs)))
    return rows


def _ref_value(ref, name, kw):
    out = ref.hic_tau(**kw)
    return {"C_qdot": out["C_qd"]}.get(name, out.get(name))


def report(robot: Robot, primitives_dir: Path, out: Path | None = None, n_states: int = 40) -> str:
    """Markdown: per block the implemented equation, SX counts, and the max relative error against
    hicgen.reference over n_states states; then the other generated functions, checked the same way."""
    from hicgen.reference import ReferenceLaw

    rows = block_table(robot, primitives_dir)
    ref = ReferenceLaw(robot)
    states = sample_states(robot, n_states)
    lines = [f"# hicgen derivation report: {robot.cfg.name}", "",
             f"{len(states)} states inside the joint limits (margin 0.1 rad, cos θ ≥ 0.2), the config's gains, "
             "random rates, wrenches and references; null-space task "
             f"'{robot.cfg.null_space.task}'. Error: max over states of ‖generated − reference‖ / max(1, ‖reference‖), "
             "the reference being hicgen.reference (Pinocchio numeric + numpy, literal inverses).", "",
             "| block | inputs | shape | nnz | SX before cse | after cse | max rel. error |", "|---|---|---|---|---|---|---|"]
    details = []
    for r in rows:
        worst = 0.0
        for kw in states:
            value = np.array(r["function"](*[kw[k] for k in r["input_names"]]))
            expected = np.asarray(_ref_value(ref, r["block"], kw), dtype=float).reshape(value.shape)
            worst = max(worst, float(np.linalg.norm(value - expected) / max(1.0, np.linalg.norm(expected))))
        r["error"] = worst
        lines.append(f"| `{r['block']}` | {', '.join(r['inputs'])} | {r['shape']} | {r['nnz']} | {r['n_before']} | "
                     f"{r['n_after']} | {worst:.1e} |")
        details += [f"## `{r['block']}`", "", f"$${EQUATIONS[r['block']]}$$", "",
                    f"SX instructions {r['n_before']} → {r['n_after']} after cse; max relative error {worst:.2e}", ""]
    text = "\n".join(lines + [""] + details + _other_functions(robot, primitives_dir, ref, states))
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text)
    return text


def _other_functions(robot, primitives_dir, ref, states) -> list[str]:
    d = Derivation(robot, primitives_dir)
    fs = {"approach_tau": d.approach_tau(), "ft_wrench": d.ft_wrench(), "ft_gravity": d.ft_gravity(),
          "forward_kinematics": d.forward_kinematics()}
    rng = np.random.default_rng(1)
    errs = {k: 0.0 for k in fs}
    for kw in states:
        q, qd, n = kw["q"], kw["qd"], robot.n
        a = dict(q=q, qd=qd, q_d=q + rng.normal(0, 0.05, n), qd_d=rng.normal(0, 0.1, n), qdd_d=rng.normal(0, 0.1, n),
                 K_p=robot.params["approach_K_p"], K_d=robot.params["approach_K_d"])
        errs["approach_tau"] = max(errs["approach_tau"], _rel(fs["approach_tau"](*a.values()), ref.approach_tau(**a)))
        w, th = rng.normal(0, 5, 6), rng.normal(0, 1, 10)
        errs["ft_wrench"] = max(errs["ft_wrench"], _rel(fs["ft_wrench"](q, w, th), ref.ft_wrench(q, w, th)))
        g = ref.ft_gravity(q)
        errs["ft_gravity"] = max(errs["ft_gravity"], _rel(fs["ft_gravity"](q)[1], g["s_g"]))
        errs["forward_kinematics"] = max(errs["forward_kinematics"],
                                         _rel(fs["forward_kinematics"](q)[0], ref.forward_kinematics(q)["x"]))
    eq = {"approach_tau": r"\tau = C\dot q\,[+G] + B(\ddot q_d + K_d(\dot q_d - \dot q) + K_p(q_d - q)) \text{ (whole robot)}",
          "ft_wrench": r"w_S = \mathrm{blkdiag}({}^bR_S, {}^bR_S)(H(s_g)\theta - w_{meas}),\ s_g = {}^SR_b\, g_b",
          "ft_gravity": r"s_g = {}^SR_b\, g_b \text{ (the regressor's input; the re-tare's frame)}",
          "forward_kinematics": r"x = [{}^{ws}R_b(p_E - p_{ws});\ \Phi({}^{ws}R_b\,{}^bR_E)]"}
    out = ["## The other generated functions", "", "| function | SX after cse | max rel. error |", "|---|---|---|"]
    out += [f"| `{k}` | {f.n_instructions()} | {errs[k]:.1e} |" for k, f in fs.items()]
    out += [""] + [f"- `{k}`: $${eq[k]}$$" for k in fs] + [""]
    return out


def _rel(a, b) -> float:
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    return float(np.linalg.norm(a - b) / max(1.0, np.linalg.norm(b)))
