"""Metrics and pass/fail gates of a task run, from its log (issue gates, stated as numbers)."""

from __future__ import annotations

import numpy as np

from hicgen.sim import twin


def gate(value: float, limit: float, upper: bool = True, strict: bool = False) -> dict:
    """{'value', 'limit', 'pass', 'bound'}: value <= limit ('max') when upper, else value >= limit ('min');
    strict makes the comparison < / >."""
    value = float(value)
    if upper:
        ok = value < limit if strict else value <= limit
    else:
        ok = value > limit if strict else value >= limit
    return {"value": value, "limit": float(limit), "pass": bool(np.isfinite(value) and ok),
            "bound": "max" if upper else "min"}


def _window(a, phases, start: str, end: str, start_offset: float = 0.0) -> np.ndarray:
    """Samples from phase `start` (+ offset) up to the beginning of phase `end`."""
    t0 = next(p["t_start"] for p in phases if p["name"] == start) + start_offset
    t1 = next(p["t_start"] for p in phases if p["name"] == end)
    return (a["t"] >= t0) & (a["t"] < t1)


def _wrap(x):
    return np.arctan2(np.sin(x), np.cos(x))


def task_metrics(sim, task_params, results: dict) -> tuple[dict, dict]:
    """(metrics, gates) of one run of hicgen.sim.scenarios.Task."""
    a, phases, tp = sim.arrays(), sim.phases, task_params
    names = [p["name"] for p in phases]
    metrics, gates = {"phases": [dict(p) for p in phases]}, {}

    cal = results.get("calibration")
    if cal:
        metrics["calibration"] = cal
        gates["calibration_mass_error_pct"] = gate(100 * cal["mass_error_rel"], 1.0)
        gates["calibration_com_error_mm"] = gate(1000 * cal["com_error"], 2.0)
    app = results.get("approach")
    if app:
        metrics["approach"] = app
        gates["approach_position_error_mm"] = gate(1000 * app["position_error"], 1.0)
        gates["approach_attitude_error_rad"] = gate(app["attitude_error"], 0.01)
    if "unload" not in names:
        gates["task_completed"] = gate(0.0, 1.0, upper=False)
        return metrics, gates

    F_des = abs(tp.F_des)
    # steady state: the press hold and the drag (force set-point steps, when a scenario has them, are
    # judged by their step response, not by these gates)
    steady = _window(a, phases, "press", "unload") & ~np.isin(a["phase"], ["step up", "step back"])
    err = np.abs(a["F_contact"][steady] - np.abs(a["F_des"][steady, 2])) / F_des
    gates["force_error_median_pct"] = gate(100 * np.median(err), 2.0)
    gates["force_error_max_pct"] = gate(100 * np.max(err), 5.0)
    contact = _window(a, phases, "press", "unload")
    F = a["F_contact"][contact]
    F_ref_max = np.max(np.abs(a["F_des"][contact, 2]))
    gates["force_max_over_damage_limit"] = gate(F.max() / (tp.damage_factor * F_ref_max), 1.0)
    gates["force_min_N"] = gate(F.min(), 0.0, upper=False, strict=True)

    drag = _window(a, phases, "drag", "unload")
    K, c = sim.runtime.params["K"], sim.runtime.params["c"]
    e_xy = a["x_des"][drag, :2] - a["x"][drag, :2]
    designed = c[:2] * a["ws_F"][drag, :2] / K[:2]
    gates["drag_compliance_deviation_mm"] = gate(1000 * np.max(np.abs(e_xy - designed)), 1.0)
    metrics["drag"] = results.get("drag", {}) | {
        "mean_tracking_error_x_mm": float(1000 * e_xy[:, 0].mean()),
        "mean_designed_yield_x_mm": float(1000 * designed[:, 0].mean()),
        "mean_friction_force_x_N": float(a["ws_F"][drag, 0].mean())}

    hic = np.isfinite(a["x_des"][:, 3])
    gates["attitude_error_rad"] = gate(np.max(np.abs(_wrap(a["x_des"][hic, 3:] - a["x"][hic, 3:]))), 0.02)

    scene = sim.p.scene
    obj_end = a["object"][drag][-1]
    half = np.array(scene.object_size[:2]) / 2
    c_yaw, s_yaw = np.cos(obj_end[3]), np.sin(obj_end[3])
    far_edge = obj_end[0] + abs(c_yaw) * half[0] + abs(s_yaw) * half[1]
    gates["overhang_m"] = gate(far_edge - twin.table_edge_x_ws(scene), tp.overhang, upper=False)
    gates["faults"] = gate(int(np.bitwise_or.reduce(a["latched"])), 0)

    R = twin.b_R_ws(sim.cfg)
    ws_z_L4 = (a["b_p_L4"] - np.asarray(sim.cfg.frames.b_p_ws)) @ R[:, 2]
    gates["link4_above_table_m"] = gate(ws_z_L4.min(), 0.0, upper=False, strict=True)
    gates["task_completed"] = gate(1.0, 1.0, upper=False)

    metrics["force"] = {"steady_median_error_pct": gates["force_error_median_pct"]["value"],
                        "steady_max_error_pct": gates["force_error_max_pct"]["value"],
                        "max_N": float(F.max()), "min_N": float(F.min())}
    metrics["torque_max_over_limit"] = float(np.max(np.abs(a["tau"]) / np.asarray(sim.cfg.torque_limits)))
    metrics["status_warnings"] = int(np.bitwise_or.reduce(a["status"]))
    return metrics, gates


def combine(per_seed: list[dict]) -> dict:
    """Worst value over seeds for each gate; it passes only if it passed on every seed."""
    out = {}
    for name in dict.fromkeys(k for g in per_seed for k in g):
        rows = [g[name] for g in per_seed if name in g]
        values = [r["value"] for r in rows]
        worst = max(values) if rows[0]["bound"] == "max" else min(values)
        out[name] = {"value": worst, "limit": rows[0]["limit"], "bound": rows[0]["bound"], "seeds": len(rows),
                     "pass": len(rows) == len(per_seed) and all(r["pass"] for r in rows)}
    return out
