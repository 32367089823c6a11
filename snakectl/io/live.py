"""A scenario live in MuJoCo's own viewer, with the controller in the loop.

``snakectl view SCENARIO`` runs the scenario's closed loop on the MuJoCo plant and shows every
physics state in ``mujoco.viewer.launch_passive``, paced to real time times ``--speed``. The
loop is the run's own (:func:`snakectl.io.run.simulate_scenario`): the plant is wrapped so that
each control period, once stepped, is drawn, and the loop takes its Python form (the compiled
one never returns to Python between instants). Closing the window stops the run. Nothing is
written: a recording is what ``snakectl run`` is for.

The passive viewer needs a display (X11 or Wayland). Without one, :func:`display_problem` says
so, and the command points to the recording and to rerun's web viewer.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

#: Frames drawn per second of wall time, at most.
VIEW_FPS = 60.0


def display_problem() -> str | None:
    """Why no window can open here, or None.

    On Linux a display must be named (DISPLAY or WAYLAND_DISPLAY) and reachable: GLFW is
    initialised once in a child process, because MuJoCo's viewer ends the process when it
    cannot initialise GLFW itself.
    """
    if not sys.platform.startswith("linux"):
        return None
    name = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if not name:
        return "no display: neither DISPLAY nor WAYLAND_DISPLAY is set"
    probe = "import sys, warnings, glfw; warnings.simplefilter('ignore'); sys.exit(0 if glfw.init() else 1)"
    try:
        ok = subprocess.run([sys.executable, "-c", probe], capture_output=True, timeout=30).returncode == 0
    except subprocess.TimeoutExpired:
        ok = False
    return None if ok else f"no usable display: GLFW cannot open the display {name!r}"


class ViewerClosed(Exception):
    """The user closed the viewer's window."""


class _Watched:
    """The MuJoCo plant, drawing each stepped control period in the passive viewer.

    Every attribute but the compiled loop is the plant's own, so the run's loop drives it as it
    would the plant (in its Python form).
    """

    def __init__(self, plant, viewer, speed: float):
        self._plant = plant
        self._viewer = viewer
        self._speed = float(speed)
        self._t0 = time.perf_counter()
        self._sim0 = float(plant.time)
        self._next_draw = 0.0

    def __getattr__(self, name):
        if name == "run_compiled":  # the compiled loop would not return to draw
            raise AttributeError(name)
        return getattr(self._plant, name)

    def step(self, phi_dot_cmd, dt) -> None:
        self._plant.step(phi_dot_cmd, dt)
        if not self._viewer.is_running():
            raise ViewerClosed
        now = time.perf_counter()
        if now < self._next_draw:
            return
        # hold the simulation to speed x real time: wait until the wall clock catches up
        ahead = (self._plant.time - self._sim0) / self._speed - (now - self._t0)
        if ahead > 0:
            time.sleep(ahead)
        with self._viewer.lock():
            self._viewer.sync()
        self._next_draw = time.perf_counter() + 1.0 / VIEW_FPS


def view_scenario(scen, speed: float = 1.0) -> str:
    """Run a MuJoCo scenario live in the passive viewer; returns how it ended.

    Parameters
    ----------
    scen : Scenario
        A scenario on the MuJoCo plant.
    speed : float
        Simulated seconds per second of wall time (at most: a slower machine shows it slower).

    Returns
    -------
    str
        ``"completed"``, ``"closed"`` (the window was closed) or the stop reason.
    """
    import mujoco.viewer

    from snakectl.io.run import simulate_scenario

    holder = {}

    def wrap(plant):
        viewer = mujoco.viewer.launch_passive(plant.model, plant.data, show_left_ui=False)
        viewer.cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        viewer.cam.trackbodyid = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_BODY, "mid")
        viewer.cam.distance = 6.0 * float(plant.spec.link_length)
        viewer.cam.elevation = -30.0
        holder["viewer"] = viewer
        return _Watched(plant, viewer, speed)

    try:
        result, _, _, _ = simulate_scenario(scen, wrap_plant=wrap)
    except ViewerClosed:
        return "closed"
    finally:
        viewer = holder.get("viewer")
        if viewer is not None:
            viewer.close()
            # the window's thread must be gone before the interpreter exits, or GLFW's teardown
            # crashes the process
            deadline = time.monotonic() + 5.0
            while viewer.is_running() and time.monotonic() < deadline:
                time.sleep(0.05)
            time.sleep(0.5)
    return "completed" if result.completed else str(result.stop_reason)


__all__ = ["VIEW_FPS", "ViewerClosed", "display_problem", "view_scenario"]
