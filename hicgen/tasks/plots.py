"""Plots of a saved run (issue 12): force.png (true force on top of the measured one, the damage limit
and the force gate band, a zoom on the first touch), pose_errors.png (the gated quantities: deviation
from the designed compliance with its band, true attitude error with its band), torques.png (torques
against their limits), object.png (object vs table edge). Titles name the task, seed and rate."""

from __future__ import annotations

import textwrap

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hicgen.tasks.geometry import wrap, zyx  # noqa: E402
from hicgen.tasks.runlog import RunLog  # noqa: E402

TRUE, MEAS, REF, LIMIT, BAND = "#1f3b99", "#f28e2b", "#2ca02c", "#d62728", "#2ca02c"


def _spans(meta) -> list[tuple[str, float, float, list[str]]]:
    """Phase spans, the calibration poses merged into one."""
    out = []
    for r in meta["phases"]:
        name = "calibration" if "calibration" in r["tags"] else r["name"]
        if out and out[-1][0] == name == "calibration":
            out[-1] = (name, out[-1][1], r["t_end"], r["tags"])
        else:
            out.append((name, r["t_start"], r["t_end"], r["tags"]))
    return out


def _phases(ax, spans, t0, t1, label: bool) -> None:
    """Alternating shading per phase; labels above the axes on two staggered rows, skipped when the
    phase is too short to hold its name."""
    width = t1 - t0
    row = 0
    for i, (name, a, b, _) in enumerate(spans):
        if b <= t0 or a >= t1:
            continue
        a, b = max(a, t0), min(b, t1)
        if i % 2:
            ax.axvspan(a, b, color="0.93", zorder=0, lw=0)
        ax.axvline(a, color="0.75", lw=0.6, zorder=0)
        if label:
            if (b - a) / width < 0.012 * len(name) / 2:  # too short: its name would overlap the next
                continue
            ax.text((a + b) / 2, 1.01 + 0.055 * row, name, transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=7, clip_on=False)
            row = 1 - row


def _title(meta, what: str) -> str:
    task = meta["task"].replace("_", " ")
    return f"{what}: {task}, seed {meta['seed']}, control {meta['control_hz']:.0f} Hz"


def _mask(d, meta, tags) -> np.ndarray:
    idx = [i for i, r in enumerate(meta["phases"]) if set(r["tags"]) & set(tags)]
    return np.isin(d.phase, [meta["phases"][i]["index"] for i in idx])


def _surface_force(d, meta) -> tuple[np.ndarray, np.ndarray]:
    on_object = meta.get("surface", meta["params"].get("surface", "object")) == "object"
    return (d.F_hand_object, d.F_hand_object_ws) if on_object else (d.F_hand_table, d.F_hand_table_ws)


def force_plot(d, meta, path: Path) -> str:
    p, g = meta["params"], meta["params"]["gates"]
    F_true, _ = _surface_force(d, meta)
    hic = np.isfinite(d.x_des[:, 0])
    t = d.t
    t0 = t[hic][0] - 0.3 if hic.any() else t[0]
    spans = _spans(meta)
    filt = float(np.asarray(meta["controller"].get("ft_cutoff_hz", [0.0])).reshape(-1)[0])
    meas_label = "measured, compensated" + (f", low-pass {filt:g} Hz" if filt > 0 else " (unfiltered)") \
        + " (controller's −F_z)"
    N_max = max(p["F_des"], p["F_step"] or 0.0)
    damage = g["damage_factor"] * N_max
    fig, (ax, az) = plt.subplots(2, 1, figsize=(11, 7.5), gridspec_kw=dict(height_ratios=[3, 2]))
    for a in (ax, az):
        m = t >= t0
        a.plot(t[m], -d.ws_F[m, 2], color=MEAS, lw=0.6, alpha=0.55, label=meas_label, zorder=2)
        a.plot(t[m], -d.F_des[m, 2], "--", color=REF, lw=1.1, label="reference −F_z,des (set force + trim)", zorder=3)
        a.plot(t[m], F_true[m], color=TRUE, lw=1.4, label="true contact normal force (MuJoCo)", zorder=4)
        a.axhline(damage, color=LIMIT, ls=":", lw=1.2, label=f"damage limit {g['damage_factor']:g}·{N_max:g} N", zorder=1)
        steady = _mask(d, meta, ["steady"])
        if steady.any():
            ref = np.where(steady, p["F_des"], np.nan)  # the set force (the reference carries the trim)
            band = g["force_error_max_pct"] / 100 * p["F_des"]
            a.fill_between(t, ref - band, ref + band, color=BAND, alpha=0.18, lw=0,
                           label=f"force gate ±{g['force_error_max_pct']:g} % (steady phases)", zorder=1)
        a.set_ylabel("N")
    ax.set(xlim=(t0, t[-1]), ylim=(-0.5, max(damage, float(np.nanmax(F_true))) * 1.45))
    _phases(ax, spans, t0, t[-1], label=True)
    ax.legend(fontsize=7.5, loc="upper center", ncol=2, framealpha=0.95)
    lines = textwrap.wrap(_title(meta, "Normal force"), 130)  # a campaign run's title names its draws
    ax.set_title("\n".join(lines), fontsize=10, pad=28 + 12 * (len(lines) - 1))
    touch = [s for s in spans if s[0] in ("touch", "press ramp")]
    if touch:
        z0, z1 = touch[0][1] - 0.3, touch[-1][2]
    else:
        z0, z1 = t0, min(t[-1], t0 + 3.0)
    mz = (t >= z0) & (t <= z1)
    az.set(xlim=(z0, z1), ylim=(-0.5, max(damage, float(F_true[mz].max()) if mz.any() else 1.0) * 1.12),
           xlabel="t (s)")
    _phases(az, spans, z0, z1, label=True)
    az.set_title("first touch: guarded descent in position control, then force control from the measured force",
                 fontsize=8, pad=26)
    fig.tight_layout()
    return _save(fig, path)


