"""The seed's task: calibration -> approach -> re-tare -> guarded touch -> press -> drag the thin object
along +x_ws until it overhangs the table edge -> unload -> lift. The drag distance comes from the
configured geometry (where the object was placed, the table edge), never from the simulator."""

from __future__ import annotations

import numpy as np

from hicgen.tasks import contact, contact_task
from hicgen.tasks.blocks import FORCE_Z, AxisMove, Hic, Press
from hicgen.tasks.gates import Gate, overhang_m
from hicgen.tasks.params import DragToEdgeParams
from hicgen.tasks.phases import Phase, Task


def drag_distance(geometry, p: DragToEdgeParams) -> float:
    """x distance (m) that puts the object's far edge overhang + margin past the table edge."""
    far_edge = geometry.object_xy_ws[0] + geometry.object_size[0] / 2
    return geometry.table_edge_x_ws + p.overhang - far_edge + p.drag_margin


def build(setup, p: DragToEdgeParams, rt_params: dict, rng: np.random.Generator, dt: float) -> tuple[Task, np.ndarray]:
    """(task, q0): the phase list planned from the configured geometry, and the start posture."""
    q0, phases = contact_task.begin(setup, p, rt_params, rng, dt)
    distance = drag_distance(setup.geometry, p)

    def note(ctx):
        ctx.results["drag"] = dict(distance=distance)

    phases += [Phase("drag", Hic(AxisMove(0, distance, p.drag_time), Press(p.F_des), FORCE_Z),
                     p.drag_time + p.drag_settle, {"contact", "drag", "steady"}, guards=(contact.lost(p),),
                     on_enter=(note,))]
    overhang = Gate("overhang_m", {"drag"}, overhang_m, p.overhang, bound="min", unit="m",
                    doc="true far edge of the object past the true table edge after the drag")
    return contact_task.finish("drag_to_edge", setup, p, phases, rt_params, "drag", (overhang,)), q0
