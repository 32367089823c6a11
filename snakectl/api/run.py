"""One run of a scenario, as data: :func:`run` and the :class:`Run` it returns."""

from __future__ import annotations

from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from snakectl.api import display
from snakectl.api.scenario import load_scenario
from snakectl.core.stop import StopReason
from snakectl.io.compare import read_summary
from snakectl.io.errors import ScenarioError
from snakectl.io.run import run_scenario
from snakectl.io.scenario import Scenario

if TYPE_CHECKING:  # pandas is imported when a frame is first asked for: the CLI does not need it
    import pandas as pd

#: Where :func:`run` writes when no folder is given: ``runs/NAME`` of the working directory,
#: as ``snakectl run`` does.
RUNS = Path("runs")


class Run:
    """A run folder, read: its summary, metrics and time series, and a way to look at it.

    Returned by :func:`run`; :meth:`Run.load` reads a folder written earlier (by :func:`run`,
    ``snakectl run`` or a study's point).

    Parameters
    ----------
    folder : str or Path
        The run folder (``summary.json``, ``timeseries.npz``, figures, ``recording.rrd``).
    summary : dict
        The content of its ``summary.json``.
    scenario : Scenario, optional
        The scenario that was run, when it is known.

    Attributes
    ----------
    folder : Path
    summary : dict
        Everything the run says of itself (``summary.json``): its scenario and settings digest,
        ``completed``, ``stop_reason``, ``metrics``, ``timing``, ``versions`` ...
    scenario : Scenario or None
    """

    def __init__(self, folder, summary: dict, scenario: Scenario | None = None):
        self.folder = Path(folder)
        self.summary = summary
        self.scenario = scenario

    @classmethod
    def load(cls, folder) -> Run:
        """Read a run folder written earlier.

        Parameters
        ----------
        folder : str or Path
            A folder holding ``summary.json`` and ``timeseries.npz``.

        Returns
        -------
        Run

        Raises
        ------
        ScenarioError
            The folder is not a run folder snakectl wrote, or its summary cannot be read.
        """
        return cls(folder, read_summary(folder))

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self.summary["scenario"]

    @property
    def completed(self) -> bool:
        """Whether the run reached its duration (else ``summary["stop_message"]`` says why not)."""
        return bool(self.summary["completed"])

    @property
    def metrics(self) -> dict:
        """The run's metrics (``summary["metrics"]``): ``z_norm_max`` (-), ``position_error_max_m``
        (m), ``heading_error_max_rad`` (rad), per reference row ``windows``, and for a physics
        run ``slip`` (per wheel slip in m/s and % of speed, loads in N, friction use, lift-off).
        Empty for a run stopped before its first sample."""
        return self.summary.get("metrics") or {}

    @cached_property
    def timeseries(self) -> pd.DataFrame:
        """Every signal of ``timeseries.npz``, one column per component, indexed by time ``t`` (s).

        Columns ``g[0]``, ``g[1]``, ``g[2]`` (x m, y m, theta rad), ``phi[0]``, ``z_norm``, ...:
        see :func:`snakectl.api.frame.timeseries_frame`; ``timeseries.attrs["units"]`` maps each
        column to its unit (and ``t`` to s). Read from the folder on first use; empty for a run
        stopped before its first sample.
        """
        from snakectl.api.frame import timeseries_frame

        path = self.folder / "timeseries.npz"
        if not path.is_file():
            return timeseries_frame({"t": np.empty(0)})
        with np.load(path) as f:
            ts = {k: f[k] for k in f.files}
        return timeseries_frame(ts, self.summary.get("timeseries_units"))

    @property
    def units(self) -> dict:
        """The unit of each column of :attr:`timeseries` (``-`` dimensionless, None unknown)."""
        return self.timeseries.attrs["units"]

    @property
    def figures(self) -> list[Path]:
        """The figures the run wrote (PNG files; none with ``record=False``)."""
        return [self.folder / f for f in self.summary.get("files", []) if f.endswith(".png")]

    @property
    def recording(self) -> Path | None:
        """The Rerun recording (``recording.rrd``), or None when the run wrote none."""
        path = self.folder / "recording.rrd"
        return path if path.is_file() else None

    def show(self, figures: bool = True, viewer: bool = True, height: int = 640) -> None:
        """Look at the run: in a notebook, its figures inline and the Rerun viewer on its
        recording; elsewhere, print where they are.

        Parameters
        ----------
        figures : bool
            Display the figures.
        viewer : bool
            Embed the Rerun web viewer, served from this machine on 127.0.0.1 (the notebook's
            browser must run here, or reach the ports through an ssh tunnel).
        height : int
            The viewer's height, px.
        """
        display.show(repr(self), self.figures if figures else [], self.recording if viewer else None, height)

    def __repr__(self) -> str:
        m = self.metrics
        state = "completed" if self.completed else f"stopped: {self.summary.get('stop_message')}"
        parts = [f"{self.name} ({self.summary.get('plant')})", state]
        if self.summary.get("duration_s") is not None:
            parts.append(f"t = {self.summary['duration_s']:.3f} s")
        if m.get("z_norm_max") is not None:
            parts.append(f"max ||z|| = {m['z_norm_max']:.4g}")
        if m.get("position_error_max_m") is not None:
            parts.append(f"max position error = {m['position_error_max_m']:.4g} m")
        if "slip" in m:
            parts.append(f"worst wheel lateral slip RMS = {m['slip']['worst_wheel_lateral_rms_pct']:.3g} %")
        return f"<Run {'; '.join(parts)}; {self.folder}>"


