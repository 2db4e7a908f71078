"""A second contact task (issue 13): wipe the table with the thin object as the cloth: press it at
constant force and move it along a path on the table (a circle, or a line out and back), so the hand
feels the object's Coulomb friction on the table turning with the motion, then lift. Same shared
phases and runner as drag_to_edge, its own gates. (The bare table is no wiping surface in this twin:
the pad-table soft contact is ~50x stiffer than the pad-object one and sticks while sliding, so
normal force builds up to 100+ N for any K_f, B_f tried; the cloth slides through the object's planar
joints with dry friction, which is smooth.)"""

from __future__ import annotations

import numpy as np

from hicgen.tasks import contact, contact_task
from hicgen.tasks.blocks import FORCE_Z, Circle, Hic, Line, PathMove, Press
from hicgen.tasks.params import WipeParams
from hicgen.tasks.phases import Phase, Task


def path_phases(p: WipeParams, geometry) -> list[Phase]:
    """The wipe phases, starting where the hand touched (the object centre)."""
    r, T, tags = geometry.wipe_radius, p.wipe_time, {"contact", "wipe", "steady"}
    if p.path == "circle":  # centre wipe_radius toward -y_ws of the start, counter-clockwise
        moves = [("wipe", Circle(r, np.pi / 2, p.wipe_turns), T * abs(p.wipe_turns))]
    elif p.path == "line":  # along -y_ws and back
        moves = [("wipe out", Line((0.0, -p.line_length, 0.0)), T), ("wipe back", Line((0.0, p.line_length, 0.0)), T)]
    else:
        raise ValueError(f"task param path must be 'circle' or 'line', got {p.path!r}")
    last = len(moves) - 1
    return [Phase(name, Hic(PathMove(path, dur), Press(p.F_des), FORCE_Z), dur + (p.wipe_settle if i == last else 0.0),
                  tags, guards=(contact.lost(p),)) for i, (name, path, dur) in enumerate(moves)]


def build(setup, p: WipeParams, rt_params: dict, rng: np.random.Generator, dt: float) -> tuple[Task, np.ndarray]:
    q0, phases = contact_task.begin(setup, p, rt_params, rng, dt)
    return contact_task.finish("wipe", setup, p, phases + path_phases(p, setup.geometry), rt_params, "wipe"), q0