def pose_plot(d, meta, path: Path) -> str:
    g, c = meta["params"]["gates"], meta["controller"]
    K, C = np.asarray(c["K"])[:2], np.asarray(c["c"])[:2]
    ws_R_b = np.asarray(meta["ws_R_b"]) if "ws_R_b" in meta else np.eye(3)
    b_p_ws = np.asarray(meta.get("b_p_ws", [0.0, 0.0, 0.0]))
    p_E = (d.b_p_E - b_p_ws) @ ws_R_b.T
    att = zyx(np.einsum("ij,njk->nik", ws_R_b, d.b_R_E))
    moving = "drag" if meta["task"] == "drag_to_edge" else "wipe"
    m = _mask(d, meta, [moving])
    hic = np.isfinite(d.x_des[:, 3])
    spans = _spans(meta)
    t = d.t
    fig, (a0, a1) = plt.subplots(2, 1, figsize=(11, 7))
    _, F_ws = _surface_force(d, meta)
    if m.any():
        e = d.x_des[:, :2] - p_E[:, :2]
        if moving == "drag":
            model = C * F_ws[:, :2] / K
            what = "e − c F/K (designed yield, F the true friction)"
        else:
            from hicgen.tasks.gates import impedance_response

            D = np.asarray(c["D"])[:2]
            model = np.full_like(e, np.nan)
            idx = np.flatnonzero(m)
            for i in range(2):
                model[idx, i] = impedance_response(F_ws[idx, i], K[i], D[i], C[i], float(np.median(np.diff(t))),
                                                   C[i] * F_ws[idx[0], i] / K[i])
            what = "e − designed impedance response to the true friction"
        for i, (name, col) in enumerate((("x", TRUE), ("y", MEAS))):
            a0.plot(t[m], 1000 * (e[m, i] - model[m, i]), color=col, lw=1.0, label=f"{name}: {what}")
            a0.plot(t[m], 1000 * e[m, i], color=col, lw=0.6, ls=":", alpha=0.7, label=f"{name}: e = x_des − x (true)")
        lim = g["compliance_deviation_mm"]
        a0.axhspan(-lim, lim, color=BAND, alpha=0.15, lw=0, label=f"gate ±{lim:g} mm")
        a0.set(xlim=(t[m][0], t[m][-1]), ylabel="mm")
        _phases(a0, spans, t[m][0], t[m][-1], label=True)
        a0.legend(fontsize=7.5, loc="best", framealpha=0.9)
    a0.set_title(_title(meta, f"Compliance during the {moving} (true pose of E)"), fontsize=10, pad=22)
    if hic.any():
        err = wrap(d.x_des[:, 3:] - att)
        for i, name in enumerate(("ψ", "θ", "φ")):
            a1.plot(t[hic], err[hic, i], lw=0.8, label=f"e_{name} (true)")
        lim = g["attitude_error_rad"]
        a1.axhspan(-lim, lim, color=BAND, alpha=0.15, lw=0, label=f"gate ±{lim:g} rad")
        a1.set(xlim=(t[hic][0], t[-1]), ylim=(-1.4 * lim, 1.4 * lim), xlabel="t (s)", ylabel="rad")
        _phases(a1, spans, t[hic][0], t[-1], label=True)
        a1.legend(fontsize=7.5, loc="lower left", ncol=4, framealpha=0.9)
    a1.set_title("attitude error of E, every HIC sample", fontsize=9, pad=22)
    fig.tight_layout()
    return _save(fig, path)


