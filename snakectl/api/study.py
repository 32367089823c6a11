"""A study (a sweep or a Monte Carlo over scenario keys), as data: :func:`sweep` and :class:`Study`."""

from __future__ import annotations

import json
import operator
import sys
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

from snakectl.api import display
from snakectl.api.run import RUNS, Run
from snakectl.io.errors import ScenarioError
from snakectl.study.points import Study as StudyPlan
from snakectl.study.points import load_study
from snakectl.study.sweep import check_folder
from snakectl.study.sweep import sweep as run_sweep

if TYPE_CHECKING:  # pandas is imported when the table is first asked for
    import pandas as pd

_LOOPBACK = ("127.0.0.1", "localhost", "::1")


class Study:
    """A study's folder, read: its results table, its figures and each point's run.

    Returned by :func:`sweep`; :meth:`Study.load` reads a folder written earlier (by
    :func:`sweep` or ``snakectl sweep``).

    Parameters
    ----------
    folder : str or Path
        The study's folder (``study.json``, ``results.parquet``, ``figures/``, ``points/``).
    signum : int, optional
        The signal that stopped the sweep, if one did.

    Attributes
    ----------
    folder : Path
    info : dict
        ``study.json``: the study file and its base scenario as run, every point's values and
        settings digest, the executor, versions, start and end times, counts, status.
    signum : int or None
    """

    def __init__(self, folder, signum: int | None = None):
        self.folder = Path(folder)
        path = self.folder / "study.json"
        if not path.is_file():
            raise ScenarioError(
                str(self.folder),
                "study.json",
                "this is not a study's folder: it has no study.json.",
                "give a folder that snakectl.sweep or `snakectl sweep` wrote (e.g. runs/study-NAME).",
            )
        self.info = json.loads(path.read_text(encoding="utf-8"))
        self.signum = signum

    @classmethod
    def load(cls, folder) -> Study:
        """Read a study's folder written earlier.

        Parameters
        ----------
        folder : str or Path

        Returns
        -------
        Study
        """
        return cls(folder)

    @property
    def name(self) -> str:
        """The study's name."""
        return self.info["study"]

    @property
    def status(self) -> str:
        """How the sweep ended: ``completed`` (every point ran, whatever its result),
        ``interrupted`` or ``terminated`` (a signal stopped it), ``incomplete`` (points without
        a row), or ``running`` (a sweep still going, or one that died)."""
        return self.info.get("status", "unknown")

    @cached_property
    def results(self) -> pd.DataFrame:
        """One row per point that finished (``results.parquet``), indexed by the point's id: the
        swept keys (``controller.k_g``, ...), ``point``, ``completed``, ``stop_reason``,
        ``stop_message``, ``wall_s`` (s), ``folder``, ``resumed``, then the point's summary
        flattened (``metrics.z_norm_max`` (-), ``metrics.position_error_max_m`` (m),
        ``metrics.slip.worst_wheel_lateral_rms_pct`` (% of speed), ...). No rows when no point
        finished."""
        import pandas as pd

        from snakectl.study.table import ROW_COLUMNS

        path = self.folder / "results.parquet"
        table = pd.read_parquet(path) if path.is_file() else pd.DataFrame()
        if "point" not in table.columns:  # stopped before any point finished
            table = pd.DataFrame(
                {c: pd.Series(dtype=bool if c == "completed" else object) for c in ROW_COLUMNS}
            )
        return table.set_index("point", drop=False).rename_axis(index="point_id")

    @property
    def completed(self) -> bool:
        """Whether every point ran and completed."""
        res = self.results
        return (
            self.status == "completed"
            and len(res) == self.info.get("counts", {}).get("points", len(res))
            and bool(res["completed"].all())
        )

    @property
    def failed(self) -> pd.DataFrame:
        """The rows of the points that ran and did not complete (their ``stop_reason`` and
        ``stop_message`` say why)."""
        res = self.results
        return res[~res["completed"].astype(bool)]

    @property
    def figures(self) -> list[Path]:
        """The figures the study file asked for (PNG files under ``figures/``)."""
        return [self.folder / f for f in self.info.get("figures", [])]

    def run(self, point: str) -> Run:
        """The run of one point.

        Parameters
        ----------
        point : str
            The point's id (``results.index``).

        Returns
        -------
        Run
        """
        return Run.load(self.folder / "points" / point)

    def show(self, height: int = 640) -> None:
        """Display the study's figures in a notebook (elsewhere, print where they are).

        Parameters
        ----------
        height : int
            Unused by a study (it has no recording); kept for the same call as :meth:`Run.show`.
        """
        display.show(repr(self), self.figures, None, height)

    def __repr__(self) -> str:
        c = self.info.get("counts") or {}
        return (
            f"<Study {self.name}: sweep {self.status}; {c.get('rows', 0)} of {c.get('points', '?')} points "
            f"in the table, {c.get('completed', 0)} completed, {c.get('not_completed', 0)} did not; "
            f"{self.folder}>"
        )


