"""`make scenarios`: the seed's force-control scenarios, with its gains, on two environments: the
twin's finger pad (k_e = 1.47e4 N/m) and the seed's foam (k_e ~ 5e2 N/m). Direct force control on a
spring k_e closes z'' + B_f z' + K_f k_e z = ..., so w_n = sqrt(K_f k_e), zeta = B_f / (2 w_n).

Scenarios (seed slides "Results - Force regulation"): contact (K_f in {2, 3}, B_f = 25), force
set-point step (K_f = 3, B_f = 45), dragging with force regulation (K_f = 3, B_f = 45), each through
the whole drag_to_edge task so its gates apply, and the gains designed for the pad (zeta = 0.7).
Each scenario states the gates it is expected to fail (the seed's gains are not all good here); the
run is a regression check: it fails when a scenario's failed gates differ from its expectation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from hicgen.sim import twin
from hicgen.sim.plant import PlantParams
from hicgen.tasks.demo import Job, run_jobs
from hicgen.tasks.experiment import RunSpec, dumps
from hicgen.tasks.geometry import geometry_of_scene
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams
from hicgen.tasks.runlog import RunLog
from hicgen.tasks.setup import Setup

QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=1.0, drag_time=3.0,
                         calibration=CalibrationParams(enabled=False))
FORCE_ERRORS = frozenset({"force_error_median_pct", "force_error_max_pct"})


@dataclasses.dataclass(frozen=True)
class Scenario:
    name: str
    scene: str                 # "pad" | "foam"
    K_f: float
    B_f: float
    F_step: float | None       # N
    ft_cutoff_hz: float        # F/T low-pass, 0 = off
    expect_failed: frozenset[str] = frozenset()  # gates this scenario is expected to fail (and why, below)


SCENARIOS = (
    # K_f m_hand = 1.6 > 1 without a filter: the hand's inertial force in the reading limit-cycles the force
    Scenario("contact K_f=2 B_f=25", "foam", 2.0, 25.0, None, 0.0, FORCE_ERRORS),
    Scenario("contact K_f=2 B_f=25 + 30 Hz F/T filter", "foam", 2.0, 25.0, None, 30.0),
    Scenario("contact K_f=3 B_f=25 + 30 Hz F/T filter", "foam", 3.0, 25.0, None, 30.0),
    Scenario("set-point step K_f=3 B_f=45 + 30 Hz filter", "foam", 3.0, 45.0, 8.0, 30.0),
    Scenario("drag K_f=3 B_f=45 + 30 Hz F/T filter", "foam", 3.0, 45.0, None, 30.0),
    # zeta = 0.11 on the stiff pad: with the force reference ramped in the air the contact rang to 162 %
    # (tests/test_tasks_gates.py); the guarded touch switches to force control at rest, bumpless: ~5 %
    Scenario("seed gains on the pad K_f=3 B_f=45 + filter", "pad", 3.0, 45.0, None, 30.0),
    Scenario("designed for the pad K_f=0.07 B_f=45", "pad", 0.07, 45.0, 8.0, 0.0),
)
SCENES = {"pad": twin.SceneParams(), "foam": twin.FOAM}


def spec(s: Scenario, seed: int = 0, params: DragToEdgeParams = QUICK) -> RunSpec:
    return RunSpec("drag_to_edge", dataclasses.replace(params, F_step=s.F_step), PlantParams(scene=SCENES[s.scene]),
                   {"K_f": [s.K_f] * 3, "B_f": [s.B_f] * 3, "ft_cutoff_hz": [s.ft_cutoff_hz]}, seed)


def step_response(d, meta, name: str, F_target: float, F_from: float) -> dict | None:
    """Overshoot (% of the step) and 2 % settling time of the true contact force after a set-point
    step in phase `name`; settling None if it never settles within the phase."""
    rec = next((r for r in meta["phases"] if r["name"] == name), None)
    if rec is None:
        return None
    m = d.phase == rec["index"]
    t, F = d.t[m] - rec["t_start"], d.F_hand_object[m]
    step = F_target - F_from
    over = 100 * max(0.0, (F - F_target).max() if step > 0 else (F_target - F).min()) / abs(step)
    outside = np.abs(F - F_target) > 0.02 * abs(F_target)
    settle = float(t[np.flatnonzero(outside)[-1]]) if outside.any() else 0.0
    return {"overshoot_pct": float(over), "settling_2pct_s": settle if settle < t[-1] - 1e-9 else None}


def contact_overshoot_pct(d, meta, F_des: float) -> float | None:
    """Peak true force from the first touch to the end of the press hold, over F_des (%)."""
    idx = [r["index"] for r in meta["phases"] if set(r["tags"]) & {"touch", "press_ramp", "press"}]
    m = np.isin(d.phase, idx)
    return float(100 * max(0.0, d.F_hand_object[m].max() - F_des) / F_des) if m.any() else None


def run(cfg, ctrl, out: Path | None = None, seed: int = 0, scenarios=SCENARIOS, params: DragToEdgeParams = QUICK,
        workers: int | None = None) -> list[dict]:
    out = Path(out or "out/scenarios")
    out.mkdir(parents=True, exist_ok=True)
    k_e = {name: twin.measure_contact_stiffness(cfg, scene, forces=(2.0, 4.0, 6.0, 8.0), settle_time=3.0)[0]
           for name, scene in SCENES.items() if any(s.scene == name for s in scenarios)}
    setup = Setup.build(cfg, ctrl)
    jobs = [Job(f"scenario{i}", "scenarios", spec(s, seed, params)) for i, s in enumerate(scenarios)]
    setups = {}
    for s in scenarios:  # the robot knows the foam layer it presses on (configured geometry)
        setups.setdefault(s.scene, setup.with_geometry(geometry_of_scene(SCENES[s.scene])))
    results = []
    for scene_name in dict.fromkeys(s.scene for s in scenarios):
        mine = [(j, s) for j, s in zip(jobs, scenarios) if s.scene == scene_name]
        results += list(zip([s for _, s in mine], run_jobs(setups[scene_name], [j for j, _ in mine], out, workers)))
    rows = []
    for s, r in sorted(results, key=lambda x: scenarios.index(x[0])):
        d = RunLog.load(out / r["log"]) if r["log"] else None
        w_n = float(np.sqrt(s.K_f * k_e[s.scene]))
        failed = set(r["failed_gates"])
        row = dict(scenario=s.name, environment=s.scene, k_e=k_e[s.scene], K_f=s.K_f, B_f=s.B_f, w_n=w_n,
                   zeta=s.B_f / (2 * w_n), ft_cutoff_hz=s.ft_cutoff_hz, status=r["status"], failure=r["failure"],
                   gates_failed=sorted(failed), expected_failed=sorted(s.expect_failed),
                   as_expected=failed == set(s.expect_failed), force=r["metrics"].get("force"))
        if d is not None:
            st = d.meta["static_truth"]
            row["payload_loop_gain"] = s.K_f * st["payload_mass"]
            row["contact_overshoot_pct"] = contact_overshoot_pct(d, d.meta, params.F_des)
            if s.F_step is not None:
                row["step"] = step_response(d, d.meta, "step up", s.F_step, params.F_des)
        rows.append(row)
        print(f"{s.name:44s} {s.scene:4s} k_e {k_e[s.scene]:8.0f}  w_n {w_n:6.1f}  zeta {row['zeta']:5.2f}  "
              f"{'all gates pass' if not failed else 'failed: ' + ', '.join(sorted(failed))}"
              f"{'' if row['as_expected'] else '  << NOT AS EXPECTED (expected ' + (', '.join(sorted(s.expect_failed)) or 'all pass') + ')'}",
              flush=True)
    (out / "scenarios.json").write_text(dumps(rows))
    return rows
