"""Screenshots of a recording in the real Rerun viewer, headless.

    python scripts/snapshot_recording.py REC.rrd OUTDIR [--time T]

Starts the native viewer shipped with rerun-sdk without a window (``--headless --bind
127.0.0.1``, Vulkan through Mesa's lavapipe where there is no GPU: Debian packages
``mesa-vulkan-drivers libvulkan1``), with ``CI=1`` and its XDG folders under OUTDIR so that it
neither sends analytics nor touches the user's viewer state; opens the file, seeks ``sim_time``
to T (s, default: the end), pauses, and saves ``viewer.png`` (the whole viewer) and one
``view_<name>.png`` per view. Prints the viewer's warnings and errors and the views' reports;
exits 1 if there is an ERROR or a report, 2 if the viewer cannot start.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from snakectl.io.viewer import HeadlessViewer, ViewerUnavailable, snapshot


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rrd", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--time", type=float, default=None, help="sim_time to show, s (default: the end)")
    args = ap.parse_args(argv)
    if not args.rrd.is_file():
        print(f"snapshot_recording: {args.rrd} is not a file.", file=sys.stderr)
        return 2
    try:
        with HeadlessViewer(state_dir=args.out / "viewer_state") as viewer:
            shot = snapshot(viewer, args.rrd, args.out, args.time)
    except ViewerUnavailable as exc:
        print(
            f"snapshot_recording: {exc}\nInstall the Vulkan software rasteriser: apt-get install "
            "mesa-vulkan-drivers libvulkan1.",
            file=sys.stderr,
        )
        return 2
    print(f"t = {shot.time_s:g} s: {shot.viewer_png}")
    for name, path in shot.views.items():
        print(f"  {name}: {path}")
    for level, msg in shot.logs:
        if level.upper() in ("WARN", "WARNING", "ERROR"):
            print(f"viewer {level}: {msg}")
    for report in shot.reports:
        print(f"view report: {report}")
    return 1 if shot.errors or shot.reports else 0


if __name__ == "__main__":
    sys.exit(main())