def check_executor(workers, scheduler, security) -> int | None:
    """Refuse executor settings that cannot work together, before anything is loaded or started.

    Parameters
    ----------
    workers : int or None
        Local worker processes.
    scheduler : str or distributed.Client or None
        A Dask scheduler.
    security : str or os.PathLike or None
        A TLS settings file.

    Returns
    -------
    int or None
        The number of workers, as an int.

    Raises
    ------
    ScenarioError
        Workers fewer than one, workers beside a scheduler, TLS settings without a scheduler or
        beside a client (which carries its own).
    """
    if workers is not None:
        try:  # a numpy integer is a whole number too; True is not a count
            n = None if isinstance(workers, bool) else operator.index(workers)
        except TypeError:
            n = None
        if n is None or n < 1:
            raise ScenarioError(
                "--workers",
                None,
                f"must be a whole number of at least 1 (got {workers!r}).",
                "give e.g. --workers 2 (workers=2 in Python).",
            )
        workers = n
    if workers is not None and scheduler is not None:
        raise ScenarioError(
            "--workers",
            None,
            "the local pool's size means nothing with --scheduler.",
            "give one of them (workers= or scheduler= in Python).",
        )
    if security is not None and scheduler is None:
        raise ScenarioError(
            "--security",
            None,
            "TLS settings are for a Dask scheduler.",
            "give --scheduler tls://HOST:PORT too (scheduler= in Python).",
        )
    if security is not None and _is_client(scheduler):
        raise ScenarioError(
            "security",
            None,
            "a distributed.Client carries its own TLS settings.",
            "give the client without security=, or the scheduler's address with it.",
        )
    return workers


def _is_client(scheduler) -> bool:
    return hasattr(scheduler, "scheduler") and hasattr(scheduler, "security")


def executor_for(workers, scheduler, security, out: Path):
    """The executor of a study's points: the local pool (its workers' logs in ``out/workers``), or
    a Dask cluster at a scheduler's address or behind a client.

    Parameters
    ----------
    workers : int or None
        From :func:`check_executor`.
    scheduler : str or distributed.Client or None
    security : str or os.PathLike or None
    out : Path
        The study's folder.

    Returns
    -------
    LocalPool or DaskExecutor

    Raises
    ------
    ScenarioError
        An address that is not a scheduler's, or one that cannot be reached.
    """
    if scheduler is None:
        from snakectl.study.pool import LocalPool

        return LocalPool(workers, out / "workers")
    from urllib.parse import urlparse

    from snakectl.study.cluster import DaskExecutor, load_security

    if _is_client(scheduler):
        return DaskExecutor(scheduler.scheduler.address, scheduler.security)
    address = str(scheduler)
    url = urlparse(address if "://" in address else f"tcp://{address}")
    if url.scheme not in ("tcp", "tls") or not url.hostname or url.port is None:
        raise ScenarioError(
            "--scheduler",
            None,
            f"{address!r} is not a Dask scheduler address.",
            "give tcp://HOST:PORT or tls://HOST:PORT.",
        )
    tls = load_security(security)
    if url.scheme == "tcp" and url.hostname not in _LOOPBACK:
        print(
            f"snakectl: warning: {address} is reached without TLS: anyone who can reach that scheduler "
            "can run "
            "code on its workers. Use tls:// with --security on any network you do not fully trust.",
            file=sys.stderr,
        )
    try:
        return DaskExecutor(address, tls)
    except Exception as exc:  # OSError, TimeoutError, or TLS refused (e.g. tls:// without certificates)
        raise ScenarioError(
            "--scheduler",
            None,
            f"no Dask scheduler answered at {address} ({exc}).",
            "start one (dask scheduler --host HOST) and its workers, or check the address and the TLS "
            "settings.",
        ) from None


def sweep(
    study,
    workers: int | None = None,
    scheduler=None,
    *,
    out=None,
    resume: bool = False,
    security=None,
    on_row=None,
) -> Study:
    """Run every point of a study and write its folder.

    Parameters
    ----------
    study : str or os.PathLike or snakectl.study.points.Study
        A study file, the name of a shipped study (``"tf_size"``), or one loaded by
        :func:`snakectl.study.points.load_study`.
    workers : int, optional
        Worker processes on this machine (default: the cores this process may use).
    scheduler : str or distributed.Client, optional
        Run the points on a Dask cluster instead: its scheduler's address
        (``tcp://127.0.0.1:8786``, ``tls://HOST:PORT``) or a connected client. The workers need
        this environment and the study's folder on a file system they share.
    out : str or os.PathLike, optional
        The study's folder; ``runs/study-NAME`` of the working directory when omitted, as for
        ``snakectl sweep``.
    resume : bool
        Keep the points an earlier sweep in the folder completed with the same settings and
        sources; run the others.
    security : str or os.PathLike, optional
        A TLS settings file (``snakectl/studies/README.md``) for a ``tls://`` scheduler address.
    on_row : callable, optional
        ``on_row(row, done, total)`` as each point finishes (row None once at the start).

    Returns
    -------
    Study
        Also when a signal stopped the sweep: its ``status`` says so and its table holds the
        points that finished.

    Raises
    ------
    ScenarioError
        A study file, a point, a folder or an executor setting that cannot be used (file, key and
        fix in one paragraph).
    """
    workers = check_executor(workers, scheduler, security)
    plan = study if isinstance(study, StudyPlan) else load_study(study)
    if out is not None and not str(out).strip():
        raise ScenarioError("--out", None, "the output folder is empty.", "give a folder path.")
    folder = RUNS / f"study-{plan.name}" if out is None else Path(out)
    check_folder(folder, plan, resume)  # before a cluster is contacted or a worker started
    executor = executor_for(workers, scheduler, security, folder)
    outcome = run_sweep(plan, folder, executor, resume=resume, on_row=on_row)
    return Study(outcome.folder, outcome.signum)


__all__ = ["Study", "check_executor", "executor_for", "sweep"]
