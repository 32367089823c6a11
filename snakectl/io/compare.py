"""Several runs side by side: overlaid figures and one recording file holding each run.

``snakectl compare RUN_DIR... [--out DIR]`` reads the run folders that ``snakectl run`` wrote
(``summary.json``, ``timeseries.npz``, ``recording.rrd``) and writes into ``--out``:

* ``compare_z.png``: ||z|| of each run on a log axis;
* ``compare_errors.png``: position (m) and heading (rad) errors;
* ``compare_shape.png``: phi1 and phi2 (rad) with each run's reference phi_r (thin);
* ``compare_slip.png``: per physics run, the largest lateral slip over the six wheels (m/s)
  and the largest friction use; a kinematic run has none and is said to have none;
* ``compare.rrd``: every run's recording in one file (``rerun rrd merge``), each its own
  recording (its own recording id), so that the viewer lists them side by side.

Time is each run's scenario time ``t / time_scale`` (s; row by row under a per-row time scale):
a time-scaled run is drawn on the time axis of the scenario it slows down.
"""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np

from snakectl.io.errors import ScenarioError
from snakectl.io.figures import subplots

_DPI = 130
#: The time axis: a time-scaled run is drawn on the clock of the scenario it slows down.
_TIME_LABEL = "t / time_scale, s (the unscaled scenario's time)"
COMPARE_FILES = (
    "compare_z.png",
    "compare_errors.png",
    "compare_shape.png",
    "compare_slip.png",
    "compare.rrd",
)


@dataclass(frozen=True)
class RunData:
    """One run folder, read.

    Attributes
    ----------
    folder : Path
    label : str
        ``scenario (plant)``, made unique among the compared runs.
    summary : dict
    ts : dict of str to ndarray
        ``timeseries.npz``.
    """

    folder: Path
    label: str
    summary: dict
    ts: dict

    def paper_time(self, t) -> np.ndarray:
        """The unscaled scenario's time at run times t, s: t / time_scale, or through the
        summary's ``clock`` knots under a per-row time scale."""
        t = np.asarray(t, float)
        clock = self.summary.get("clock")
        scale = self.summary.get("time_scale") or 1.0
        if isinstance(scale, (int, float)) or not clock:
            return t / float(scale if isinstance(scale, (int, float)) else 1.0)
        return np.interp(t, clock["t_s"], clock["paper_t_s"])

    @property
    def t(self) -> np.ndarray:
        """Scenario time of the samples, s."""
        return self.paper_time(self.ts["t"])


def read_summary(folder) -> dict:
    """A run folder's summary.

    Parameters
    ----------
    folder : str or Path
        A folder that ``snakectl run`` (or :func:`snakectl.run`) wrote.

    Returns
    -------
    dict
        The content of its ``summary.json``.

    Raises
    ------
    ScenarioError
        When the folder is not a run folder snakectl wrote (missing or unreadable summary).
    """
    folder = Path(folder)
    summary_path = folder / "summary.json"
    if not folder.is_dir():
        raise ScenarioError(
            str(folder),
            None,
            "there is no such folder." if not folder.exists() else "this is a file, not a run folder.",
            "give folders that `snakectl run` wrote (e.g. runs/paper_section5).",
        )
    if not summary_path.is_file():
        raise ScenarioError(
            str(folder),
            "summary.json",
            "this is not a run folder: it has no summary.json.",
            "give folders that `snakectl run` wrote (e.g. runs/paper_section5).",
        )
    try:
        return json.loads(summary_path.read_text())
    except (OSError, ValueError) as exc:
        raise ScenarioError(
            str(summary_path), None, f"the summary cannot be read ({exc}).", "run the scenario again."
        ) from None


def read_run(folder) -> RunData:
    """A run folder's summary and time series.

    Raises
    ------
    ScenarioError
        When the folder is not a run folder snakectl wrote (missing or unreadable files).
    """
    folder = Path(folder)
    summary = read_summary(folder)
    npz = folder / "timeseries.npz"
    try:
        with np.load(npz) as f:
            ts = {k: f[k] for k in f.files}
    except (OSError, ValueError) as exc:
        raise ScenarioError(
            str(npz),
            None,
            f"the time series cannot be read ({exc}).",
            "run the scenario again (a run stopped before its first sample has none).",
        ) from None
    label = f"{summary.get('scenario', folder.name)} ({summary.get('plant', '?')})"
    return RunData(folder, label, summary, ts)


def _unique_labels(runs: list[RunData]) -> list[RunData]:
    seen: dict[str, int] = {}
    out = []
    for r in runs:
        n = seen.get(r.label, 0)
        seen[r.label] = n + 1
        label = r.label if n == 0 else f"{r.label} [{r.folder.name}]"
        out.append(RunData(r.folder, label, r.summary, r.ts))
    return out


