"""The seed's task: calibration -> approach -> re-tare -> guarded touch -> press -> drag the thin object
along +x_ws until it overhangs the table edge -> unload -> lift. The drag distance comes from the
configured geometry (where the object was placed, the table edge), never from the simulator."""

from __future__ import annotations

import numpy as np

from hicgen.tasks import contact
from hicgen.tasks.hardening import harden
from hicgen.tasks.blocks import FORCE_Z, AxisMove, Hic, Press
from hicgen.tasks.gates import Gate, contact_task_gates, overhang_m
from hicgen.tasks.guards import fault_new
from hicgen.tasks.params import DragToEdgeParams
from hicgen.tasks.phases import Phase, Task, hold


def drag_distance(geometry, p: DragToEdgeParams) -> float:
    """x distance (m) that puts the object's far edge overhang + margin past the table edge."""
    far_edge = geometry.object_xy_ws[0] + geometry.object_size[0] / 2
    return geometry.table_edge_x_ws + p.overhang - far_edge + p.drag_margin


def build(setup, p: DragToEdgeParams, rt_params: dict, rng: np.random.Generator, dt: float) -> tuple[Task, np.ndarray]:
    """(task, q0): the phase list planned from the configured geometry, and the start posture."""
    contact.check(p, rt_params)
    g = setup.geometry
    q0 = contact.start_pose(setup, p, rng)
    phases = contact.calibration_phases(setup, p, q0, rng, dt) if p.calibration.enabled else []
    z_s = g.object_top_z
    q_from = phases[-1].reference.q_target if phases else q0  # where the approach starts
    phases += contact.approach_phases(setup, p, np.r_[g.object_xy_ws, z_s + p.hover], q0, rng, q_from)
    phases += [contact.retare_phase(p)] + contact.touch_phases(p, z_s) + contact.press_phases(p)
    distance = drag_distance(g, p)

    def note(ctx):
        ctx.results["drag"] = dict(distance=distance)

    phases += [Phase("drag", Hic(AxisMove(0, distance, p.drag_time), Press(p.F_des), FORCE_Z),
                     p.drag_time + p.drag_settle, {"contact", "drag", "steady"}, guards=(contact.lost(p),),
                     on_enter=(note,))]
    phases = harden(phases + contact.leave_phases(p, rt_params), p)
    reactions = contact.reactions(p)
    tags = frozenset().union(*(ph.tags for ph in phases), *(ph.tags for r in reactions.values() for ph in r))
    gates = contact_task_gates(p, tags, "drag", p.calibration.enabled, bool(setup.cfg.null_space.position_frame))
    gates += (Gate("overhang_m", {"drag"}, overhang_m, p.overhang, bound="min", unit="m",
                   doc="true far edge of the object past the true table edge after the drag"),)
    return Task("drag_to_edge", tuple(phases), gates, reactions, always=(fault_new(hold("controller_fault")),),
                vars={"attitude": g.attitude(), "surface": "object"}), q0
