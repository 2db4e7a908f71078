"""`hicgen inspect`: each block of the derivation, its inputs, shape, sparsity and SX instruction
count (before and after cse), and a Markdown report checking it against the numeric reference."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np

from hicgen.config import RobotConfig
from hicgen.model import load_model
from hicgen.reference import ReferenceLaw
from hicgen.symbolic.derivation import Derivation

# Block -> (the seed's equation, LaTeX)
EQUATIONS = {
    "Phi": r"{}^{ws}R_E = R_z(\psi) R_y(\theta) R_x(\phi),\ \Phi = (\psi, \theta, \phi)",
    "T": r"{}^{ws}\omega = T(\Phi)\dot\Phi,\ \det T = -\cos\theta",
    "J_A": r"J_{A,E} = \mathrm{blkdiag}(I, T^{-1})\, {}^{ws}J_E",
    "Jdot_A_qdot": r"\dot J_{A,E}\dot q = \mathrm{blkdiag}(0, -T^{-1}\dot T T^{-1}) J_E \dot q + \mathrm{blkdiag}(I, T^{-1}) \dot J_E \dot q",
    "Lambda_A": r"\Lambda_A = (J_{A,E} B^{-1} J_S^T)^{-1}",
    "null_projector": r"I - J_S^T \bar J_S^T,\ \bar J_S = B^{-1} J_S^T \Lambda_S,\ \Lambda_S = (J_S B^{-1} J_S^T)^{-1}",
    "gamma_0": r"\gamma_0 = J_{im}^T (K_p (x_{im,des} - x_{im}) - K_d \dot x_{im})",
    "a_cmd": r"a_x = \ddot x_d + B_x(\dot x_d - \dot x) + K_x(x_d - x) - F_x,\ a_z = -B_f \dot z + K_f (F_{z,des} - F_z)",
    "tau": r"\tau = C\dot q + G + J_S^T(\Lambda_A a_{cmd} - \Lambda_A \dot J_{A,E}\dot q + w_S) + (I - J_S^T \bar J_S^T)\gamma_0",
}
SAMPLE_Q = np.array([0.0, -0.717, 0.0, 1.597, 0.0, -0.827, 0.0])  # E 5 cm above the table centre, tool down


def sample_inputs(n: int, seed: int = 0) -> dict:
    """A state near the task pose (tool down above the table) with random rates, wrench and references."""
    rng = np.random.default_rng(seed)
    return dict(
        q=SAMPLE_Q[:n] + rng.normal(0, 0.05, n), qd=rng.normal(0, 0.3, n), w_S=rng.normal(0, 5, 6),
        x_des=np.r_[0.02, -0.01, 0.03, 0.1, -0.05, 0.05], xd_des=rng.normal(0, 0.1, 6), xdd_des=rng.normal(0, 0.1, 6),
        F_des=np.r_[0.0, 0.0, -5.0], s=np.r_[0.0, 0.0, 1.0], K=np.full(6, 1200.0), D=np.full(6, 50.0), c=np.ones(3),
        K_f=np.full(3, 3.0), B_f=np.full(3, 45.0), null_gains=np.r_[0.001, 3.0, 10.0, 0.5, np.pi], mu=0.0, cos_min=0.05,
    )


def block_table(cfg: RobotConfig, primitives_dir: Path) -> list[dict]:
    inputs, _, blocks = Derivation(cfg, primitives_dir).hic_graph()
    syms = list(inputs.values())
    rows = []
    for name, expr in blocks.items():
        used = {s.name() for s in ca.symvar(expr)}
        ins = [k for k, v in inputs.items() if any(v[j].name() in used for j in range(v.numel()))]
        raw = ca.Function(name, syms, [expr], {"cse": False})
        cse = ca.Function(name, syms, [expr], {"cse": True})
        sp = expr.sparsity()
        rows.append(dict(block=name, inputs=ins, shape=f"{sp.size1()}x{sp.size2()}", nnz=sp.nnz(),
                         n_before=raw.n_instructions(), n_after=cse.n_instructions(), function=cse))
    return rows


def report(cfg: RobotConfig, primitives_dir: Path, out: Path | None = None) -> str:
    """Markdown: a table of the blocks, then each block's equation next to its check against the reference."""
    rows = block_table(cfg, primitives_dir)
    n = load_model(cfg).nv
    kw = sample_inputs(n)
    ref = ReferenceLaw(cfg).hic_tau(**kw)
    args = list(kw.values())
    lines = [f"# hicgen derivation report: {cfg.name}", "",
             f"Sample state: q = {np.array2string(kw['q'], precision=3)}, s = {kw['s']}, F_des = {kw['F_des']}.",
             "Numeric check: the block evaluated from the SX graph vs `hicgen.reference` (Pinocchio numeric + numpy).",
             "", "| block | inputs | shape | nnz | SX instr. before cse | after cse | max abs err vs reference |",
             "|---|---|---|---|---|---|---|"]
    details = []
    for r in rows:
        value = np.array(r["function"](*args))
        expected = np.asarray(ref[r["block"]], dtype=float).reshape(value.shape)
        err = float(np.max(np.abs(value - expected)))
        lines.append(f"| `{r['block']}` | {', '.join(r['inputs'])} | {r['shape']} | {r['nnz']} | {r['n_before']} | "
                     f"{r['n_after']} | {err:.1e} |")
        details += [f"## `{r['block']}`", "", f"$${EQUATIONS[r['block']]}$$", "",
                    f"Generated: `{np.array2string(value.ravel()[:6], precision=6)}`"
                    f"{' …' if value.size > 6 else ''}  ",
                    f"Reference: `{np.array2string(expected.ravel()[:6], precision=6)}`"
                    f"{' …' if value.size > 6 else ''}  ", f"max abs error {err:.2e}", ""]
    text = "\n".join(lines + [""] + details)
    if out is not None:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text)
    return text
