"""One experiment: a task planned on the robot's knowledge, run on the twin plant with a controller
runtime, then judged by its gates from ground truth; never raises for a failure of the run itself."""

from __future__ import annotations

import dataclasses
import json
import math
import time
import traceback
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hicgen.sim.plant import PlantParams, TwinPlant
from hicgen.tasks import drag_to_edge, wipe
from hicgen.tasks.gates import RunView, evaluate
from hicgen.tasks.params import DragToEdgeParams
from hicgen.tasks.runner import RunResult, Runner

TASKS: dict[str, Callable] = {"drag_to_edge": drag_to_edge.build, "wipe": wipe.build}


@dataclasses.dataclass(frozen=True)
class RunSpec:
    task: str = "drag_to_edge"
    params: Any = DragToEdgeParams()
    plant: PlantParams = PlantParams()
    controller: dict = dataclasses.field(default_factory=dict)  # runtime parameter overrides
    seed: int = 0                                               # sensor noise and planning randomness


@dataclasses.dataclass
class RunOutcome:
    spec: RunSpec
    task: Any                      # phases.Task (None if planning failed)
    result: RunResult | None
    view: RunView | None
    gates: dict
    metrics: dict
    plant: TwinPlant | None = None

    @property
    def passed(self) -> bool:
        return bool(self.gates) and all(g["pass"] for g in self.gates.values())

    @property
    def failed_gates(self) -> list[str]:
        return [k for k, g in self.gates.items() if not g["pass"]]

    def save_log(self, path: str | Path) -> Path | None:
        if self.result is None:
            return None
        meta = jsonable(dict(task=self.spec.task, seed=self.spec.seed, control_hz=self.spec.plant.control_hz,
                             status=self.result.status, failure=self.result.failure,
                             phases=[dataclasses.asdict(r) for r in self.result.records], gates=self.gates,
                             results=self.result.results, static_truth=self.view.static if self.view else {},
                             params=self.spec.params, controller=self.view.controller if self.view else {},
                             scene=self.spec.plant.scene, sensor=self.spec.plant.sensor,
                             snapshots=self.result.snapshots, surface=self.task.vars.get("surface"),
                             ws_R_b=self.view.ws.b_R_ws.T if self.view else None,
                             b_p_ws=self.view.ws.b_p_ws if self.view else None,
                             gate_windows={k: g.get("window", []) for k, g in self.gates.items()}))
        return self.result.log.save(path, [p.name for p in self.task.all_phases], meta)


def run_one(setup, spec: RunSpec, progress: Callable | None = None) -> RunOutcome:
    """Plan, run, judge. Planning errors and exceptions end in a failed outcome that says why."""
    wall = time.perf_counter()
    plant_params = dataclasses.replace(spec.plant, seed=spec.seed)
    plant = TwinPlant(setup.cfg, plant_params)
    rt = setup.ctrl.runtime({**setup.params, **spec.controller, "dt": [plant.control_dt]})
    if rt.status:
        raise ValueError(f"controller init failed with {spec.controller}: {setup.ctrl.decode_status(rt.status)}")
    try:
        task, q0 = TASKS[spec.task](setup, spec.params, rt.params, np.random.default_rng(10_000 + spec.seed),
                                    plant.control_dt)
    except Exception:
        err = traceback.format_exc(limit=4)
        gate = {"value": 0.0, "limit": 1.0, "bound": "min", "unit": "1", "window": [], "samples": 0, "pass": False,
                "note": err.strip().splitlines()[-1]}
        return RunOutcome(spec, None, None, None, {"task_planned": gate}, dict(status="error", error=err), plant)
    if not spec.params.calibration.enabled and "theta_ft" not in spec.controller:  # the twin's true payload
        plant.reset(q0)
        s = plant.static_truth()
        rt.set_params(theta_ft=np.r_[s["payload_mass"], s["payload_mass"] * s["payload_com"], s["sensor_bias"]])
    params0 = {k: np.array(v, float) for k, v in rt.params.items()}
    result = Runner(plant, rt, task, spec.params, setup, progress).run(q0)
    view = RunView(result.log.arrays(), task, result.records, result.results, plant.static_truth(), spec.params,
                   params0, setup.ws, result.status, result.failure)
    gates = evaluate(task.gates, view)
    if result.error:
        gates["no_exception"] = {"value": 1.0, "limit": 0.0, "bound": "max", "unit": "1", "window": [], "samples": 0,
                                 "pass": False, "note": result.error.strip().splitlines()[-1]}
    metrics = run_metrics(view, result)
    metrics["wall_time_total_s"] = time.perf_counter() - wall
    return RunOutcome(spec, task, result, view, gates, metrics, plant)


def run_metrics(v: RunView, r: RunResult) -> dict:
    """Numbers beside the gates (truth unless named otherwise)."""
    a = v.log
    m = dict(status=r.status, failure=r.failure, sim_time_s=r.sim_time, wall_time_s=r.wall_time,
             realtime_factor=r.realtime_factor, phases=[dataclasses.asdict(x) for x in r.records])
    if r.error:
        m["error"] = r.error
    res = dict(r.results)
    if "calibration" in res:
        c = res["calibration"]
        m["calibration"] = dict(c, mass_true=v.static["payload_mass"], com_true=v.static["payload_com"],
                                bias_true=v.static["sensor_bias"])
    for k in ("approach_target", "touch", "retare", "drag"):
        if k in res:
            m[k] = res[k]
    steady = v.mask({"steady"}) if any("steady" in p.tags for p in v.task.all_phases) else np.zeros(len(a), bool)
    if steady.any():
        from hicgen.tasks.gates import surface_force

        F = surface_force(v)[steady]
        m["force"] = dict(steady_mean_N=float(F.mean()), steady_min_N=float(F.min()), steady_max_N=float(F.max()))
    if len(a):
        m["peak_force_N"] = float(np.max(np.maximum(a.F_hand_object, a.F_hand_table)))
        m["torque_max_over_limit"] = float(np.max(np.abs(a.tau) / np.abs(v.controller["tau_max"])))
        m["status_warnings"] = int(np.bitwise_or.reduce(a.status))
    return m


def jsonable(x):
    """Plain JSON types; non-finite floats become None (summary.json and scenarios.json are strict JSON)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return jsonable(dataclasses.asdict(x))
    return x


def dumps(x) -> str:
    return json.dumps(jsonable(x), indent=2, allow_nan=False) + "\n"
