"""The runtime's worst case: <prefix>_step_hic (F/T checks, observer, reactions, the law) over adversarial
input sequences against its nominal median (issue 11: within 1.5x for any input), timed by bench/step_worst.c.

Each class is a sequence of samples (q, w_meas, HIC reference) given to a fresh controller (the config's
parameters, a calibrated payload) after a lead-in, so the class's steady behaviour is timed: a resting arm,
denormal or huge or non-finite samples, a frozen sensor, a bad reference, singular poses. Most of them make
the runtime latch a fault and run its reaction (BRAKE, HOLD, RETRACT): the reaction's step is what a robot
would run, so it is what is timed; the status bits seen are reported per class. The same sequences run on a
bench-only copy of the runtime without FTZ/DAZ (run.py's noftz_copy): what the flush buys.
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
SRC = Path(__file__).with_name("step_worst.c")
NOMINAL = "nominal: 1 kHz joint path (0.1 rad, 0.5 Hz), pose hold, 5 N press on z"


def build(work: Path) -> Path:
    exe = work / "step_worst"
    if not exe.exists() or exe.stat().st_mtime < SRC.stat().st_mtime:
        work.mkdir(parents=True, exist_ok=True)
        subprocess.run(["gcc", "-std=gnu11", "-O2", "-Wall", "-Wextra", "-o", str(exe), str(SRC), "-ldl", "-lm"], check=True)
    return exe


def payload_theta(robot) -> np.ndarray:
    """theta_ft of a payload of the robot's mass past S (whole robot minus the arm up to S), CoM 5 cm out:
    the contact reflexes are on (they are off while theta_ft = 0)."""
    m = pin.computeTotalMass(robot.model) - pin.computeTotalMass(robot.arm_model)
    return np.r_[m, 0.0, 0.0, 0.05 * m, np.zeros(6)]


def classes(robot, rt_rows: np.ndarray, tilted: list[dict], low_pivot: list[dict], fk) -> dict[str, tuple[np.ndarray, int]]:
    """{label: (rows [q, w_meas, ref], lead-in steps)}: the lead-in cycles through the rows untimed first."""
    n, K = robot.n, len(rt_rows)
    path = rt_rows
    q_c = path[0, :n]
    out = {NOMINAL: (path, K)}  # the reference follows the path (x_des = FK(q(t)))

    def with_q(q_rows):
        r = path.copy()
        r[:, :n] = q_rows
        return r

    rest = with_q(np.tile(q_c, (K, 1)))
    out["resting arm for 100 s (q constant: the velocity estimate decays to zero)"] = (rest, 100_000)
    # stop-and-go: 0.5 s along the path, 1.5 s at rest where it stopped, four times (one period of the path:
    # continuous when cycled): the velocity estimate decays from motion to zero every 2 s
    seg = []
    for i in range(4):
        a, b = i * K // 4, (i + 1) * K // 4
        rest_rows = path[np.arange(b, b + 3 * K // 4) % K].copy()
        rest_rows[:, :n] = path[b % K, :n]
        rest_rows[:, n + 6:n + 12] = path[b % K, n + 6:n + 12]
        seg += [path[a:b], rest_rows]
    out["stop and rest: 0.5 s moving, 1.5 s at rest, repeated (the estimate decays to zero each time)"] = (
        np.vstack(seg), 4 * K)
    zero_ok = [j for j in (0, n - 1) if robot.q_lower[j] < 0.0 < robot.q_upper[j]]
    den = np.tile(q_c, (K, 1))
    den[:, zero_ok] = 1e-310 * np.where(np.arange(K) % 2 == 0, 1.0, -1.0)[:, None]
    out[f"denormal q: joints {[j + 1 for j in zero_ok]} = +-1e-310 alternating (denormal q and qd)"] = (with_q(den), 0)
    w_den = path.copy()
    w_den[:, n + 3:n + 6] = 1e-310 * np.where(np.arange(K) % 2 == 0, 1.0, -1.0)[:, None]
    out["denormal F/T torques = +-1e-310 alternating"] = (w_den, K)
    huge = np.tile(1e300 * np.where(np.arange(n) % 2 == 0, 1.0, -1.0), (K, 1))
    out["huge q = +-1e300 from the first sample (JOINT_LIMIT: braking evaluated at q = 1e300)"] = (with_q(huge), 0)
    lead = np.vstack([path, with_q(huge)])
    out["huge q after motion (rejected, then Q_INVALID: braking from the last valid state)"] = (lead, 2 * K)
    nan = np.vstack([path, with_q(np.full((K, n), np.nan))])
    out["NaN q after motion (Q_INVALID: braking, extrapolated)"] = (nan, 2 * K)
    w_nan = path.copy()
    w_nan[:, n:n + 6] = np.nan
    out["NaN F/T reading after motion (FT_INVALID: RETRACT)"] = (np.vstack([path, w_nan]), 2 * K)
    w_frozen = path.copy()
    w_frozen[:, n:n + 6] = path[0, n:n + 6]
    out["frozen F/T reading after motion (stale: FT_INVALID, RETRACT)"] = (np.vstack([path, w_frozen]), 2 * K)
    ref_inf = path.copy()
    ref_inf[:, n + 6:n + 12] = np.inf
    out["non-finite reference after motion (REF_INVALID: HOLD)"] = (np.vstack([path, ref_inf]), 2 * K)
    for label, states in (("Euler-singular pose, at rest (EULER_SINGULAR: BRAKE)", tilted),
                          ("near-singular arm, at rest (pivot under pivot_min: the damped law)", low_pivot)):
        if states:
            q = states[0]["q"]
            r = with_q(np.tile(q, (K, 1)))
            r[:, n + 6:n + 12] = fk(q)  # hold where it is
            out[label] = (r, K)
    glitch = path.copy()
    glitch[5::10, :n] += 0.01  # not the first sample: the observer starts from it
    out["joint glitches: every 10th q sample 0.01 rad off (rejected, ridden through)"] = (glitch, K)
    return out


def measure(ctrl, robot, rt_rows, libs: dict[str, Path], libs_noftz: dict[str, Path], tilted, low_pivot, work: Path,
            quick: bool = False) -> dict:
    """Per build and class: median ns per step over interleaved batches, ratio to the build's nominal median,
    single-step percentiles, status bits seen and the reaction running at the end."""
    diag = [d["name"] for d in ctrl.manifest["diagnostics"]][:3]
    if diag != ["status", "latched", "reaction"]:
        raise RuntimeError(f"diagnostics layout {diag}: bench/step_worst.c reads the reaction as its third uint32")
    exe = build(work)
    P = ctrl.manifest["prefix"]
    fk = lambda q: ctrl.law.forward_kinematics(q=q)["x"]  # noqa: E731
    cls = classes(robot, rt_rows, tilted, low_pivot, fk)
    theta = payload_theta(robot)
    groups, names = [], {}
    for c, (label, (rows, pre)) in enumerate(cls.items()):
        f = work / f"class{c}.f64"
        np.ascontiguousarray(rows, dtype=np.float64).tofile(f)
        for build_label, so in {**libs, **libs_noftz}.items():
            g = f"{build_label}/{c}"
            names[g] = (build_label, label)
            groups += [g, str(so), P, str(f), str(len(rows)), str(pre)]
    js = work / "step_worst.json"
    batches, calls, single = (20, 32, 500) if quick else (300, 64, 5000)
    subprocess.run([str(exe), str(js), str(batches), str(calls), str(single), ",".join(map(repr, map(float, theta))),
                    *groups], check=True)
    raw = json.loads(js.read_text())
    by_build: dict[str, dict] = {}
    for g, (build_label, label) in names.items():
        r = raw[g]
        ns = np.asarray(r["ns_per_call"])
        latched = ctrl.decode_status(r["latched"] & ctrl.fault_mask)
        by_build.setdefault(build_label, {})[label] = dict(
            median_ns=float(np.median(ns)), min_ns=float(ns.min()), p90_batch_ns=float(np.percentile(ns, 90)),
            single_step_ns=r["single_step_ns"], status_bits=ctrl.decode_status(r["status_or"]), latched=latched,
            reaction=ctrl.manifest["reactions"][r["reaction"]]
            if isinstance(ctrl.manifest.get("reactions"), list) and r["reaction"] < len(ctrl.manifest["reactions"])
            else r["reaction"])
    for per in by_build.values():
        nominal = per[NOMINAL]["median_ns"]
        for st in per.values():
            st["ratio_to_nominal"] = st["median_ns"] / nominal
        worst = max(per, key=lambda k: per[k]["median_ns"])
        per["_worst"] = dict(case=worst, ratio_to_nominal=per[worst]["ratio_to_nominal"])
    return dict(by_build=by_build, classes=list(cls), theta_ft=theta.tolist(), batches=batches, calls_per_batch=calls,
                single_steps=single,
                note="fresh controller per class and build (config params, calibrated payload), lead-in untimed; "
                     "noftz = a bench-only copy of the runtime without FTZ/DAZ (its TINY flush of the observer kept)")
