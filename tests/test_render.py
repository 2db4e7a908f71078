"""Offscreen pictures and run videos render (in a subprocess: MUJOCO_GL must be set before mujoco is
imported), and the viewer says clearly when there is no display."""

from __future__ import annotations

import ctypes.util
import json
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from hicgen.config import load_robot_config
from hicgen.sim import render, twin
from tests.conftest import CONFIG, ROOT

GL = "osmesa" if ctypes.util.find_library("OSMesa") else "egl"  # as the Makefile chooses


def run_offscreen(code: str) -> dict:
    """Run `code` (which prints one JSON line last) with an offscreen GL backend."""
    env = {**os.environ, "MUJOCO_GL": GL}
    out = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])


def synthetic_log(path, n=600, dt=1e-3):
    """A 0.6 s log: q_home with a small joint motion, a force ramp, two phases, the object still."""
    cfg = load_robot_config(CONFIG)
    t = np.arange(n) * dt
    q = np.array(cfg.q_home) + 0.05 * np.sin(2 * np.pi * t)[:, None] * np.eye(7)[1]
    np.savez(path, t=t, q=q, F_contact=np.linspace(0, 5, n), object=np.zeros((n, 4)),
             F_des=np.c_[np.zeros((n, 2)), -np.linspace(0, 5, n)], phase=np.where(t < 0.3, "touch", "press"))
    return path


def test_task_picture_is_lit_and_shows_the_scene(tmp_path):
    r = run_offscreen(f"""
        import json, numpy as np
        from hicgen.config import load_robot_config
        from hicgen.sim import render, twin
        cfg = load_robot_config({str(CONFIG)!r})
        model = twin.build_model(cfg)
        q = render.full_qpos(model, cfg.q_home)
        img = render.render_frames(model, [q], size=(300, 400))[0]
        p = render.task_picture(model, [("a", q), ("b", q)], {str(tmp_path / 'task.png')!r}, size=(300, 400))
        print(json.dumps(dict(shape=img.shape, mean=float(img.mean()), dark=float((img.max(axis=2) < 20).mean()),
                              colours=int(len(np.unique(img.reshape(-1, 3)[::7], axis=0))), png=str(p))))
    """)
    assert r["shape"] == [300, 400, 3]
    assert r["mean"] > 60 and r["dark"] < 0.05  # lit, with sky and floor: not capsules on black
    assert r["colours"] > 200
    from PIL import Image

    assert Image.open(r["png"]).size == (800, 360)  # two 400 px columns, one 300 px row + title room


@pytest.mark.parametrize("suffix, workers, relative", [(".gif", None, False), (".mp4", 1, False), (".mp4", 3, False),
                                                       (".mp4", 2, True)])
def test_replay_writes_a_video_of_the_run(tmp_path, suffix, workers, relative):
    """Every frame in order, also when an .mp4 is rendered in parts by forked workers and joined (3 parts of
    6 frames: the cursor of the force strip moves right from frame to frame across the joins), and with a
    video path relative to the working directory (as `make demo` gives it)."""
    log = synthetic_log(tmp_path / "log.npz")
    video = tmp_path / f"run{suffix}"
    arg = os.path.relpath(video, ROOT) if relative else str(video)
    code = f"""
        import json
        from hicgen.config import load_robot_config
        from hicgen.sim.replay import replay
        try:
            r = replay(load_robot_config({str(CONFIG)!r}), {str(log)!r}, {arg!r}, fps=30, size=(240, 320),
                       workers={workers!r})
        except RuntimeError as exc:
            r = dict(error=str(exc))
        print(json.dumps(r))
    """
    r = run_offscreen(code)
    from hicgen.sim.replay import _bundled_ffmpeg

    if suffix == ".mp4" and shutil.which("ffmpeg") is None and _bundled_ffmpeg() is None:
        assert "ffmpeg" in r["error"]  # says what is missing instead of failing obscurely
        return
    assert r["frames"] == 18 and video.stat().st_size > 1000  # 0.6 s at 30 fps
    assert r["workers"] == (1 if workers is None else workers)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".replay-")]  # the parts are removed
    if suffix == ".gif":
        from PIL import Image

        im = Image.open(video)
        assert im.n_frames == 18 and im.size == (320, 240 + 190)
        return
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(video))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8).reshape(240 + 190, 320, 3) for f in reader]
    assert meta["size"] == (320, 240 + 190) and len(frames) == 18
    # the time cursor (a column drawn on the force strip) moves right on every frame: the parts are in order.
    # Where a frame's strip differs most from the strips' median (the background without the cursor) is its cursor.
    strip = np.array([f[240:, :, :] for f in frames], float)
    background = np.median(strip, axis=0)
    cursor = [int(np.argmax(np.abs(s - background).sum(axis=(0, 2)))) for s in strip]
    assert all(b > a for a, b in zip(cursor, cursor[1:])), cursor


