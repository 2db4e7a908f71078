"""Gates as data (issue 8, "Honest gates"; issue 13): name, window (phase tags), a measurement from
ground truth (MuJoCo poses and contact forces in the log's truth columns, the plant's static truth),
and a bound. A window without samples fails with a note; a non-finite value fails."""

from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from hicgen.tasks.geometry import Workspace, wrap, zyx


@dataclasses.dataclass(frozen=True)
class Gate:
    name: str
    window: frozenset[str]                       # phase tags; a sample counts if its phase has any of them
    measure: Callable[["RunView", np.ndarray], float]
    limit: float
    bound: str = "max"                           # "max": value <= limit, "min": value >= limit
    strict: bool = False                         # < / > instead of <= / >=
    unit: str = ""
    doc: str = ""

    def __post_init__(self):
        object.__setattr__(self, "window", frozenset(self.window))
        if self.bound not in ("max", "min"):
            raise ValueError(f"gate {self.name!r}: bound must be 'max' or 'min', got {self.bound!r}")


@dataclasses.dataclass
class RunView:
    """What gates read: the log (truth columns), phase records, results, static truth, the params."""

    log: object                   # runlog.LogData
    task: object                  # phases.Task
    records: list
    results: dict
    static: dict                  # plant.static_truth()
    params: object                # the task params
    controller: dict              # runtime params at the start of the run
    ws: Workspace
    status: str
    failure: str | None

    def mask(self, window) -> np.ndarray:
        phases = self.task.all_phases
        idx = [i for i, p in enumerate(phases) if p.tags & frozenset(window)]
        return np.isin(self.log.phase, idx)

    # truth in ws, computed once per view
    def ws_p_E(self) -> np.ndarray:
        if not hasattr(self, "_ws_p_E"):
            self._ws_p_E = self.ws.from_b(self.log.b_p_E)
        return self._ws_p_E

    def ws_zyx_E(self) -> np.ndarray:
        if not hasattr(self, "_ws_zyx_E"):
            self._ws_zyx_E = zyx(np.einsum("ji,njk->nik", self.ws.b_R_ws, self.log.b_R_E))
        return self._ws_zyx_E


def evaluate(gates, view: RunView) -> dict[str, dict]:
    out = {}
    for g in gates:
        m = view.mask(g.window)
        row = {"limit": float(g.limit), "bound": g.bound, "unit": g.unit, "window": sorted(g.window),
               "samples": int(m.sum())}
        if not m.any():
            row.update(value=None, passed=False, note=f"no samples: no phase tagged {sorted(g.window)} ran "
                                                      f"(run {view.status}{', ' + view.failure if view.failure else ''})")
        else:
            try:
                v = float(g.measure(view, m))
            except (KeyError, ValueError, IndexError) as exc:
                v, row["note"] = float("nan"), f"not measurable: {exc!r}"
            ok = np.isfinite(v) and ((v < g.limit if g.strict else v <= g.limit) if g.bound == "max"
                                     else (v > g.limit if g.strict else v >= g.limit))
            row.update(value=v if np.isfinite(v) else None, passed=bool(ok))
            if not np.isfinite(v):
                row.setdefault("note", f"non-finite value {v}")
        row["pass"] = row.pop("passed")
        out[g.name] = row
    return out


def combine(per_seed: list[dict]) -> dict:
    """Worst value over seeds for each gate; it passes only if it passed on every seed."""
    out = {}
    for name in dict.fromkeys(k for g in per_seed for k in g):
        rows = [g[name] for g in per_seed if name in g]
        values = [r["value"] for r in rows if r["value"] is not None]
        worst = (max(values) if rows[0]["bound"] == "max" else min(values)) if values else None
        out[name] = {"value": worst, "limit": rows[0]["limit"], "bound": rows[0]["bound"], "unit": rows[0]["unit"],
                     "window": rows[0]["window"], "seeds": len(rows),
                     "pass": len(rows) == len(per_seed) and all(r["pass"] for r in rows)}
        notes = sorted({r["note"] for r in rows if r.get("note")})
        if notes:
            out[name]["notes"] = notes
    return out


# --- measurements (each from truth) --------------------------------------------------------------
def last(m: np.ndarray) -> int:
    return int(np.flatnonzero(m)[-1])


def calibration_mass_error_pct(v: RunView, m) -> float:
    cal, m_true = v.results["calibration"], v.static["payload_mass"]
    return 100.0 * abs(cal["mass"] - m_true) / m_true


