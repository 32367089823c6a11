"""An MP4 of a MuJoCo run, rendered offscreen from the bodies' logged poses.

The frames are drawn after the run, from the slip log's qpos (every body's pose), by
``mujoco.Renderer`` through EGL (no display needed) and encoded to H.264 by the ffmpeg that
imageio-ffmpeg bundles. MuJoCo picks its OpenGL back end when it is first imported, which the
process running the simulation did long ago; so the rendering runs in a child started with the
``spawn`` start method (never a fork: a forked child of a process that has rendered hangs) with
``MUJOCO_GL=egl`` in its environment from its first instruction.

The camera looks at P_c (the mid body's origin) from ``outputs.video.camera`` and follows it.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class VideoResult:
    """What :func:`render_video` wrote.

    Attributes
    ----------
    path : Path
        The MP4.
    frames : int
        Frames written.
    fps : float
        Frames per second of video time.
    times_s : ndarray
        The simulated time of each frame, s.
    wall_s : float
        Time spent rendering and encoding, s.
    """

    path: Path
    frames: int
    fps: float
    times_s: np.ndarray
    wall_s: float


class VideoError(RuntimeError):
    """The video could not be rendered (no EGL, no encoder)."""


def frame_times(t_end: float, fps: float, playback_speed: float = 1.0) -> np.ndarray:
    """Simulated times of the frames, s: ``k playback_speed / fps`` for the
    ``round(t_end fps / playback_speed)`` frames of a run ending at ``t_end`` (s)."""
    n = max(1, round(t_end * fps / playback_speed))
    return np.arange(n) * (playback_speed / fps)


def frames_qpos(t_log, qpos_log, times) -> np.ndarray:
    """qpos at each frame time: the last logged row at or before it (a pose is never invented)."""
    t_log = np.asarray(t_log, float)
    i = np.searchsorted(t_log, np.asarray(times, float) + 1e-9, side="right") - 1
    return np.asarray(qpos_log)[np.clip(i, 0, len(t_log) - 1)]


def _render(xml, terrain, qpos, path, width, height, fps, camera, body, queue):
    """In the spawned child: render every qpos row and encode the MP4."""
    try:
        import imageio_ffmpeg
        import mujoco

        model = mujoco.MjModel.from_xml_string(xml)
        if terrain is not None:
            # the MJCF text declares a rough floor's height field empty: the drawing's terrain
            # writes its heights into the compiled model
            terrain.load_into(model)
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
        data = mujoco.MjData(model)
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.distance, cam.azimuth, cam.elevation = camera
        body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        writer = imageio_ffmpeg.write_frames(
            str(path),
            (width, height),
            fps=fps,
            codec="libx264",
            pix_fmt_out="yuv420p",
            quality=7,
            macro_block_size=16,
            ffmpeg_log_level="error",
            output_params=["-f", "mp4"],  # written under a temporary name without .mp4
        )
        writer.send(None)
        with mujoco.Renderer(model, height=height, width=width) as renderer:
            # a software renderer spends most of a frame on the shadow and reflection passes
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
            for q in qpos:
                data.qpos[:] = q
                mujoco.mj_forward(model, data)
                cam.lookat[:] = data.xpos[body_id]
                renderer.update_scene(data, camera=cam)
                writer.send(np.ascontiguousarray(renderer.render()))
        writer.close()
        queue.put(("ok", len(qpos)))
    except BaseException as exc:  # reported to the parent, which raises VideoError
        queue.put(("error", f"{type(exc).__name__}: {exc}"))


def render_video(drawing, t_log, qpos_log, path, spec, t_end: float | None = None) -> VideoResult:
    """Render a MuJoCo run's MP4.

    Parameters
    ----------
    drawing : SceneDrawing
        The scene (``plant.drawing()``): its MJCF text and its terrain, which writes a rough
        floor's heights into the compiled model (``terrain.load_into``).
    t_log : ndarray, shape (n,)
        Times of the logged poses, s.
    qpos_log : ndarray, shape (n, nq)
        MuJoCo's qpos at those times.
    path : str or Path
        The MP4 to write (written under a temporary name and renamed once complete).
    spec : VideoSpec
        ``outputs.video``.
    t_end : float, optional
        The run's end, s (default: the last logged time).

    Returns
    -------
    VideoResult

    Raises
    ------
    VideoError
        When the child could not render or encode (the message says why).
    """
    path = Path(path)
    t_end = float(t_log[-1]) if t_end is None else float(t_end)
    times = frame_times(t_end, spec.fps, spec.playback_speed)
    qpos = frames_qpos(t_log, qpos_log, times)
    tmp = path.with_name(path.name + ".tmp")
    camera = (spec.camera.distance_m, spec.camera.azimuth_deg, spec.camera.elevation_deg)
    ctx = multiprocessing.get_context("spawn")
    queue = ctx.Queue()
    args = (drawing.xml, drawing.terrain, qpos, tmp, spec.width, spec.height, spec.fps, camera, "mid", queue)
    saved = {k: os.environ.get(k) for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    os.environ["MUJOCO_GL"] = "egl"  # the child's environment is copied from here at its start
    os.environ["PYOPENGL_PLATFORM"] = "egl"
    t0 = time.perf_counter()
    try:
        proc = ctx.Process(target=_render, args=args, daemon=True)
        proc.start()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        status, detail = _wait(proc, queue)
    except BaseException:  # a signal: nothing half-encoded is left behind
        tmp.unlink(missing_ok=True)
        raise
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join(timeout=10)
    if status != "ok":
        tmp.unlink(missing_ok=True)
        raise VideoError(detail)
    tmp.replace(path)
    return VideoResult(path, int(detail), float(spec.fps), times, time.perf_counter() - t0)


def _wait(proc, queue):
    """The child's report, or why there is none (it died without one)."""
    import queue as queues

    while True:
        try:
            return queue.get(timeout=1.0)
        except queues.Empty:
            if not proc.is_alive():
                return "error", f"the rendering process exited with code {proc.exitcode} without a report"


__all__ = ["VideoError", "VideoResult", "frame_times", "frames_qpos", "render_video"]
