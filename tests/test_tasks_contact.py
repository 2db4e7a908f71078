"""A contact task that tolerates the real world (issue 10): the guarded touch finds a table that is 1 cm
higher or lower than configured, losing contact during the drag ends in a retreat with the named
failure, the re-tare absorbs an F/T bias drift, and the wipe task passes its own gates."""

import dataclasses

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.sim import twin
from hicgen.sim.perturb import Perturbation
from hicgen.sim.plant import Measurement, PlantParams
from hicgen.tasks.experiment import RunSpec, run_one
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams, WipeParams
from hicgen.tasks.setup import Setup

NO_CAL = CalibrationParams(enabled=False)
QUICK = DragToEdgeParams(approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.4, drag_time=2.5,
                         calibration=NO_CAL)


class ShiftSupport(Perturbation):
    """The true table and object dz along z_ws from where the configuration says, from the reset or
    from time `at` on (the controller is not told)."""

    def __init__(self, dz: float, at: float | None = None):
        self.dz, self.at = dz, at

    def _shift(self, plant):
        up = plant.ws_R_b[2]  # z_ws in base axes
        plant.model.geom_pos[plant.model.geom(twin.TABLE_GEOM).id] += self.dz * up
        plant.model.body_pos[plant.obj] += self.dz * up
        self.done = True

    def on_reset(self, plant):
        self.done = False
        if self.at is None:
            self._shift(plant)

    def on_apply(self, plant, tau):
        if not self.done and self.at is not None and plant.t >= self.at:
            self._shift(plant)
        return tau


@pytest.fixture(scope="module")
def setup(cfg):
    return Setup.build(cfg, load_controller(ROOT / "generated/lwr4plus"))


def failed(o):
    return {k: g for k, g in o.gates.items() if not g["pass"]}


@pytest.mark.parametrize("dz", [0.01, -0.01])
def test_guarded_touch_finds_a_table_1_cm_off_its_configured_height(setup, dz):
    o = run_one(setup, RunSpec(params=QUICK, plant=PlantParams(perturbations=(ShiftSupport(dz),))))
    assert o.view.static["table_top_z_ws"] == pytest.approx(dz)
    ended = {r.name: r.ended_by for r in o.result.records}
    assert ended["touch"] == "touch_force", ended
    assert o.metrics["touch"]["z_measured"] == pytest.approx(setup.geometry.object_top_z + dz, abs=1e-3)
    assert not failed(o), failed(o)


def test_no_surface_within_the_overtravel_retreats_with_no_contact(setup):
    """Table 4 cm lower than configured (beyond touch_overtravel): the guarded descent ends on its
    timeout, the outcome is a retreat and the failure is named."""
    o = run_one(setup, RunSpec(params=QUICK, plant=PlantParams(perturbations=(ShiftSupport(-0.04),))))
    assert (o.result.status, o.result.failure) == ("retreated", "no_contact")
    assert [r.name for r in o.result.records][-2:] == ["touch", "retreat"]
    assert o.metrics["peak_force_N"] == 0.0


def test_no_force_reference_in_the_air(setup):
    """Until the touch guard fires, z is position-controlled with F_des = 0 (issue 8: the force reference
    used to ramp from 17 s, the contact came at 18.3 s)."""
    o = run_one(setup, RunSpec(params=QUICK, plant=PlantParams(perturbations=(ShiftSupport(-0.01),))))
    log = o.result.log.arrays()
    touch = next(r for r in o.result.records if r.name == "touch")
    air = log.t < touch.t_end
    assert np.all(np.nan_to_num(log.F_des[air]) == 0.0) and np.all(np.nan_to_num(log.s_des[air]) == 0.0)
    assert log.F_hand_object[air][:-1].max() < 3.0  # no impact before the guard fired


def test_contact_lost_during_the_drag_retreats_with_the_named_failure(setup):
    probe = run_one(setup, RunSpec(params=QUICK))
    drag = next(r for r in probe.result.records if r.name == "drag")
    drop = ShiftSupport(-0.02, at=drag.t_start + 1.0)  # table and object fall away mid-drag
    o = run_one(setup, RunSpec(params=QUICK, plant=PlantParams(perturbations=(drop,))))
    assert o.result.status == "retreated" and o.result.failure == "contact_lost"
    recs = {r.name: r for r in o.result.records}
    assert recs["drag"].ended_by == "contact_lost" and recs["drag"].t_end < drag.t_start + 1.2
    assert recs["retreat"].ended_by == "timeout" and o.result.records[-1].name == "retreat"
    log = o.result.log.arrays()
    ws_z = o.view.ws_p_E()[:, 2]
    assert ws_z[-1] > ws_z[log.phase == recs["retreat"].index][0] + 0.9 * QUICK.retreat_height
    assert not o.gates["task_completed"]["pass"] and o.gates["force_max_over_damage_limit"]["pass"]


class BiasOffset(Perturbation):
    """The F/T force bias has moved by `offset` (N, S axes) since the payload calibration (drift)."""

    def __init__(self, offset):
        self.offset = np.r_[offset, 0.0, 0.0, 0.0]

    def on_measure(self, plant, m):
        return Measurement(m.t, m.q, m.w_meas + self.offset)


def test_the_re_tare_absorbs_a_force_bias_drift(setup):
    """0.5 N of bias drift on each force axis since the calibration: with the re-tare in the air the
    force gates pass; without it the steady force error fails (~10 % of F_des)."""
    drift = PlantParams(perturbations=(BiasOffset([0.5, -0.5, 0.5]),))
    with_retare = run_one(setup, RunSpec(params=QUICK, plant=drift))
    assert not failed(with_retare), failed(with_retare)
    from hicgen.tasks import experiment

    def no_retare(setup_, p, rt_params, rng, dt):
        task, q0 = experiment.drag_to_edge.build(setup_, p, rt_params, rng, dt)
        phases = tuple(dataclasses.replace(ph, on_exit=()) if ph.name == "retare" else ph for ph in task.phases)
        return dataclasses.replace(task, phases=phases), q0

    mp = pytest.MonkeyPatch()
    mp.setitem(experiment.TASKS, "drag_to_edge", no_retare)
    try:
        without = run_one(setup, RunSpec(params=QUICK, plant=drift))
    finally:
        mp.undo()
    assert not without.gates["force_error_median_pct"]["pass"]


@pytest.mark.parametrize("path", ["circle", "line"])
def test_the_wipe_task_passes_its_gates(setup, path):
    p = WipeParams(path=path, approach_time=2.0, descend_time=0.6, press_time=0.6, hold_time=0.3, wipe_time=3.0,
                   calibration=NO_CAL)
    o = run_one(setup, RunSpec(task="wipe", params=p, seed=4))
    assert o.result.status == "completed" and not failed(o), failed(o)
    assert "wipe_impedance_deviation_mm" in o.gates and "overhang_m" not in o.gates
    obj = o.result.log.arrays().object_ws
    assert np.ptp(obj[:, 1]) > (0.09 if path == "circle" else 0.09)  # the cloth went around the path
