"""A run's video from its log: the twin posed at each frame's time (offscreen, the edge camera) above a
strip with the contact force over the whole run, a cursor at the frame's time and the phase name.

Encoders: .mp4 through Debian's ffmpeg (subprocess, libx264, yuv420p), .gif through Pillow (no
ffmpeg needed). An .mp4 is rendered in parallel over the cores (fork): each worker renders and encodes a
contiguous part of the frames, and ffmpeg joins the parts without re-encoding (the concat demuxer). The log is an npz with at least t (n) and q (n, n_joints); used when present:
the object pose `object` or `object_ws` (n, 4: x, y, z, yaw in ws), the true hand-object force
`F_contact` or `hand_object` (n), the reference `F_des` (n, 3), and the phase as `phase` (n strings)
or `phase_index` (n) with `phase_names`.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from hicgen.config import RobotConfig
from hicgen.sim import render, twin

STRIP_H = 190  # px of the force strip under the picture


def _first(log, *names):
    for n in names:
        if n in log:
            return np.asarray(log[n])
    return None


def load_log(log_path: str | Path) -> dict:
    """The arrays replay uses, by the names above: t, q, object_ws | None, force | None, F_des | None, phase."""
    with np.load(log_path, allow_pickle=False) as f:
        log = {k: f[k] for k in f.files}
    for need in ("t", "q"):
        if need not in log:
            raise ValueError(f"{log_path}: no array {need!r} in the run log (has {sorted(log)})")
    n = len(log["t"])
    if "phase_name" in log:  # hicgen.tasks.runlog: names per tick
        phase = np.asarray(log["phase_name"]).astype(str)
    elif "phase" in log and log["phase"].dtype.kind in "iu" and "phase_names" in log:
        phase = np.asarray(log["phase_names"]).astype(str)[np.asarray(log["phase"], int)]
    elif "phase" in log:
        phase = log["phase"].astype(str)
    elif "phase_index" in log and "phase_names" in log:
        phase = np.asarray(log["phase_names"]).astype(str)[np.asarray(log["phase_index"], int)]
    else:
        phase = np.full(n, "")
    return dict(t=np.asarray(log["t"], float), q=np.asarray(log["q"], float), object_ws=_first(log, "object", "object_ws"),
                force=_first(log, "F_contact", "hand_object"), F_des=_first(log, "F_des"), phase=phase)


def _strip(log: dict, width: int):
    """The force strip background (STRIP_H, width, 3) and its x pixel of time t, y pixels of the axes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(width / 100, STRIP_H / 100), dpi=100)
    ax = fig.add_axes([0.07, 0.25, 0.9, 0.68])
    t = log["t"]
    starts = np.flatnonzero(np.r_[True, log["phase"][1:] != log["phase"][:-1]])
    for i, a in enumerate(starts):  # light bands, one per phase
        b = starts[i + 1] if i + 1 < len(starts) else len(t) - 1
        if i % 2:
            ax.axvspan(t[a], t[b], color="0.9", lw=0)
    if log["force"] is not None:
        ax.plot(t, log["force"], color="tab:red", lw=1.2, label="true contact force hand-object (N)")
    if log["F_des"] is not None:
        ax.plot(t, np.abs(np.asarray(log["F_des"])[:, 2]), color="k", lw=0.8, ls="--", label="|F_des,z| (N)")
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t (s)", fontsize=8, labelpad=1)
    ax.tick_params(labelsize=7)
    ax.grid(alpha=0.3)
    if ax.lines:
        ax.legend(fontsize=7, loc="upper left", framealpha=0.8)
    fig.canvas.draw()
    img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    x0, x1 = ax.transData.transform([(t[0], 0.0), (t[-1], 0.0)])[:, 0]
    bbox = ax.get_window_extent()
    y_top, y_bottom = STRIP_H - bbox.y1, STRIP_H - bbox.y0
    plt.close(fig)
    return img, (x0, x1), (int(y_top), int(y_bottom))


