"""The native Rerun viewer, headless: open a recording as a user would and save what it shows.

:class:`HeadlessViewer` starts the viewer binary that rerun-sdk ships (``rerun_cli``) with
``--headless --bind 127.0.0.1`` on a free local port, so that it listens on the loopback
interface only; ``CI=1`` turns its analytics off and the XDG folders of a private directory keep
it away from the user's viewer state. It renders through Vulkan: without a GPU, Mesa's software
rasteriser lavapipe (Debian packages ``mesa-vulkan-drivers libvulkan1``). The Python side talks
to it through rerun's viewer client (:class:`rerun.Viewer`).

:func:`snapshot` opens a ``.rrd`` in it, seeks to a time of ``sim_time``, pauses, and saves the
whole viewer and each view as PNG; it returns what the viewer said (warnings and errors) and the
views' own reports of what they failed to draw.

:class:`WebViewer` serves one recording to a browser (a notebook's page) through the same
binary's web viewer, bound to 127.0.0.1 too.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

#: Size of the viewer's (virtual) window, px.
WINDOW = "1600x900"


class ViewerUnavailable(RuntimeError):
    """The headless viewer could not start (no viewer binary, no Vulkan adapter)."""


def viewer_binary() -> Path:
    """The viewer binary shipped with rerun-sdk (``rerun_cli/rerun``), else ``rerun`` on PATH."""
    try:
        import rerun_cli

        path = Path(rerun_cli.__file__).parent / ("rerun.exe" if os.name == "nt" else "rerun")
        if path.is_file():
            return path
    except ImportError:
        pass
    found = shutil.which("rerun")
    if found is None:
        raise ViewerUnavailable("no Rerun viewer binary: rerun-sdk's rerun_cli is not installed")
    return Path(found)


def _ffmpeg_dir(state_dir: Path) -> Path | None:
    """A folder holding ``ffmpeg``: none when one is on PATH already, else a link to the ffmpeg
    that imageio-ffmpeg bundles (None without it)."""
    if shutil.which("ffmpeg") is not None:
        return None
    try:
        import imageio_ffmpeg

        exe = Path(imageio_ffmpeg.get_ffmpeg_exe())
    except (ImportError, RuntimeError):
        return None
    folder = state_dir / "bin"
    folder.mkdir(parents=True, exist_ok=True)
    link = folder / ("ffmpeg.exe" if os.name == "nt" else "ffmpeg")
    if not link.exists():
        link.symlink_to(exe)
    return folder


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class HeadlessViewer:
    """The native viewer without a window, bound to 127.0.0.1, as a context manager.

    Parameters
    ----------
    state_dir : str or Path, optional
        Where the viewer keeps its XDG config, cache and data, and its log (``viewer.log``);
        a temporary folder (removed on exit) when omitted.
    window : str
        Window size, ``WIDTHxHEIGHT`` in px.
    start_timeout_s : float
        How long to wait for the viewer to answer, s.

    Attributes
    ----------
    client : rerun.Viewer
        The connected viewer client.
    url : str
        ``rerun+http://127.0.0.1:PORT/proxy``.
    """

    def __init__(self, state_dir=None, window: str = WINDOW, start_timeout_s: float = 60.0):
        self._own_dir = state_dir is None
        self.state_dir = Path(tempfile.mkdtemp(prefix="snakectl-viewer-") if state_dir is None else state_dir)
        self.window = window
        self.start_timeout_s = start_timeout_s
        self.port = _free_port()
        self.url = f"rerun+http://127.0.0.1:{self.port}/proxy"
        self.client = None
        self._proc: subprocess.Popen | None = None
        self._log = None

    def __enter__(self) -> HeadlessViewer:
        import rerun as rr

        self.state_dir.mkdir(parents=True, exist_ok=True)
        env = _viewer_env(self.state_dir)
        ffmpeg = _ffmpeg_dir(self.state_dir)
        if ffmpeg is not None:  # the viewer decodes H.264 videos with an ffmpeg found on PATH
            env["PATH"] = f"{ffmpeg}{os.pathsep}{env.get('PATH', '')}"
        cmd = [
            str(viewer_binary()),
            "--headless",
            "--bind",
            "127.0.0.1",
            "--port",
            str(self.port),
            "--window-size",
            self.window,
            "--hide-welcome-screen",
        ]
        self._log = open(self.state_dir / "viewer.log", "wb")
        self._proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT, env=env)
        deadline = time.monotonic() + self.start_timeout_s
        last = None
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                self.__exit__(None, None, None)
                raise ViewerUnavailable(f"the headless viewer exited at start:\n{self.process_log()[-2000:]}")
            try:
                client = rr.Viewer.connect(self.url)
                client.get_state()
                self.client = client
                return self
            except Exception as exc:  # not listening yet
                last = exc
                time.sleep(0.5)
        self.__exit__(None, None, None)
        raise ViewerUnavailable(f"the headless viewer did not answer on {self.url} ({last})")

    def process_log(self) -> str:
        """What the viewer process wrote to its stdout and stderr so far."""
        path = self.state_dir / "viewer.log"
        return path.read_text(errors="replace") if path.is_file() else ""

    def __exit__(self, *exc) -> None:
        _stop(self._proc)
        if self._log is not None:
            self._log.close()
            self._log = None
        if self._own_dir:
            shutil.rmtree(self.state_dir, ignore_errors=True)


def _viewer_env(state_dir: Path) -> dict:
    """The viewer's environment: analytics off, XDG folders of its own under state_dir."""
    env = dict(os.environ)
    env["CI"] = "1"  # no analytics
    for kind in ("CONFIG", "CACHE", "DATA", "STATE"):
        d = state_dir / f"xdg_{kind.lower()}"
        d.mkdir(parents=True, exist_ok=True)
        env[f"XDG_{kind}_HOME"] = str(d)
    env.setdefault("RUST_LOG", "warn")
    return env


