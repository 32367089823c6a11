"""What ``show()`` puts in a notebook: figures inline, and the Rerun viewer on a recording.

The viewer is rerun's own web viewer, served by the viewer binary rerun-sdk ships
(:class:`snakectl.io.viewer.WebViewer`) on 127.0.0.1 and embedded in an ``<iframe>``: the
notebook's browser must run on the same machine, or reach the two ports through an ssh tunnel.
One server per recording, reused by later calls while the file is unchanged, at most
:data:`MAX_SERVERS` at once; each stops when the Python process exits, or dies (Linux).
"""

from __future__ import annotations

import atexit
import html
from pathlib import Path

#: The running servers: recording -> (the file's identity when the server read it, server).
_SERVERS: dict[Path, tuple[tuple, object]] = {}
#: Most servers kept at once (about 40 MB each); the oldest is stopped for a new one.
MAX_SERVERS = 4


def in_notebook() -> bool:
    """Whether the code runs in a Jupyter kernel (a notebook's frontend displays rich output)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return False
    shell = get_ipython()
    return shell is not None and "IPKernelApp" in getattr(shell, "config", {})


def web_viewer(recording) -> object:
    """The running web viewer that serves ``recording`` (started on first use).

    Parameters
    ----------
    recording : str or Path
        A ``.rrd`` file.

    Returns
    -------
    WebViewer
        Its ``url`` opens the recording.
    """
    from snakectl.io.viewer import WebViewer

    path = Path(recording).resolve()
    st = path.stat()
    identity = (st.st_ino, st.st_mtime_ns, st.st_size)
    seen, server = _SERVERS.get(path, (None, None))
    if server is not None and (seen != identity or not server.running):
        server.close()  # a run written again into the folder: the server holds the old recording
        server = None
    if server is None:
        _SERVERS.pop(path, None)
        while len(_SERVERS) >= MAX_SERVERS:
            _, (_, oldest) = next(iter(_SERVERS.items()))
            oldest.close()
            del _SERVERS[next(iter(_SERVERS))]
        server = WebViewer(path)
    _SERVERS.pop(path, None)
    _SERVERS[path] = (identity, server)  # the most recently shown last: the oldest goes first
    return server


def stop_viewers() -> None:
    """Stop every web viewer this process started."""
    for _, server in _SERVERS.values():
        server.close()
    _SERVERS.clear()


atexit.register(stop_viewers)


def show(title: str, figures: list[Path], recording: Path | None, height: int) -> None:
    """Display figures and a recording (None: no viewer) in a notebook, or say where they are
    elsewhere."""
    if not in_notebook():
        lines = [title, *(f"  figure: {f}" for f in figures)]
        if recording is not None:
            lines.append(f"  recording: {recording} (open it with: rerun {recording})")
        print("\n".join(lines))
        return
    from IPython.display import HTML, IFrame, Image, display

    display(HTML(f"<b>{html.escape(title)}</b>"))
    for f in figures:
        display(Image(filename=str(f)))
    if recording is not None:
        server = web_viewer(recording)
        display(IFrame(server.url, width="100%", height=height))


__all__ = ["in_notebook", "show", "stop_viewers", "web_viewer"]
