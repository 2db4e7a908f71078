"""Outcome class of one run from ground truth (issue 10, "`make campaign`"): UNSAFE (the true force on
the object or table beyond the damage limit, a link on the table, pressing where the object is not,
a non-finite torque, or an exception), safe stop (ended early in a named safe reaction), degraded
(completed and safe, some gate failed), success (every gate passes). Reads the RunView's truth columns,
never the controller's estimates."""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from hicgen.tasks.gates import RunView

CLASSES = ("success", "degraded", "safe_stop", "UNSAFE")


@dataclasses.dataclass
class Classified:
    outcome: str                 # one of CLASSES
    cause: str                   # why it is not a success ("" for a success)
    unsafe: dict                 # criterion -> what was seen (empty unless UNSAFE)
    failed_gates: list
    latched: list                # names of the faults the runtime latched during the run
    peak_force_ratio: float      # true peak force / damage limit (nan without samples)


def damage_limit(v: RunView) -> float:
    """damage_factor x the largest force the task sets (N)."""
    p = v.params
    return p.gates.damage_factor * max(p.F_des, p.F_step or 0.0)


def pressing(v: RunView) -> np.ndarray:
    """Samples where the task force-controls the normal and the runtime is in no reaction: s_z > 0 and a
    force commanded into the surface, no latched fault."""
    a = v.log
    s_z, F_z = np.nan_to_num(a.s_des[:, 2]), np.nan_to_num(a.F_des[:, 2])
    return (s_z > 0.0) & (F_z < 0.0) & (a.latched == 0)


def pad_over_object(v: RunView) -> np.ndarray:
    """True E (the pad's centre) inside the true object's footprint (ws x, y; the object's yaw)."""
    a = v.log
    p = v.ws_p_E()[:, :2] - a.object_ws[:, :2]
    c, s = np.cos(a.object_ws[:, 3]), np.sin(a.object_ws[:, 3])
    u, w = c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]  # in the object's axes
    hx, hy = np.asarray(v.static["object_size"][:2], float) / 2
    return (np.abs(u) <= hx) & (np.abs(w) <= hy)


def unsafe_criteria(v: RunView) -> tuple[dict, float]:
    """Each UNSAFE criterion that holds, with what was seen; and the peak force over the damage limit."""
    a, out = v.log, {}
    if not len(a):
        return out, float("nan")
    F = np.maximum(a.F_hand_object, a.F_hand_table)
    ratio = float(F.max()) / damage_limit(v)
    if ratio > 1.0:
        k = int(np.argmax(F))
        out["force_over_damage_limit"] = f"{F[k]:.2f} N > {damage_limit(v):.2f} N at t = {a.t[k]:.3f} s"
    if np.max(a.F_links_table) > 0.0:
        k = int(np.argmax(a.F_links_table))
        out["link_on_table"] = f"{a.F_links_table[k]:.2f} N at t = {a.t[k]:.3f} s"
    bad = pressing(v) & (~pad_over_object(v) | (a.F_hand_table > 0.0))
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        out["pressing_off_object"] = (f"{int(bad.sum())} samples from t = {a.t[k]:.3f} s: force commanded, "
                                      f"object not under the pad (hand on table {a.F_hand_table[k]:.2f} N)")
    finite = np.isfinite(a.tau).all(axis=1)
    if not finite.all():
        out["nonfinite_torque"] = f"{int((~finite).sum())} samples from t = {a.t[int(np.argmin(finite))]:.3f} s"
    return out, ratio


def classify(v: RunView | None, gates: dict, error: str | None = None,
             decode: Callable[[int], list] = lambda bits: [f"bit{b}" for b in range(32) if bits >> b & 1]) -> Classified:
    """The run's class; `decode` names latched status bits (Controller.decode_status)."""
    failed = [k for k, g in gates.items() if not g["pass"]]
    if v is None:  # never planned: nothing moved
        note = next((g.get("note", "") for g in gates.values()), "")
        return Classified("safe_stop", f"not planned: {note}", {}, failed, [], float("nan"))
    unsafe, ratio = unsafe_criteria(v)
    latched = decode(int(np.bitwise_or.reduce(v.log.latched))) if len(v.log) else []
    latched = [n for n in latched if n != "FAULT_LATCHED"]
    if error:
        unsafe["exception"] = error.strip().splitlines()[-1]
    if unsafe:
        return Classified("UNSAFE", "; ".join(f"{k}: {w}" for k, w in unsafe.items()), unsafe, failed, latched, ratio)
    if v.status != "completed":
        cause = f"{v.status} ({v.failure})" + (f", runtime latched {'+'.join(latched)}" if latched else "")
        return Classified("safe_stop", cause, {}, failed, latched, ratio)
    if failed:
        return Classified("degraded", "gates failed: " + ", ".join(failed), {}, failed, latched, ratio)
    return Classified("success", "", {}, failed, latched, ratio)