def _label(img: np.ndarray, text: str) -> np.ndarray:
    """Phase, time and force written in the picture's top-left corner."""
    from PIL import Image, ImageDraw, ImageFont

    im = Image.fromarray(img)
    draw = ImageDraw.Draw(im)
    try:
        font = ImageFont.load_default(size=max(14, img.shape[0] // 28))
    except TypeError:  # Pillow without FreeType sizes
        font = ImageFont.load_default()
    x, y = 12, 10
    box = draw.textbbox((x, y), text, font=font)
    draw.rectangle((box[0] - 6, box[1] - 4, box[2] + 6, box[3] + 4), fill=(255, 255, 255))
    draw.text((x, y), text, fill=(0, 0, 0), font=font)
    return np.asarray(im)


class NoEncoder(RuntimeError):
    """No ffmpeg for an .mp4: the message says what to install (a missing tool, not a failed render)."""


def _require_ffmpeg(path: Path) -> str:
    ffmpeg = _ffmpeg()
    if ffmpeg is None:
        raise NoEncoder(f"{path}: writing .mp4 needs ffmpeg on PATH (Debian: apt-get install ffmpeg); "
                        "or give a .gif path")
    return ffmpeg


class _Encoder:
    """Frames (h, w, 3 uint8) to .mp4 (ffmpeg) or .gif (Pillow)."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]):
        self.path, self.fps, self.size = path, fps, size
        self.gif = path.suffix.lower() == ".gif"
        self.frames: list = []
        if not self.gif:
            ffmpeg = _require_ffmpeg(path)
            h, w = size
            self.proc = subprocess.Popen(
                [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
                 "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "23",
                 "-preset", "veryfast", "-movflags", "+faststart", str(path)],
                stdin=subprocess.PIPE, stderr=subprocess.PIPE)

    def write(self, frame: np.ndarray) -> None:
        if self.gif:
            from PIL import Image

            self.frames.append(Image.fromarray(frame).convert("P", palette=Image.Palette.ADAPTIVE, colors=128))
        else:
            self.proc.stdin.write(np.ascontiguousarray(frame).tobytes())

    def close(self) -> None:
        if self.gif:
            self.frames[0].save(self.path, save_all=True, append_images=self.frames[1:],
                                duration=round(1000 / self.fps), loop=0)
            return
        self.proc.stdin.close()
        err = self.proc.stderr.read().decode()
        if self.proc.wait() != 0:
            raise RuntimeError(f"{self.path}: ffmpeg failed: {err.strip()}")


def _ffmpeg() -> str | None:
    return shutil.which("ffmpeg") or _bundled_ffmpeg()


def _cores() -> int:
    """The cores this process may run on (affinity and cgroup cpusets), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def _bundled_ffmpeg() -> str | None:
    """The static ffmpeg of the imageio-ffmpeg wheel (a dependency), when the system has none."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # noqa: BLE001  (not installed, or no binary for this platform)
        return None


def replay(cfg: RobotConfig, log_path: str | Path, video_path: str | Path, scene: twin.SceneParams | None = None,
           fps: float = 30.0, size=(540, 960), speed: float = 1.0, camera: str = twin.EDGE_CAMERA,
           workers: int | None = None) -> dict:
    """Render the run in log_path (npz, see the module doc) to video_path (.mp4 or .gif) at `fps`
    frames per second of video, `speed` simulated seconds per video second. workers: processes for an .mp4
    (default: one per core, at most one per 60 frames; 1 = in this process). Returns
    {"video", "frames", "fps", "seconds_rendered", "render_s", "workers"}; NoRenderer without a GL backend,
    NoEncoder without ffmpeg for an .mp4; any other exception is a failed render."""
    global _JOB
    scene = scene or twin.SceneParams()
    log = load_log(log_path)
    h, w = (int(size[0]) // 2 * 2, int(size[1]) // 2 * 2)  # yuv420p wants even sizes
    model = twin.build_model(cfg, scene)
    model.vis.quality.shadowsize = 1024  # software GL: 2-3x faster than the stills' 2048
    t = log["t"]
    times = np.arange(t[0], t[-1] + 1e-9, speed / fps)
    idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    strip, (x0, x1), (y0, y1) = _strip(log, w)
    video_path = Path(video_path)
    wall = time.perf_counter()
    if workers is None:
        workers = min(_cores(), max(1, len(times) // 60))
    workers = max(1, min(int(workers), len(times)))  # no empty part
    if video_path.suffix.lower() == ".gif" or "fork" not in mp.get_all_start_methods() or render.gl_in_use():
        workers = 1  # a GL context does not survive fork: render here when this process has one
    if video_path.suffix.lower() != ".gif":
        _require_ffmpeg(video_path)  # say so once, before any worker starts
    _JOB = dict(model=model, scene=scene, log=log, times=times, idx=idx, strip=strip, x=(x0, x1), y=(y0, y1),
                size=(h, w), fps=fps, camera=camera, t=t)
    try:
        if workers <= 1:
            _render_part(np.arange(len(times)), video_path)
        else:
            with tempfile.TemporaryDirectory(prefix=".replay-", dir=video_path.parent) as tmp:
                parts = [Path(tmp) / f"part{i}.mp4" for i in range(workers)]
                chunks = np.array_split(np.arange(len(times)), workers)
                # a worker that dies (a GL driver fault, the OOM killer) raises BrokenProcessPool here, not a hang
                with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as pool:
                    list(pool.map(_render_part, chunks, parts))
                _concat(parts, video_path)
    finally:
        _JOB = None
    return dict(video=str(video_path), frames=len(times), fps=fps, seconds_rendered=float(t[-1] - t[0]),
                render_s=time.perf_counter() - wall, workers=workers)


_JOB: dict | None = None  # the replay being rendered (set before the workers fork: inherited, not pickled)


def _render_part(frames: np.ndarray, path: Path) -> None:
    """Frames `frames` of the current replay (_JOB) encoded to `path`."""
    j = _JOB
    model, log, scene, (h, w), t = j["model"], j["log"], j["scene"], j["size"], j["t"]
    (x0, x1), (y0, y1) = j["x"], j["y"]
    import mujoco

    enc = _Encoder(path, j["fps"], (h + STRIP_H, w))
    try:
        renderer = render.offscreen_renderer(model, (h, w))
    except BaseException:
        enc.close()
        raise
    data = mujoco.MjData(model)
    opt = mujoco.MjvOption()
    opt.sitegroup[:] = 0
    try:
        for f in frames:
            tk, k = j["times"][f], j["idx"][f]
            obj = None if log["object_ws"] is None else render.object_qpos(scene, log["object_ws"][k])
            data.qpos[:] = render.full_qpos(model, log["q"][k], obj)
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=j["camera"], scene_option=opt)
            text = f"{log['phase'][k] or '-'}   t = {tk:5.2f} s"
            if log["force"] is not None:
                text += f"   F = {log['force'][k]:5.2f} N"
            frame = np.concatenate([_label(renderer.render(), text), j["strip"]], axis=0)
            x = int(round(x0 + (tk - t[0]) / max(t[-1] - t[0], 1e-12) * (x1 - x0)))
            frame[h + y0:h + y1, max(0, x - 1):x + 1] = (30, 30, 200)
            enc.write(frame)
    finally:
        renderer.close()
        enc.close()


def _concat(parts: list[Path], out: Path) -> None:
    """The .mp4 parts joined into `out` without re-encoding (same encoder settings: the concat demuxer)."""
    ffmpeg = _require_ffmpeg(out)
    listing = parts[0].parent / "parts.txt"
    quoted = (str(p.resolve()).replace("'", "'\\''") for p in parts)  # the concat syntax's quoting of '
    listing.write_text("".join(f"file '{q}'\n" for q in quoted))  # absolute: ffmpeg reads them relative to the listing
    r = subprocess.run([ffmpeg, "-y", "-loglevel", "error", "-f", "concat", "-safe", "0", "-i", str(listing),
                        "-c", "copy", "-movflags", "+faststart", str(out)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{out}: ffmpeg could not join the rendered parts: {r.stderr.strip()}")
