"""The seed's force-control scenarios, with its gains, on two environments: the twin's finger pad
(k_e = 1.47e4 N/m) and the seed's foam (k_e ~ 5e2 N/m). Closed-loop z dynamics of direct force
control on a spring k_e: z'' + B_f z' + K_f k_e z = ..., so w_n = sqrt(K_f k_e), zeta = B_f / (2 w_n).

Scenarios (seed slides "Results - Force regulation"): contact phase (K_f in {2, 3}, B_f = 25),
force set-point step (K_f = 3, B_f = 45), dragging with force regulation (K_f = 3, B_f = 45), each
run through the whole task (approach, touch, press, drag, lift) so the gates apply; and the gains
this project designed for the pad (zeta = 0.7)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from hicgen.config import RobotConfig
from hicgen.controller import Controller
from hicgen.sim import twin
from hicgen.sim.demo import _jsonable, run_seed
from hicgen.sim.loop import LoopParams
from hicgen.sim.scenarios import TaskParams

QUICK = TaskParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=1.0, drag_time=3.0)

SCENARIOS = (
    # name, scene, K_f, B_f, force step, F/T low-pass (Hz)
    ("contact K_f=2 B_f=25", "foam", 2.0, 25.0, None, 0.0),
    ("contact K_f=2 B_f=25 + 30 Hz F/T filter", "foam", 2.0, 25.0, None, 30.0),
    ("contact K_f=3 B_f=25 + 30 Hz F/T filter", "foam", 3.0, 25.0, None, 30.0),
    ("set-point step K_f=3 B_f=45 + 30 Hz filter", "foam", 3.0, 45.0, 8.0, 30.0),
    ("drag K_f=3 B_f=45 + 30 Hz F/T filter", "foam", 3.0, 45.0, None, 30.0),
    ("seed gains on the pad K_f=3 B_f=45 + filter", "pad", 3.0, 45.0, None, 30.0),
    ("designed for the pad K_f=0.07 B_f=45", "pad", 0.07, 45.0, 8.0, 0.0),
)
SCENES = {"pad": twin.SceneParams(), "foam": twin.FOAM}


def step_response(a, phases, name: str, F_target: float, F_from: float) -> dict:
    """Overshoot (% of the step) and 2 % settling time of the true contact force after a set-point step."""
    p = next(p for p in phases if p["name"] == name)
    m = (a["t"] >= p["t_start"]) & (a["t"] < p["t_end"])
    t, F = a["t"][m] - p["t_start"], a["F_contact"][m]
    step = F_target - F_from
    over = 100 * max(0.0, (F - F_target).max() if step > 0 else (F_target - F).min()) / abs(step)
    outside = np.abs(F - F_target) > 0.02 * abs(F_target)
    settle = float(t[np.where(outside)[0][-1]]) if outside.any() else 0.0
    return {"overshoot_pct": float(over), "settling_2pct_s": settle if settle < t[-1] - 1e-9 else float("inf")}


def run(cfg: RobotConfig, ctrl: Controller, out: Path | None = None, seed: int = 0) -> list[dict]:
    k_e = {name: twin.measure_contact_stiffness(cfg, scene, forces=(2.0, 4.0, 6.0, 8.0), settle_time=3.0)[0]
           for name, scene in SCENES.items()}
    rows = []
    for name, scene_name, K_f, B_f, F_step, cutoff in SCENARIOS:
        task = dataclasses.replace(QUICK, F_step=F_step)
        loop = LoopParams(scene=SCENES[scene_name],
                          controller={"K_f": [K_f] * 3, "B_f": [B_f] * 3, "ft_cutoff_hz": [cutoff]})
        t, metrics, gates, error = run_seed(cfg, ctrl, seed, task, loop, calibrate=False)
        w_n = float(np.sqrt(K_f * k_e[scene_name]))
        row = dict(scenario=name, environment=scene_name, k_e=k_e[scene_name], K_f=K_f, B_f=B_f, w_n=w_n,
                   ft_cutoff_hz=cutoff, payload_loop_gain=K_f * t.payload_truth()[0],
                   zeta=B_f / (2 * w_n), gates_failed=[g for g, v in gates.items() if not v["pass"]],
                   force=metrics.get("force"), error=error)
        a = t.sim.arrays()
        if any(p["name"] == "touch" for p in t.sim.phases):
            row["contact"] = step_response(a, t.sim.phases, "touch", task.F_des, 0.0)
        if F_step is not None and any(p["name"] == "step up" for p in t.sim.phases):
            row["step"] = step_response(a, t.sim.phases, "step up", F_step, task.F_des)
        rows.append(row)
        print(f"{name:40s} {scene_name:4s} k_e {k_e[scene_name]:8.0f}  w_n {w_n:6.1f}  zeta {row['zeta']:5.2f}  "
              f"{'all gates pass' if not row['gates_failed'] else 'FAILED: ' + ', '.join(row['gates_failed'])}")
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "scenarios.json").write_text(json.dumps(_jsonable(rows), indent=2) + "\n")
    return rows