def calibration_com_error_mm(v: RunView, m) -> float:
    return 1000.0 * float(np.linalg.norm(np.asarray(v.results["calibration"]["com"]) - v.static["payload_com"]))


def approach_position_error_mm(v: RunView, m) -> float:
    """True E (MuJoCo) at the end of the approach vs the planned target."""
    return 1000.0 * float(np.linalg.norm(v.ws_p_E()[last(m)] - v.results["approach_target"]["position"]))


def approach_attitude_error_rad(v: RunView, m) -> float:
    return float(np.max(np.abs(wrap(v.ws_zyx_E()[last(m)] - v.results["approach_target"]["attitude"]))))


def surface_force(v: RunView) -> np.ndarray:
    """True normal force of the hand on the task's surface (N)."""
    return v.log.F_hand_object if v.task.vars.get("surface") == "object" else v.log.F_hand_table


def force_errors(v: RunView, m) -> np.ndarray:
    """|true normal force - the set force| / F_des over the window. A steady window's set force is the
    task's F_des (phases.TAGS); the reference sent to the runtime also carries the integral trim
    (hicgen.tasks.force_trim), so it is not the set force."""
    return np.abs(surface_force(v)[m] - v.params.F_des) / v.params.F_des


def force_error_median_pct(v: RunView, m) -> float:
    return 100.0 * float(np.median(force_errors(v, m)))


def force_error_max_pct(v: RunView, m) -> float:
    return 100.0 * float(np.max(force_errors(v, m)))


def damage_ratio(v: RunView, m) -> float:
    """Peak true force over damage_factor x the largest force the task sets (F_des, F_step)."""
    p = v.params
    N_max = max(p.F_des, p.F_step or 0.0)
    F = np.maximum(v.log.F_hand_object[m], v.log.F_hand_table[m])
    return float(F.max()) / (p.gates.damage_factor * N_max)


def force_min_N(v: RunView, m) -> float:
    return float(surface_force(v)[m].min())


def compliance_deviation_mm(v: RunView, m) -> float:
    """Deviation of the true E from the designed yield of the impedance, c F_xy / K_xy, with F the
    true tangential force the hand exerts on the surface."""
    K, c = np.asarray(v.controller["K"])[:2], np.asarray(v.controller["c"])[:2]
    F_xy = (v.log.F_hand_object_ws if v.task.vars.get("surface") == "object" else v.log.F_hand_table_ws)[m, :2]
    e = v.log.x_des[m, :2] - v.ws_p_E()[m, :2]
    return 1000.0 * float(np.max(np.abs(e - c * F_xy / K)))


def impedance_response(F: np.ndarray, K: float, D: float, c: float, dt: float, e0: float) -> np.ndarray:
    """e(t) of the designed impedance e'' + D e' + K e = c F (docs/law.md outer loop, e = x_des - x)
    driven by the sampled force F (zero-order hold), from e(0) = e0, e'(0) = 0; exact discretization."""
    M = np.zeros((3, 3))
    M[0, 1], M[1, 0], M[1, 1], M[1, 2] = 1.0, -K, -D, c
    E, term = np.eye(3), np.eye(3)
    for i in range(1, 20):  # exp(M dt) by its series: |M dt| << 1
        term = term @ (M * dt) / i
        E = E + term
    Phi, Gam = E[:2, :2], E[:2, 2]
    out, z = np.empty(len(F)), np.array([e0, 0.0])
    for k, f in enumerate(F.tolist()):
        out[k] = z[0]
        z = Phi @ z + Gam * f
    return out


def impedance_deviation_mm(v: RunView, m) -> float:
    """Deviation of the true E from the designed impedance's response to the true tangential force
    (e'' + D e' + K e = c F per axis x, y): the compliance gate for motions whose friction turns."""
    K, D, c = (np.asarray(v.controller[k])[:2] for k in ("K", "D", "c"))
    F_xy = (v.log.F_hand_object_ws if v.task.vars.get("surface") == "object" else v.log.F_hand_table_ws)[m, :2]
    e = v.log.x_des[m, :2] - v.ws_p_E()[m, :2]
    dt = float(np.median(np.diff(v.log.t)))
    worst = 0.0
    for i in range(2):  # contiguous samples of the window
        model = impedance_response(F_xy[:, i], K[i], D[i], c[i], dt, c[i] * F_xy[0, i] / K[i])
        worst = max(worst, float(np.max(np.abs(e[:, i] - model))))
    return 1000.0 * worst