class WebViewer:
    """Rerun's web viewer serving one recording, bound to 127.0.0.1: for a notebook's page.

    ``rerun --serve-web --bind 127.0.0.1 RECORDING`` from the viewer binary rerun-sdk ships: an
    HTTP server for the viewer (``http_port``) and a gRPC server holding the recording
    (``grpc_port``), both on the loopback interface only. The browser that shows the page must
    run on this machine (or reach the two ports through an ssh tunnel).

    Parameters
    ----------
    recording : str or Path
        The ``.rrd`` file to serve.
    start_timeout_s : float
        How long to wait for the viewer to listen, s.

    Attributes
    ----------
    url : str
        The page that opens the recording:
        ``http://127.0.0.1:HTTP?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3AGRPC%2Fproxy``.
    """

    def __init__(self, recording, start_timeout_s: float = 30.0):
        from urllib.parse import quote

        self.recording = Path(recording)
        self.state_dir = Path(tempfile.mkdtemp(prefix="snakectl-webviewer-"))
        self.http_port, self.grpc_port = _free_port(), _free_port()
        grpc = f"rerun+http://127.0.0.1:{self.grpc_port}/proxy"
        self.url = f"http://127.0.0.1:{self.http_port}?url={quote(grpc, safe='')}"
        cmd = [
            str(viewer_binary()),
            "--serve-web",
            "--bind",
            "127.0.0.1",
            "--web-viewer-port",
            str(self.http_port),
            "--port",
            str(self.grpc_port),
            str(self.recording),
        ]
        self._proc: subprocess.Popen | None = None
        self._log = None
        try:  # whatever stops the start (Ctrl-C included) leaves no server behind
            self._log = open(self.state_dir / "viewer.log", "wb")
            self._proc = subprocess.Popen(
                cmd,
                stdout=self._log,
                stderr=subprocess.STDOUT,
                env=_viewer_env(self.state_dir),
                preexec_fn=_die_with_parent,
            )
            deadline = time.monotonic() + start_timeout_s
            while time.monotonic() < deadline:
                if self._proc.poll() is not None:
                    raise ViewerUnavailable(f"the web viewer exited at start:\n{self.process_log()[-2000:]}")
                if _listening(self.http_port) and _listening(self.grpc_port):
                    return
                time.sleep(0.2)
            raise ViewerUnavailable(f"the web viewer did not listen on 127.0.0.1:{self.http_port} in time")
        except BaseException:
            self.close()
            raise

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return self._proc is not None and self._proc.poll() is None

    def process_log(self) -> str:
        """What the server wrote to its stdout and stderr so far."""
        path = self.state_dir / "viewer.log"
        return path.read_text(errors="replace") if path.is_file() else ""

    def close(self) -> None:
        """Stop the server and remove its state folder."""
        _stop(self._proc)
        self._proc = None
        if self._log is not None:
            self._log.close()
            self._log = None
        shutil.rmtree(self.state_dir, ignore_errors=True)


def _stop(proc: subprocess.Popen | None) -> None:
    """Terminate a server process, killing it if it does not exit within 10 s."""
    if proc is not None and proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


