"""A scenario held to its ``expect:`` bounds, over its replicates: :func:`check` and :class:`Check`."""

from __future__ import annotations

import signal
from pathlib import Path

from snakectl.analysis.checks import check_expectations
from snakectl.api.run import RUNS, run
from snakectl.api.scenario import load_scenario
from snakectl.api.study import Study, check_executor, executor_for
from snakectl.core.stop import StopReason
from snakectl.io.errors import ScenarioError
from snakectl.io.scenario import Scenario
from snakectl.study.replicates import Verdict, check_folder, run_replicates, study_name

#: The stop reasons of a run a signal stopped, and the signal.
_STOPPED_BY = {StopReason.INTERRUPTED: signal.SIGINT, StopReason.TERMINATED: signal.SIGTERM}


class Check(Verdict):
    """A scenario's verdict against its bounds, over one run or its replicates, with the study of
    its replicates (:attr:`study`) and :attr:`holds`.

    Attributes
    ----------
    scenario : str
    seeds : list of int
        The seeds of the runs the bounds were evaluated on (one, without ``replicates``).
    summaries : list of dict or None
        Each run's summary, in the order of ``seeds`` (None: a replicate that wrote none).
    violations : list of Violation
        Each bound a run (or a statistic of the replicates) did not meet.
    statistics : list of Statistic
        Per bound, its statistic over the replicates and every replicate's value (empty for a
        scenario without ``replicates``).
    folder : Path
        The run folder, or the replicates' study folder (``check.json`` holds the verdict).
    status : str
        ``completed`` when every run ended (whatever its result), else how the check was stopped
        (``interrupted``, ``terminated``, ``incomplete``).
    signum : int or None
        The signal that stopped the replicates.
    stop_reasons : list of str or None
        Why each run that did not complete stopped (``tipped_over``, ``bad_input`` for a seed whose
        draw the scenario refuses, ...), None for one that completed.
    """

    @property
    def study(self) -> Study | None:
        """The replicates as a study (results table, each replicate's run), or None for one run."""
        return Study(self.folder, self.signum) if (self.folder / "study.json").is_file() else None

    def __repr__(self) -> str:
        verdict = "every bound holds" if self.holds else f"{len(self.violations)} violation(s)"
        if self.status != "completed":
            verdict = f"{self.status}; {verdict} so far"
        return f"<Check {self.scenario}: {len(self.seeds)} run(s); {verdict}; {self.folder}>"


def check(scenario, out=None, workers=None, scheduler=None, *, security=None, on_row=None) -> Check:
    """Run a scenario and hold it to its ``expect:`` bounds; with ``replicates: N``, run it at N
    seeds (a study, on this machine's cores or a Dask cluster) and hold each bound's ``stat`` over
    them.

    Parameters
    ----------
    scenario : Scenario or str or os.PathLike
        A loaded scenario, a scenario file or a shipped scenario's name.
    out : str or os.PathLike, optional
        The run folder (default ``runs/NAME``) or, with replicates, the replicates' folder
        (default ``runs/NAME-replicates``; an earlier check of the same scenario there is
        replaced).
    workers : int, optional
        Worker processes for the replicates (default: the cores this process may use).
    scheduler : str or distributed.Client, optional
        Run the replicates on a Dask cluster (as :func:`snakectl.sweep`).
    security : str or os.PathLike, optional
        TLS settings for a ``tls://`` scheduler.
    on_row : callable, optional
        ``on_row(row, done, total)`` as each replicate finishes.

    Returns
    -------
    Check

    Raises
    ------
    ScenarioError
        A scenario, folder or executor setting that cannot be used, or replicates of a scenario
        that draws nothing from its seed.
    """
    scen = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if out is not None and not str(out).strip():
        raise ScenarioError("out", None, "the output folder is empty.", "give a folder path.")
    workers = check_executor(workers, scheduler, security)
    if scen.spec.replicates == 1:
        r = run(scen, out, on_interrupt="return")
        bad = check_expectations(r.summary, scen.spec.expect)
        reason = None if r.summary["completed"] else r.summary["stop_reason"]
        signum = _STOPPED_BY.get(reason)
        status = reason if signum is not None else "completed"
        return Check(
            scen.spec.name, [scen.spec.seed], [r.summary], bad, [], r.folder, status, signum, [reason]
        )
    folder = RUNS / study_name(scen) if out is None else Path(out)
    check_folder(folder, scen)  # before a worker starts
    executor = executor_for(workers, scheduler, security, folder)
    return run_replicates(scen, folder, executor, on_row=on_row, result=Check)


__all__ = ["Check", "check"]