def test_replay_workers_are_capped_at_the_frames_and_a_dying_worker_fails_the_replay(tmp_path):
    """More workers than frames: one per frame, every frame once. A worker that dies (a GL driver fault, the
    OOM killer) makes replay raise instead of waiting forever; no part is left behind."""
    log = synthetic_log(tmp_path / "log.npz", n=100)  # 0.1 s: 3 frames at 30 fps
    code = f"""
        import json, os
        from hicgen.config import load_robot_config
        from hicgen.sim import replay as rp
        cfg = load_robot_config({str(CONFIG)!r})
        r = rp.replay(cfg, {str(log)!r}, {str(tmp_path / 'capped.mp4')!r}, fps=30, size=(240, 320), workers=5)
        keep = rp._render_part
        def dies(frames, path):
            if frames[0] == 0:
                os._exit(3)
            keep(frames, path)
        rp._render_part = dies
        try:
            rp.replay(cfg, {str(log)!r}, {str(tmp_path / 'dead.mp4')!r}, fps=30, size=(240, 320), workers=3)
            err = None
        except Exception as exc:
            err = type(exc).__name__
        print(json.dumps(dict(workers=r["workers"], frames=r["frames"], err=err)))
    """
    r = run_offscreen(code)  # ffmpeg: imageio-ffmpeg's binary is a dependency (pyproject.toml)
    assert (r["workers"], r["frames"]) == (3, 3)
    import imageio_ffmpeg

    assert imageio_ffmpeg.count_frames_and_secs(str(tmp_path / "capped.mp4"))[0] == 3
    assert r["err"] == "BrokenProcessPool"
    assert not (tmp_path / "dead.mp4").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".replay-")]


def test_replay_renders_in_this_process_when_it_already_has_a_gl_context(tmp_path):
    """A GL context does not survive fork: after this process rendered, replay stays serial (and works)."""
    log = synthetic_log(tmp_path / "log.npz", n=200)
    r = run_offscreen(f"""
        import json
        from hicgen.config import load_robot_config
        from hicgen.sim import render, twin
        from hicgen.sim.replay import replay
        cfg = load_robot_config({str(CONFIG)!r})
        model = twin.build_model(cfg)
        render.render_frames(model, [render.full_qpos(model, cfg.q_home)], size=(120, 160))
        r = replay(cfg, {str(log)!r}, {str(tmp_path / 'v.mp4')!r}, fps=30, size=(240, 320), workers=2)
        print(json.dumps(dict(workers=r["workers"], frames=r["frames"], gl=render.gl_in_use())))
    """)
    assert r == dict(workers=1, frames=6, gl=True)
    assert (tmp_path / "v.mp4").stat().st_size > 1000


def test_replay_names_a_missing_log_array(tmp_path):
    from hicgen.sim.replay import load_log

    np.savez(tmp_path / "bad.npz", t=np.zeros(3))
    with pytest.raises(ValueError, match="no array 'q'"):
        load_log(tmp_path / "bad.npz")


def test_view_without_a_display_says_so(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    with pytest.raises(RuntimeError, match="no display"):
        render.view(load_robot_config(CONFIG))


def test_object_pose_round_trips_through_its_planar_joints():
    """render.object_qpos puts the object where the log says (ws x, y, yaw)."""
    import mujoco

    cfg = load_robot_config(CONFIG)
    scene = twin.SceneParams()
    model = twin.build_model(cfg, scene)
    data = mujoco.MjData(model)
    pose = np.array([0.08, -0.02, scene.object_size[2] / 2, 0.3])
    data.qpos[:] = render.full_qpos(model, cfg.q_home, render.object_qpos(scene, pose))
    mujoco.mj_forward(model, data)
    R = twin.b_R_ws(cfg)
    b = model.body(twin.OBJECT_BODY).id
    p = R.T @ (data.xpos[b] - np.array(cfg.frames.b_p_ws))
    m = R.T @ data.xmat[b].reshape(3, 3)
    np.testing.assert_allclose(np.r_[p, np.arctan2(m[1, 0], m[0, 0])], pose, atol=1e-12)


def test_a_broken_video_fails_the_demo_and_a_missing_tool_is_a_note(tmp_path, monkeypatch):
    """hicgen.cli._video: a missing GL backend or ffmpeg is a note (the demo passes on its gates); any other
    failure of the render (a bad log, a worker that dies, ffmpeg failing to join) is an error and
    `hicgen demo` exits 1 (demo_exit_code), with the summary still written by the caller."""
    from hicgen import cli
    from hicgen.config import load_robot_config
    from hicgen.sim import render, replay

    cfg = load_robot_config(CONFIG)
    np.savez(tmp_path / "bad.npz", t=np.zeros(3))  # no q
    bad = cli._video(cfg, tmp_path / "bad.npz", tmp_path / "v.mp4")
    assert "error" in bad and "no array 'q'" in bad["error"]
    assert cli.demo_exit_code({"passed": True, "video": bad}) == 1
    for exc in (render.NoRenderer("no GL"), replay.NoEncoder("no ffmpeg")):
        def raises(*a, _exc=exc, **k):
            raise _exc
        monkeypatch.setattr(replay, "replay", raises)
        note = cli._video(cfg, tmp_path / "bad.npz", tmp_path / "v.mp4")
        assert "note" in note and "error" not in note
        assert cli.demo_exit_code({"passed": True, "video": note}) == 0
    assert cli.demo_exit_code({"passed": False, "video": {"file": "task.mp4"}}) == 1
    assert cli.demo_exit_code({"passed": True}) == 0
