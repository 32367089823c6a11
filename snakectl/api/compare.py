"""Several runs side by side: :func:`compare` and the :class:`Comparison` it returns."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from snakectl.analysis.checks import METRICS as RUN_METRICS
from snakectl.analysis.checks import Z_METRICS
from snakectl.api import display
from snakectl.api.run import RUNS, Run
from snakectl.io.compare import compare_runs
from snakectl.io.errors import ScenarioError

if TYPE_CHECKING:  # pandas is imported when the table is first asked for
    import pandas as pd

#: The metrics :attr:`Comparison.metrics` sets side by side (those a run has; units in the names).
METRICS = Z_METRICS + RUN_METRICS
#: And for physics runs, from ``metrics["slip"]``.
SLIP_METRICS = ("worst_wheel_lateral_rms_pct", "liftoff_fraction_max", "friction_use_max")


class Comparison:
    """The comparison of two runs or more: overlaid figures, one recording, a metrics table.

    Parameters
    ----------
    folder : str or Path
        Where the comparison was written.
    runs : list of Run
        The runs compared, in order.
    files : list of str
        The files written into the folder.

    Attributes
    ----------
    folder : Path
    runs : list of Run
    """

    def __init__(self, folder, runs: list[Run], files: list[str]):
        self.folder = Path(folder)
        self.runs = list(runs)
        self._files = list(files)

    @property
    def figures(self) -> list[Path]:
        """``compare_z.png`` (||z||, log axis), ``compare_errors.png`` (position m, heading rad),
        ``compare_shape.png`` (phi, rad), ``compare_slip.png`` (lateral slip m/s, friction use)."""
        return [self.folder / f for f in self._files if f.endswith(".png")]

    @property
    def recording(self) -> Path:
        """``compare.rrd``: every run's recording in one file, each its own recording."""
        return self.folder / "compare.rrd"

    @property
    def metrics(self) -> pd.DataFrame:
        """One row per run (indexed by its folder), the headline metrics side by side: maxima of
        ||z|| (-), position error (m), heading error (rad), |phi| (rad), joint rate (rad/s), the
        smallest |phi1 - phi2| (rad) and, for a physics run, the worst wheel's lateral slip RMS
        (% of speed), lift-off fraction and friction use."""
        import pandas as pd

        rows = {}
        for r in self.runs:
            m = r.metrics
            row = {"scenario": r.name, "plant": r.summary.get("plant"), "completed": r.completed}
            row.update({k: m.get(k) for k in METRICS if k in m})
            row.update({k: m["slip"].get(k) for k in SLIP_METRICS if "slip" in m})
            rows[str(r.folder)] = row
        return pd.DataFrame.from_dict(rows, orient="index").rename_axis(index="folder")

    def show(self, figures: bool = True, viewer: bool = True, height: int = 640) -> None:
        """In a notebook, the overlaid figures and the Rerun viewer on the merged recording.

        Parameters
        ----------
        figures : bool
            Display the figures.
        viewer : bool
            Embed the Rerun web viewer on ``compare.rrd`` (served on 127.0.0.1).
        height : int
            The viewer's height, px.
        """
        display.show(repr(self), self.figures if figures else [], self.recording if viewer else None, height)

    def __repr__(self) -> str:
        return f"<Comparison of {len(self.runs)} runs: {', '.join(r.name for r in self.runs)}; {self.folder}>"


def compare(runs, out=None) -> Comparison:
    """Overlay two runs or more: figures, one recording file, a table of their metrics.

    Parameters
    ----------
    runs : sequence of Run or str or os.PathLike
        The runs (:class:`Run`, or their folders), each written with its recording.
    out : str or os.PathLike, optional
        The folder to write; ``runs/compare`` of the working directory when omitted, as for
        ``snakectl compare``.

    Returns
    -------
    Comparison

    Raises
    ------
    ScenarioError
        Fewer than two runs, a folder that is not a run folder, a run given twice, a run without
        its recording (run with ``record=False``), or an output folder that cannot be used.
    """
    runs = [r if isinstance(r, Run) else Run.load(r) for r in runs]
    if len(runs) < 2:
        raise ScenarioError("compare", "runs", "a comparison needs two runs or more.", "give two or more.")
    folder = RUNS / "compare" if out is None else Path(out)
    files = compare_runs([r.folder for r in runs], folder)
    return Comparison(folder, runs, files)


__all__ = ["Comparison", "compare"]