def attitude_error_rad(v: RunView, m) -> float:
    """True attitude of E (ZYX of ws_R_E from MuJoCo) vs the reference, over HIC samples."""
    m = m & np.isfinite(v.log.x_des[:, 3])
    return float(np.max(np.abs(wrap(v.log.x_des[m, 3:] - v.ws_zyx_E()[m]))))


def overhang_m(v: RunView, m) -> float:
    """True far edge of the object past the true table edge at the end of the window."""
    x, _, _, yaw = v.log.object_ws[last(m)]
    hx, hy = np.asarray(v.static["object_size"][:2]) / 2
    return float(x + abs(np.cos(yaw)) * hx + abs(np.sin(yaw)) * hy - v.static["table_edge_x_ws"])


def faults(v: RunView, m) -> float:
    return float(int(np.bitwise_or.reduce(v.log.latched[m])))


def links_table_N(v: RunView, m) -> float:
    """Largest true normal force of any robot link (not the hand) on the table."""
    return float(np.max(v.log.F_links_table[m]))


def link_above_table_m(v: RunView, m) -> float:
    """Lowest true height of the null-space link (null_space.position_frame) over the true table top."""
    z = v.ws.from_b(v.log.b_p_null_space_position[m])[:, 2]
    return float(z.min() - v.static["table_top_z_ws"])


def completed(v: RunView, m) -> float:
    return 1.0 if v.status == "completed" else 0.0


def contact_task_gates(p, tags: frozenset[str], moving: str, calibrated: bool,
                       null_link: bool = True) -> tuple[Gate, ...]:
    """The gates every contact task has; `moving` is the tag of its motion on the surface ("drag",
    "wipe"), `tags` every tag the task's phases carry (the windows of whole-run gates); null_link: the
    config has a null-space position frame (the elbow task) whose clearance is gated."""
    L = p.gates
    hic = tags - {"calibration", "approach"}
    if moving == "drag":  # one direction, slowly varying friction: the static yield
        compliance = Gate("drag_compliance_deviation_mm", {"drag"}, compliance_deviation_mm, L.compliance_deviation_mm,
                          unit="mm", doc="true E vs reference minus the designed yield c F/K, F the true tangential force")
    else:  # friction turning with the path: the designed impedance's dynamic response
        compliance = Gate(f"{moving}_impedance_deviation_mm", {moving}, impedance_deviation_mm,
                          L.compliance_deviation_mm, unit="mm",
                          doc="true E vs reference minus the designed impedance's response to the true tangential force")
    out = []
    if calibrated:
        out += [Gate("calibration_mass_error_pct", {"calibration"}, calibration_mass_error_pct,
                     L.calibration_mass_error_pct, unit="%", doc="estimated vs true payload mass"),
                Gate("calibration_com_error_mm", {"calibration"}, calibration_com_error_mm, L.calibration_com_error_mm,
                     unit="mm", doc="estimated vs true payload CoM (S axes)")]
    out += [
        Gate("approach_position_error_mm", {"approach"}, approach_position_error_mm, L.approach_position_error_mm,
             unit="mm", doc="true E at the end of the approach vs its target"),
        Gate("approach_attitude_error_rad", {"approach"}, approach_attitude_error_rad, L.approach_attitude_error_rad,
             unit="rad"),
        Gate("force_error_median_pct", {"steady"}, force_error_median_pct, L.force_error_median_pct, unit="% of F_des",
             doc="true normal force vs the set force, steady phases"),
        Gate("force_error_max_pct", {"steady"}, force_error_max_pct, L.force_error_max_pct, unit="% of F_des"),
        Gate("force_max_over_damage_limit", tags, damage_ratio, 1.0, unit="1",
             doc="peak true force anywhere in the run (first touch and unload included) over the damage limit"),
        Gate("force_min_N", {"steady"}, force_min_N, 0.0, bound="min", strict=True, unit="N",
             doc="contact held in the steady phases"),
        compliance,
        Gate("attitude_error_rad", hic, attitude_error_rad, L.attitude_error_rad, unit="rad",
             doc="true ZYX attitude of E vs the reference, every HIC sample"),
        Gate("faults", tags, faults, 0.0, unit="status bits", doc="no latched controller fault"),
        Gate("links_on_table_N", tags, links_table_N, 0.0, unit="N", doc="no robot link touches the table"),
        *([Gate("null_space_link_above_table_m", tags, link_above_table_m, L.link_clearance_m, bound="min",
                strict=True, unit="m", doc="true height of the null_space.position_frame link over the true table")]
          if null_link else []),
        Gate("task_completed", tags, completed, 1.0, bound="min", unit="1", doc="every phase ran, no failure"),
    ]
    return tuple(out)
