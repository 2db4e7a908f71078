"""Pictures of the twin: offscreen frames (MuJoCo Renderer; MUJOCO_GL=egl, or osmesa with Debian's
libosmesa6, chosen before mujoco is imported), the task picture task.png, and MuJoCo's interactive
viewer (`view`) where a display exists."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from hicgen.config import RobotConfig
from hicgen.sim import twin

DEFAULT_SIZE = (600, 800)  # height, width of one frame (px)


class NoRenderer(RuntimeError):
    """Offscreen rendering is unavailable; the message says why and what to set."""


_GL_USED = False  # a Renderer was made in this process (a GL context: forked children cannot use it)


def gl_in_use() -> bool:
    """Whether this process has made an offscreen GL context (hicgen.sim.replay then renders without fork)."""
    return _GL_USED


def offscreen_renderer(model: mujoco.MjModel, size=DEFAULT_SIZE) -> mujoco.Renderer:
    """A Renderer of `size` (height, width), or NoRenderer naming the GL backend that failed."""
    h, w = size
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), int(w))
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), int(h))
    global _GL_USED
    try:
        r = mujoco.Renderer(model, int(h), int(w))
        _GL_USED = True
        return r
    except Exception as exc:  # no GL backend
        raise NoRenderer(f"offscreen rendering unavailable with MUJOCO_GL={os.environ.get('MUJOCO_GL', '(unset)')}"
                         f" ({exc}); set MUJOCO_GL=egl, or MUJOCO_GL=osmesa with Debian's libosmesa6, "
                         "before Python imports mujoco") from exc


def object_qpos(scene: twin.SceneParams, object_ws) -> np.ndarray:
    """The object's planar-joint qpos (x, y displacement in ws, yaw) from its ws pose (x, y, z, yaw)."""
    o = np.asarray(object_ws, float)
    return np.array([o[0] - scene.object_xy_ws[0], o[1] - scene.object_xy_ws[1], o[3]])


def full_qpos(model: mujoco.MjModel, q, object_qpos_=None) -> np.ndarray:
    """qpos of the twin: robot joints q, object joints (default: where it starts)."""
    qpos = model.qpos0.copy()
    qpos[twin.joint_qpos_adr(model)] = q
    if object_qpos_ is not None:
        adr = model.jnt_qposadr[model.body_jntadr[twin.object_body_id(model)]]
        qpos[adr:adr + 3] = object_qpos_
    return qpos


def render_frames(model: mujoco.MjModel, qposes, camera: str | mujoco.MjvCamera = twin.EDGE_CAMERA,
                  size=DEFAULT_SIZE) -> list[np.ndarray]:
    """RGB frames (h, w, 3 uint8) of the twin at each qpos, from a named camera or an MjvCamera."""
    renderer = offscreen_renderer(model, size)
    data = mujoco.MjData(model)
    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0  # no frame markers
    try:
        out = []
        for qpos in qposes:
            data.qpos[:] = qpos
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=camera, scene_option=opt)
            out.append(renderer.render().copy())
        return out
    finally:
        renderer.close()


def task_picture(model: mujoco.MjModel, shots, path: Path, size=DEFAULT_SIZE, title: str = "") -> Path:
    """shots = [(caption, qpos), ...] rendered from the edge camera, in a grid of two columns, to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images = render_frames(model, [q for _, q in shots], size=size)
    cols = 2 if len(images) > 1 else 1
    rows = -(-len(images) // cols)
    h, w = size
    fig, axs = plt.subplots(rows, cols, figsize=(cols * w / 100, rows * h / 100 + 0.6), dpi=100, squeeze=False)
    for ax in axs.ravel():
        ax.axis("off")
    for ax, img, (caption, _) in zip(axs.ravel(), images, shots):
        ax.imshow(img)
        ax.set_title(caption, fontsize=13, pad=4)
    if title:
        fig.suptitle(title, fontsize=14)
    fig.tight_layout(h_pad=1.5)
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def render_snapshots(task, out: Path, phases=("approach", "press", "drag", "lift"), size=DEFAULT_SIZE) -> dict:
    """task.png from a run's qpos at the end of each phase (task.sim.snapshots); {'files': [...]} or {'note': why not}."""
    sim = task.sim
    shots = [(f"end of {p}", sim.snapshots[p]) for p in phases if p in sim.snapshots]
    if not shots:
        return {"files": [], "note": "no picture: the run ended before the approach"}
    try:
        path = task_picture(sim.model, shots, Path(out) / "task.png", size,
                            title=f"{sim.cfg.name}: drag to the table edge, seed {sim.p.seed}, {sim.p.control_hz:g} Hz control")
    except NoRenderer as exc:  # the rest of the demo stands
        return {"files": [], "note": f"no picture: {exc}"}
    return {"files": [path.name], "gl": os.environ.get("MUJOCO_GL", "")}


def has_display() -> bool:
    """A display the interactive viewer can open (X11 or Wayland on Linux; always on macOS/Windows)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def view(cfg: RobotConfig, scene: twin.SceneParams | None = None, q=None, duration: float | None = None) -> None:
    """MuJoCo's interactive viewer on the twin (robot-side gravcomp as configured, at q_home or q),
    stepped in real time with twin.physics_step and zero joint torque; drag bodies with the mouse
    (double-click, Ctrl + right drag). Returns when the window closes or after `duration` s.
    RuntimeError when there is no display (use `replay` for an offscreen video instead)."""
    if not has_display():
        raise RuntimeError("hicgen view: no display (DISPLAY and WAYLAND_DISPLAY are unset); run it on a desktop, "
                           "or render a run offscreen with `hicgen replay LOG --video out.mp4`")
    import mujoco.viewer

    model = twin.build_model(cfg, scene, robot_gravcomp=cfg.gravity_compensated_by_robot)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(twin.HOME_KEY).id)
    if q is not None:
        data.qpos[twin.joint_qpos_adr(model)] = q
    mujoco.mj_forward(model, data)
    start = time.perf_counter()
    with mujoco.viewer.launch_passive(model, data) as viewer:
        while viewer.is_running() and (duration is None or data.time < duration):
            twin.physics_step(model, data)
            viewer.sync()
            lag = data.time - (time.perf_counter() - start)
            if lag > 0:
                time.sleep(lag)
