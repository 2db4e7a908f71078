"""Offscreen pictures of the task (MuJoCo Renderer; MUJOCO_GL=egl or osmesa with Debian's libosmesa6)."""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np


def render_snapshots(task, out: Path, phases=("approach", "press", "drag", "lift"), size=(480, 640)) -> dict:
    """One PNG per phase end, side by side in task.png; {'files': [...]} or {'note': why not}."""
    sim = task.sim
    shots = [(p, sim.snapshots[p]) for p in phases if p in sim.snapshots]
    if not shots:
        return {"files": [], "note": "no picture: the run ended before the approach"}
    try:
        renderer = mujoco.Renderer(sim.model, *size)
    except Exception as exc:  # no GL backend: say so, the rest of the demo stands
        return {"files": [], "note": f"no picture: offscreen rendering unavailable with MUJOCO_GL="
                                     f"{os.environ.get('MUJOCO_GL', '(unset)')}: {exc}"}
    cam = mujoco.MjvCamera()
    cam.lookat[:] = np.asarray(sim.cfg.frames.b_p_ws) + np.array([0.0, 0.0, 0.15])
    cam.distance, cam.azimuth, cam.elevation = 1.5, 120.0, -20.0
    data = mujoco.MjData(sim.model)
    images = []
    for _, qpos in shots:
        data.qpos[:] = qpos
        mujoco.mj_forward(sim.model, data)
        renderer.update_scene(data, camera=cam)
        images.append(renderer.render())
    renderer.close()
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, len(images), figsize=(4 * len(images), 3.3))
    for ax, img, (name, _) in zip(np.atleast_1d(axs), images, shots):
        ax.imshow(img)
        ax.set_title(f"end of {name}", fontsize=9)
        ax.axis("off")
    fig.tight_layout()
    path = Path(out) / "task.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return {"files": [path.name], "gl": os.environ.get("MUJOCO_GL", "")}