def torque_plot(d, meta, path: Path) -> str:
    lim = np.abs(np.asarray(meta["controller"]["tau_max"], float))
    n = len(lim)
    t = d.t
    spans = _spans(meta)
    fig, axs = plt.subplots(n + 1, 1, figsize=(11, 1.3 * (n + 1) + 1), sharex=True)
    ratio = np.max(np.abs(d.tau) / lim, axis=1)
    axs[0].plot(t, ratio, color=TRUE, lw=0.8)
    axs[0].axhline(1.0, color=LIMIT, ls=":", lw=1.0)
    axs[0].set_ylim(0, 1.1)
    axs[0].set_ylabel("max |τ|/τ_max", fontsize=7)
    _phases(axs[0], spans, t[0], t[-1], label=True)
    for i, ax in enumerate(axs[1:]):
        tau = d.tau[:, i]
        ax.plot(t, tau, lw=0.7, color=TRUE)
        peak = float(np.abs(tau).max())
        if peak > 0.3 * lim[i]:
            ax.axhline(lim[i], color=LIMIT, ls=":")
            ax.axhline(-lim[i], color=LIMIT, ls=":")
            ax.set_ylim(-1.1 * lim[i], 1.1 * lim[i])
        else:
            span = max(1.15 * peak, 0.05 * lim[i])
            ax.set_ylim(-span, span)
            ax.text(0.995, 0.9, f"limit ±{lim[i]:g} Nm (off scale)", transform=ax.transAxes, ha="right",
                    va="top", fontsize=7, color=LIMIT)
        ax.set_ylabel(f"τ_{i + 1} (Nm)", fontsize=7)
        ax.tick_params(labelsize=7)
        _phases(ax, spans, t[0], t[-1], label=False)
    axs[0].set_title(_title(meta, "Controller torques, limits dotted red"), fontsize=10, pad=24)
    axs[-1].set(xlabel="t (s)", xlim=(t[0], t[-1]))
    fig.tight_layout()
    return _save(fig, path)


def object_plot(d, meta, path: Path) -> str:
    s, st = meta["scene"], meta["static_truth"]
    half = np.asarray(st["object_size"])[0] / 2
    t = d.t
    spans = _spans(meta)
    hic = np.isfinite(d.x_des[:, 0])
    t0 = t[hic][0] - 0.3 if hic.any() else t[0]
    ws_R_b = np.asarray(meta["ws_R_b"]) if "ws_R_b" in meta else np.eye(3)
    p_E = (d.b_p_E - np.asarray(meta.get("b_p_ws", [0.0, 0.0, 0.0]))) @ ws_R_b.T
    fig, ax = plt.subplots(figsize=(11, 4))
    m = t >= t0
    ax.plot(t[m], d.object_ws[m, 0] + half, color=TRUE, label="object far edge x_ws (true)")
    ax.plot(t[m], p_E[m, 0], color=MEAS, label="hand E x_ws (true)")
    edge = st["table_edge_x_ws"]
    ax.axhline(edge, color="k", ls="--", label="table edge")
    over = meta["params"].get("overhang")
    if over:
        ax.axhline(edge + over, color=REF, ls=":", label=f"target overhang {over * 100:.0f} cm")
    _phases(ax, spans, t0, t[-1], label=True)
    ax.set(xlabel="t (s)", ylabel="m", xlim=(t0, t[-1]))
    ax.set_title(_title(meta, "Object and hand along x_ws"), fontsize=10, pad=24)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    return _save(fig, path)


PLOTS = {"force": force_plot, "pose_errors": pose_plot, "torques": torque_plot, "object": object_plot}


def write_plots(log_path: Path, out: Path, prefix: str = "", which=tuple(PLOTS)) -> list[str]:
    d = RunLog.load(log_path)
    meta = d.meta
    return [PLOTS[k](d, meta, Path(out) / f"{prefix}{k}.png") for k in which]


def _save(fig, path: Path) -> str:
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path.name