def _die_with_parent() -> None:
    """In the server's process before it runs: SIGTERM when the Python process that started it
    dies, however it dies (a notebook kernel killed leaves no server behind). Linux only."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


@dataclass
class Snapshot:
    """What :func:`snapshot` saved and heard.

    Attributes
    ----------
    viewer_png : Path
        The whole viewer.
    views : dict of str to Path
        One PNG per view, by the view's name.
    logs : list of (str, str)
        The viewer's log entries (level, message) from opening the file on.
    reports : list of str
        The views' reports of what they failed to draw.
    time_s : float
        The time of ``sim_time`` shown, s.
    """

    viewer_png: Path
    views: dict = field(default_factory=dict)
    logs: list = field(default_factory=list)
    reports: list = field(default_factory=list)
    time_s: float = 0.0

    @property
    def errors(self) -> list[str]:
        """The viewer's ERROR log messages."""
        return [m for level, m in self.logs if level.upper() == "ERROR"]

    @property
    def warnings(self) -> list[str]:
        """The viewer's WARN log messages."""
        return [m for level, m in self.logs if level.upper().startswith("WARN")]


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").lower() or "view"


def _fronts(blueprint: dict):
    """The views of a blueprint, grouped by what must be in front to draw them.

    Yields ``(front, view_ids)``: ``front`` is None for the views outside any tab container,
    else the partial blueprint that makes one tab of a tab container active.
    """
    nodes = {}
    for key, value in blueprint.items():
        kind, _, ident = key.strip("/").partition("/")
        if kind == "container" and "ContainerBlueprint" in value:
            nodes[f"container/{ident}"] = (key, value["ContainerBlueprint"])

    def views_in(ref):
        if ref.startswith("view/"):
            return [ref.removeprefix("view/")]
        _, c = nodes.get(ref, (None, {}))
        contents = c.get("contents", [])
        contents = [contents] if isinstance(contents, str) else contents
        if c.get("container_kind") == "Tabs":
            return []  # drawn one tab at a time, below
        return [v for child in contents for v in views_in(child)]

    tabbed = set()
    groups = []
    for key, c in nodes.values():
        if c.get("container_kind") != "Tabs":
            continue
        contents = c.get("contents", [])
        for child in [contents] if isinstance(contents, str) else contents:
            inner = views_in(child)
            tabbed.update(inner)
            groups.append(({key: {"ContainerBlueprint": {"active_tab": child}}}, inner))
    loose = []
    for ref in nodes:
        loose += [v for v in views_in(ref) if v not in tabbed and v not in loose]
    yield None, loose
    yield from groups


def _end_time(state) -> float:
    """The last time of ``sim_time`` of the active recording, s (0 when it has none)."""
    for recording in state.recordings:
        if recording.store_id != state.active_recording:
            continue
        for timeline in recording.timelines:
            if timeline.name == "sim_time":
                return float(timeline.end) / 1e9
    return 0.0


def snapshot(viewer: HeadlessViewer, rrd, out_dir, time_s: float | None = None, settle_s: float = 3.0):
    """Open a recording in the headless viewer, seek, pause and save the viewer and each view.

    Views inside tabs are brought to the front one tab at a time, so that each is drawn.

    Parameters
    ----------
    viewer : HeadlessViewer
        A started viewer.
    rrd : str or Path
        The recording.
    out_dir : str or Path
        Where the PNGs go: ``viewer.png`` and ``view_<name>.png``.
    time_s : float, optional
        The time of ``sim_time`` to show, s; the end of the recording when omitted.
    settle_s : float
        Time given to the viewer to load and draw before the screenshots, s.

    Returns
    -------
    Snapshot
    """
    rrd, out_dir = Path(rrd).resolve(), Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    client = viewer.client
    seq = max((e.sequence for e in client.get_logs()), default=None)
    client.open(str(rrd))
    time.sleep(settle_s)
    state = client.get_state()
    if time_s is None:
        time_s = _end_time(state)
    client.set_time("sim_time", duration=float(time_s), play_state="paused")
    time.sleep(settle_s)
    shot = Snapshot(viewer_png=out_dir / "viewer.png", time_s=float(time_s))
    client.save_screenshot(str(shot.viewer_png))
    names = {str(v.view_id): v.name for v in client.get_state().views}
    for front, views in _fronts(client.get_blueprint().blueprint):
        if front is not None:  # bring a tab to the front: only drawn views can be saved
            client.set_blueprint(front, of="recording", mode="partial")
            time.sleep(settle_s)
        for vid in views:
            name = names.get(vid, vid)
            path = out_dir / f"view_{_slug(name)}.png"
            client.save_screenshot(str(path), view_id=vid)
            shot.views[name] = path
    for view in client.get_state().views:
        shot.reports += [f"{view.name}: {r.severity}: {r.summary}" for r in view.reports]
    shot.logs = [(e.level, e.message) for e in client.get_logs(after_sequence=seq)]
    return shot


__all__ = ["HeadlessViewer", "Snapshot", "ViewerUnavailable", "snapshot", "viewer_binary"]