def _colors(n):
    cmap = matplotlib.colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _finish(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path.name


def figure_z(runs, path) -> str:
    fig, ax = subplots(figsize=(8, 4))
    for r, c in zip(runs, _colors(len(runs)), strict=True):
        if "z_norm" in r.ts:
            ax.semilogy(r.t, np.maximum(r.ts["z_norm"], 1e-16), color=c, label=r.label)
    ax.set(xlabel=_TIME_LABEL, ylabel="||z||", title="tracking error ||z||")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _finish(fig, path)


def figure_errors(runs, path) -> str:
    fig, (a1, a2) = subplots(2, 1, figsize=(8, 6), sharex=True)
    for r, c in zip(runs, _colors(len(runs)), strict=True):
        a1.plot(r.t, r.ts["position_error"], color=c, label=r.label)
        a2.plot(r.t, r.ts["heading_error"], color=c, label=r.label)
    a1.set(ylabel="position error, m", title="tracking errors")
    a2.set(xlabel=_TIME_LABEL, ylabel="heading error, rad")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    return _finish(fig, path)


def figure_shape(runs, path) -> str:
    fig, axes = subplots(2, 1, figsize=(8, 6), sharex=True)
    for r, c in zip(runs, _colors(len(runs)), strict=True):
        for i, ax in enumerate(axes):
            ax.plot(r.t, r.ts["phi"][:, i], color=c, label=r.label)
            ax.plot(r.t, r.ts["phi_r"][:, i], color=c, lw=0.8, ls="--", label=f"{r.label}: reference")
    for i, ax in enumerate(axes):
        ax.set(ylabel=f"phi{i + 1}, rad")
        ax.grid(True, alpha=0.3)
    axes[0].set_title("phi1 (solid) and its reference phi_r1 (dashed)", fontsize=10)
    axes[1].set_title("phi2 (solid) and its reference phi_r2 (dashed)", fontsize=10)
    axes[-1].set_xlabel(_TIME_LABEL)
    axes[0].legend(fontsize=7, ncol=2)
    return _finish(fig, path)


def figure_slip(runs, path) -> str:
    fig, (a1, a2) = subplots(2, 1, figsize=(8, 6), sharex=True)
    without = []
    for r, c in zip(runs, _colors(len(runs)), strict=True):
        if "slip_t" not in r.ts:
            without.append(r.label)
            continue
        t = r.paper_time(r.ts["slip_t"])
        # from the second sample on: the first is the settled snake at rest (about 1e-12 m/s)
        a1.semilogy(
            t[1:], np.maximum(np.max(np.abs(r.ts["slip_lateral"][1:]), axis=1), 1e-9), color=c, label=r.label
        )
        use = r.ts["slip_friction_use"]
        worst = np.where(
            np.all(np.isnan(use), axis=1), np.nan, np.nanmax(np.nan_to_num(use, nan=-1.0), axis=1)
        )
        a2.plot(t, worst, color=c, label=r.label)
    a1.set(ylabel="max over wheels |lateral slip|, m/s", title="slip and friction use (physics runs)")
    a2.set(xlabel=_TIME_LABEL, ylabel="max friction use")
    a2.axhline(1.0, color="k", lw=0.8, ls=":")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
    if without:
        a1.text(
            0.01,
            0.02,
            "no slip (kinematic model): " + ", ".join(without),
            transform=a1.transAxes,
            fontsize=8,
        )
    if len(without) < len(runs):
        a1.legend(fontsize=8)
    return _finish(fig, path)


def check_runs(runs) -> None:
    """Refuse a comparison that could not be completed, before anything is written: a run given
    twice (one recording id) or one without its recording."""
    ids = {}
    for r in runs:
        rid = r.summary.get("recording_id")
        if rid in ids:
            raise ScenarioError(
                str(r.folder),
                "recording_id",
                f"this run is the same as {ids[rid]} (recording id {rid}).",
                "give each run folder once.",
            )
        ids[rid] = str(r.folder)
        if not (r.folder / "recording.rrd").is_file():
            raise ScenarioError(
                str(r.folder),
                "recording.rrd",
                "the run folder has no recording (a study point kept with artifacts: none or failed?).",
                "run the scenario again with `snakectl run` (or snakectl.run with record=True), which "
                "writes its recording.",
            )


def merge_recordings(runs, path) -> str:
    """``compare.rrd``: the runs' recordings merged by ``rerun rrd merge``, each its own
    recording; the file is written under a temporary name and renamed once complete."""
    from snakectl.io.viewer import viewer_binary

    tmp = path.with_name(path.name + ".tmp")
    env = {**os.environ, "CI": "1"}  # no analytics banner, nothing sent
    sources = [str(r.folder / "recording.rrd") for r in runs]
    proc = subprocess.run(
        [str(viewer_binary()), "rrd", "merge", *sources, "-o", str(tmp)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise OSError(f"rerun rrd merge failed: {proc.stderr.strip()[-500:]}")
    tmp.replace(path)
    return path.name


def compare_runs(folders, out) -> list[str]:
    """Write the comparison of the run folders into ``out``.

    Parameters
    ----------
    folders : sequence of str or Path
        Two or more run folders.
    out : str or Path
        The folder to write (created if missing).

    Returns
    -------
    list of str
        The files written (:data:`COMPARE_FILES`).
    """
    runs = _unique_labels([read_run(f) for f in folders])
    check_runs(runs)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ScenarioError(
            str(out), "--out", "this is a file, not a folder.", "give a folder for the comparison."
        )
    if (out / "summary.json").is_file():
        raise ScenarioError(
            str(out),
            "--out",
            "this is a run folder: the comparison would be written among the run's own files.",
            "give a folder of its own, e.g. runs/compare.",
        )
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(
            str(out), "--out", f"the folder cannot be created ({exc.strerror}).", "give a writable folder."
        ) from None
    written = [
        figure_z(runs, out / "compare_z.png"),
        figure_errors(runs, out / "compare_errors.png"),
        figure_shape(runs, out / "compare_shape.png"),
        figure_slip(runs, out / "compare_slip.png"),
        merge_recordings(runs, out / "compare.rrd"),
    ]
    return written


__all__ = [
    "COMPARE_FILES",
    "RunData",
    "check_runs",
    "compare_runs",
    "merge_recordings",
    "read_run",
    "read_summary",
]
