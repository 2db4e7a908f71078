"""Phases as data: a task whose gates would select no samples, or whose outcomes point nowhere, is
refused when it is built; the one time scaling and the path blocks are consistent (x' = dx/dt)."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import ROOT
from hicgen import load_controller
from hicgen.tasks import drag_to_edge, guards, wipe
from hicgen.tasks.blocks import AxisMove, Circle, Line, PathMove, quintic
from hicgen.tasks.params import CalibrationParams, DragToEdgeParams, WipeParams
from hicgen.tasks.phases import NEXT, Phase, Task, TaskDefinitionError, goto
from hicgen.tasks.setup import Setup


@pytest.fixture(scope="module")
def built(cfg):
    setup = Setup.build(cfg, load_controller(ROOT / "generated/lwr4plus"))
    rt = setup.ctrl.runtime()
    p = DragToEdgeParams(calibration=CalibrationParams(poses=4))
    task, _ = drag_to_edge.build(setup, p, rt.params, np.random.default_rng(0), 1e-3)
    return setup, rt, task


def rebuild(task, phases):
    return Task(task.name, tuple(phases), task.gates, task.reactions, task.always, task.vars)


def test_every_gate_of_both_tasks_has_a_window_some_phase_carries(built):
    setup, rt, task = built
    w, _ = wipe.build(setup, WipeParams(calibration=CalibrationParams(enabled=False)), rt.params,
                      np.random.default_rng(0), 1e-3)
    for t in (task, w):
        carried = set().union(*(p.tags for p in t.all_phases))
        assert t.gates and all(g.window and g.window <= carried for g in t.gates)
    assert {g.name for g in w.gates} != {g.name for g in task.gates}  # the wipe has its own gates


def test_untagging_the_drag_phase_is_an_error_naming_the_gate(built):
    _, _, task = built
    phases = [dataclasses.replace(p, tags=p.tags - {"drag"}) if p.name == "drag" else p for p in task.phases]
    with pytest.raises(TaskDefinitionError, match=r"gate '\w+': tag\(s\) \['drag'\] of its window are carried by no phase"):
        rebuild(task, phases)


def test_renaming_a_phase_a_guard_jumps_to_is_an_error(built):
    _, _, task = built
    phases = [dataclasses.replace(p, name="ramp") if p.name == "press ramp" else p for p in task.phases]
    with pytest.raises(TaskDefinitionError, match=r"goto 'press ramp': no such phase"):
        rebuild(task, phases)


def test_a_misspelt_tag_and_an_empty_window_are_errors(built):
    _, _, task = built
    with pytest.raises(TaskDefinitionError, match="unknown tag"):
        dataclasses.replace(task.phases[-1], tags={"lfit"})
    with pytest.raises(TaskDefinitionError, match="empty window"):
        rebuild(dataclasses.replace(task, gates=(dataclasses.replace(task.gates[0], window=frozenset()),)), task.phases)


def test_the_run_log_phase_index_points_into_all_phases(built):
    _, _, task = built
    names = [p.name for p in task.all_phases]
    assert names[: len(task.phases)] == [p.name for p in task.phases] and "retreat" in names
    assert len(set(names)) == len(names)


def _ctx(**vars_):
    return SimpleNamespace(ref=np.full(24, np.nan), vars=vars_, dt=1e-3)


@pytest.mark.parametrize("T", [0.4, 1.0, 2.5])
def test_quintic_derivatives_are_time_derivatives_for_any_duration(T):
    """The old lift copied the quintic without dividing its rate by T: right only for T = 1."""
    t = np.linspace(0, T, 2001)
    s, sd, sdd = np.array([quintic(x, T) for x in t]).T
    assert s[0] == 0 and abs(s[-1] - 1) < 1e-15
    inner = slice(1, -1)  # central differences
    assert np.max(np.abs(np.gradient(s, t) - sd)[inner]) < 1e-4 * np.max(sd)
    assert np.max(np.abs(np.gradient(sd, t) - sdd)[inner]) < 1e-3 * np.max(np.abs(sdd))


def _trajectory(block, T, n=4001):
    ctx = _ctx()
    ctx.ref[:6] = [0.1, -0.2, 0.3, 0.0, 0.0, 0.0]
    tick = block.start(ctx)
    t = np.linspace(0, T, n)
    refs = []
    for x in t:
        r = np.zeros(24)
        tick(x, r)
        refs.append(r.copy())
    return t, np.array(refs)


@pytest.mark.parametrize("block,T", [(AxisMove(2, 0.05, 2.0), 2.0), (PathMove(Circle(0.05, np.pi / 2), 3.0), 3.0),
                                     (PathMove(Line((0.0, -0.1, 0.0)), 1.5), 1.5)])
def test_pose_blocks_give_consistent_velocity_and_acceleration(block, T):
    t, r = _trajectory(block, T)
    for i in range(3):
        assert np.max(np.abs(np.gradient(r[:, i], t) - r[:, 6 + i])) < 1e-4
        assert np.max(np.abs(np.gradient(r[:, 6 + i], t) - r[:, 12 + i])) < 1e-2
    assert np.allclose(r[0, :3], [0.1, -0.2, 0.3]) and np.allclose(r[-1, 6:18], 0.0, atol=1e-12)


def test_circle_closes_and_keeps_its_radius():
    c = Circle(0.05, np.pi / 2)
    p = np.array([c(u)[0] for u in np.linspace(0, 1, 101)])
    centre = np.array([0.0, -0.05, 0.0])  # at start_angle + pi from the start
    assert np.allclose(np.linalg.norm(p - centre, axis=1), 0.05) and np.allclose(p[-1], 0.0, atol=1e-15)


def test_contact_lost_needs_the_force_low_for_its_whole_duration():
    diag = SimpleNamespace(ws_F=np.zeros(3))
    ctx = SimpleNamespace(dt=1e-3, d=diag, normal_force=lambda: -diag.ws_F[2])
    pred = guards.contact_lost(5.0, 0.3, 0.02, NEXT).make(ctx)
    fired = []
    for k, N in enumerate([5.0] * 10 + [1.0] * 19 + [5.0] + [1.0] * 20):
        diag.ws_F[2] = -N
        fired.append(pred(k * 1e-3, None, ctx))
    assert not any(fired[:49]) and fired[49]  # 19 low samples, a recovery, then 20 in a row


def test_a_phase_needs_a_positive_timeout_and_a_tag():
    with pytest.raises(TaskDefinitionError, match="timeout"):
        Phase("x", None, 0.0, {"free"})
    with pytest.raises(TaskDefinitionError, match="no tag"):
        Phase("x", None, 1.0, set())
    with pytest.raises(TaskDefinitionError, match="target phase"):
        dataclasses.replace(goto("a"), target=None)