def run(
    scenario,
    out=None,
    record: bool = True,
    *,
    progress=None,
    on_start=None,
    on_phase=None,
    on_interrupt: str = "raise",
) -> Run:
    """Run a scenario and write its run folder.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        A loaded scenario (:func:`load_scenario`), or a scenario file loaded as it is.
    out : str or os.PathLike, optional
        The run folder; ``runs/NAME`` of the working directory when omitted, as for
        ``snakectl run``. The files of an earlier run there are replaced; a folder holding
        anything else is refused.
    record : bool
        Write the Rerun recording, the figures (and the video, if the scenario asks for one); the
        summary and ``timeseries.npz`` are always written.
    progress : callable, optional
        ``progress(k, n)`` as the loop advances (k of n control steps).
    on_start : callable, optional
        Called once the kernels are compiled and the run itself begins.
    on_phase : callable, optional
        ``on_phase(name)`` as the run enters each phase (``compile``, ``loop``, ``metrics``,
        ``figures``, ``recording``, ...).
    on_interrupt : {"raise", "return"}
        After Ctrl-C (or SIGTERM where a handler turns it into an interrupt) has stopped the
        run and its folder is written: raise KeyboardInterrupt (a script stops), or return the
        stopped Run (the command line, which reports it and stops its batch itself).

    Returns
    -------
    Run
        Also for a run that stopped early (tip-over, a diverging controller): its ``completed``
        is False and ``summary["stop_message"]`` says where and why.

    Raises
    ------
    ScenarioError
        A scenario file or folder that cannot be used; the message names the file, the key and
        the fix.
    RunWriteError
        A file could not be written (disk full, permissions): the run's files are removed.
    KeyboardInterrupt
        Ctrl-C stopped the run (``on_interrupt="raise"``): its folder is written first (its
        summary says where it stopped, ``Run.load(folder)`` reads it), then the interrupt goes
        on, so that a script or a loop of runs stops as the command line's batch does.

    Examples
    --------
    >>> r = run(load_scenario("paper_section5"), out="runs/paper")
    >>> r.metrics["z_norm_max"]  # doctest: +SKIP
    2.4987...
    >>> r.timeseries["position_error"].max()  # doctest: +SKIP
    """
    if on_interrupt not in ("raise", "return"):
        raise ValueError(f"on_interrupt must be 'raise' or 'return', not {on_interrupt!r}")
    scen = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if out is not None and not str(out).strip():
        raise ScenarioError(
            "out", None, "the output folder is empty.", "give a folder path, or leave it out (runs/NAME)."
        )
    folder = RUNS / scen.spec.name if out is None else Path(out)
    outcome = run_scenario(
        scen,
        folder,
        progress=progress,
        on_start=on_start,
        on_phase=on_phase,
        artifacts="all" if record else "none",
    )
    stopped = outcome.summary.get("stop_reason") in (StopReason.INTERRUPTED, StopReason.TERMINATED)
    if stopped and on_interrupt == "raise":
        raise KeyboardInterrupt(f"{scen.spec.name}: interrupted; what it recorded is in {outcome.out_dir}")
    return Run(outcome.out_dir, outcome.summary, scen)


__all__ = ["RUNS", "Run", "run"]
