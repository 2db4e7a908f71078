"""Plots of a task run (PNG): normal force, x/y/attitude errors, joint torques, object vs table edge."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hicgen.sim import twin  # noqa: E402


def _phases(ax, phases):
    for p in phases:
        if not p["name"].startswith("calibration ") or p["name"] == "calibration 0":
            ax.axvline(p["t_start"], color="0.85", lw=0.8, zorder=0)


def _label_phases(ax, phases):
    for p in phases:
        if not p["name"].startswith("calibration") or p["name"] == "calibration 0":
            ax.text(p["t_start"], 1.01, p["name"].replace(" 0", ""), transform=ax.get_xaxis_transform(),
                    rotation=45, fontsize=7, va="bottom")


def write_plots(task, out: Path) -> list[str]:
    sim, tp = task.sim, task.tp
    a, phases = sim.arrays(), sim.phases
    t = a["t"]
    hic = np.isfinite(a["x_des"][:, 0])
    t0 = t[hic][0] - 0.5 if hic.any() else 0.0
    files = []

    fig, ax = plt.subplots(figsize=(10, 4.5))
    m = t >= t0
    ax.plot(t[m], a["F_contact"][m], label="true contact normal force (MuJoCo)", lw=1.2)
    ax.plot(t[m], -a["ws_F"][m, 2], label="measured, compensated, filtered (controller's $-F_z$)", lw=0.8, alpha=0.8)
    ax.plot(t[m], -a["F_des"][m, 2], "--", label="reference $-F_{z,des}$", lw=1.0)
    ax.axhline(tp.damage_factor * tp.F_des, color="r", ls=":", label=f"damage limit {tp.damage_factor}·|F_des|")
    _phases(ax, phases)
    _label_phases(ax, [p for p in phases if p["t_start"] >= t0])
    ax.set(xlabel="t (s)", ylabel="N", xlim=(t0, t[-1]))
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    files.append(_save(fig, out / "force.png"))

    fig, axs = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    e = a["x_des"] - a["x"]
    e[:, 3:] = np.arctan2(np.sin(e[:, 3:]), np.cos(e[:, 3:]))
    K, c = sim.runtime.params["K"], sim.runtime.params["c"]
    for i, name in enumerate("xy"):
        axs[0].plot(t[hic], 1000 * e[hic, i], label=f"$e_{name}$")
        axs[0].plot(t[hic], 1000 * c[i] * a["ws_F"][hic, i] / K[i], ":", label=f"designed yield $c F_{name}/K_{name}$")
    axs[0].set(ylabel="mm")
    axs[0].legend(fontsize=8)
    for i, name in enumerate(["psi", "theta", "phi"]):
        axs[1].plot(t[hic], e[hic, 3 + i], label=f"$e_\\{name}$")
    axs[1].axhline(0.02, color="r", ls=":")
    axs[1].axhline(-0.02, color="r", ls=":", label="gate ±0.02 rad")
    axs[1].set(xlabel="t (s)", ylabel="rad")
    axs[1].legend(fontsize=8)
    for ax in axs:
        _phases(ax, phases)
        ax.set_xlim(t0, t[-1])
    _label_phases(axs[0], [p for p in phases if p["t_start"] >= t[hic][0]] if hic.any() else [])
    fig.tight_layout()
    files.append(_save(fig, out / "pose_errors.png"))

    fig, axs = plt.subplots(len(sim.cfg.torque_limits), 1, figsize=(10, 10), sharex=True)
    for i, (ax, lim) in enumerate(zip(axs, sim.cfg.torque_limits)):
        ax.plot(t, a["tau"][:, i], lw=0.8)
        ax.axhline(lim, color="r", ls=":")
        ax.axhline(-lim, color="r", ls=":")
        ax.set_ylabel(f"$\\tau_{i + 1}$ (Nm)", fontsize=8)
        ax.set_ylim(-1.1 * max(lim * 0.1, np.abs(a["tau"][:, i]).max()), 1.1 * max(lim * 0.1, np.abs(a["tau"][:, i]).max()))
        _phases(ax, phases)
    axs[0].set_title("controller torques τ_FRI (limits dotted, off scale when far)", fontsize=9)
    axs[-1].set_xlabel("t (s)")
    fig.tight_layout()
    files.append(_save(fig, out / "torques.png"))

    fig, ax = plt.subplots(figsize=(10, 4))
    half = sim.p.scene.object_size[0] / 2
    ax.plot(t, a["object"][:, 0] + half, label="object far edge $x_{ws}$")
    ax.plot(t, a["x"][:, 0], label="hand (E) $x_{ws}$")
    edge = twin.table_edge_x_ws(sim.p.scene)
    ax.axhline(edge, color="k", ls="--", label="table edge")
    ax.axhline(edge + tp.overhang, color="g", ls=":", label=f"target overhang {tp.overhang * 100:.0f} cm")
    _phases(ax, phases)
    ax.set(xlabel="t (s)", ylabel="m", xlim=(t0, t[-1]))
    ax.legend(fontsize=8)
    fig.tight_layout()
    files.append(_save(fig, out / "object.png"))
    return files


def _save(fig, path: Path) -> str:
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path.name
