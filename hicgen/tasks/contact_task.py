"""What every contact task shares around its own motion (drag_to_edge, wipe): the start pose and the
phases up to a steady press (calibration if enabled, approach over the object, re-tare, guarded
touch, press), then, after the task's own phases, the leave phases, the hardening, the reactions
and the gates common to contact tasks."""

from __future__ import annotations

import numpy as np

from hicgen.tasks import contact
from hicgen.tasks.gates import contact_task_gates
from hicgen.tasks.guards import fault_new
from hicgen.tasks.hardening import harden
from hicgen.tasks.phases import Phase, Task, hold


def begin(setup, p, rt_params: dict, rng: np.random.Generator, dt: float) -> tuple[np.ndarray, list[Phase]]:
    """(q0, phases): the start posture and the phases from it to the steady press on the object."""
    contact.check(p, rt_params)
    g = setup.geometry
    q0 = contact.start_pose(setup, p, rng)
    phases = contact.calibration_phases(setup, p, q0, rng, dt) if p.calibration.enabled else []
    z_s = g.object_top_z
    q_from = phases[-1].reference.q_target if phases else q0  # where the approach starts
    phases += contact.approach_phases(setup, p, np.r_[g.object_xy_ws, z_s + p.hover], q0, rng, q_from)
    return q0, phases + [contact.retare_phase(p)] + contact.touch_phases(p, z_s) + contact.press_phases(p)


def finish(name: str, setup, p, phases: list[Phase], rt_params: dict, window: str, gates=()) -> Task:
    """The task: `phases` (begin's and the task's own), then unload and lift, hardened; the shared
    reactions; the contact-task gates with `window` the tag of the task's own motion, plus `gates`."""
    phases = harden(phases + contact.leave_phases(p, rt_params), p)
    reactions = contact.reactions(p)
    tags = frozenset().union(*(ph.tags for ph in phases), *(ph.tags for r in reactions.values() for ph in r))
    gates = contact_task_gates(p, tags, window, p.calibration.enabled,
                               bool(setup.cfg.null_space.position_frame)) + tuple(gates)
    return Task(name, tuple(phases), gates, reactions, always=(fault_new(hold("controller_fault")),),
                vars={"attitude": setup.geometry.attitude(), "surface": "object"})
