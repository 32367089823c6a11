"""Running a study: its points on an executor, the table written as they finish, the figures.

The study's folder holds ``study.json`` (the study's text, its resolved points, the versions,
start and end), ``results.parquet``, ``results.csv`` and ``results.jsonl`` (a row per point),
``points/ID/`` (each point's run folder), ``figures/`` and ``workers/`` (the workers' logs).
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
import uuid
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from snakectl.core import signals
from snakectl.io.errors import ScenarioError
from snakectl.io.run import source_digest, versions
from snakectl.study.points import Point, Study
from snakectl.study.table import FILES, ResultsTable, make_row

#: What a study writes in its folder (besides ``points/``, ``figures/`` and ``workers/``).
STUDY_FILES = ("study.json", *FILES)


@dataclass
class SweepOutcome:
    """What :func:`sweep` returns.

    Attributes
    ----------
    rows : list of dict
        One per point, in the study's order (as in ``results.parquet``).
    folder : Path
    status : str
        ``completed`` (every point ran, whatever its result), ``interrupted`` or ``terminated``
        (a signal stopped the study), or ``incomplete`` (points without a row: an executor failed).
    signum : int or None
        The signal that stopped the study.
    figures : list of str
        The figure files written, relative to the folder.
    """

    rows: list[dict]
    folder: Path
    status: str
    signum: int | None = None
    figures: list[str] = field(default_factory=list)

    @property
    def failed(self) -> list[dict]:
        return [r for r in self.rows if not r["completed"]]


def folder_info(out: Path) -> dict | None:
    """The ``study.json`` of a study's folder, or None where there is none that reads as one."""
    try:
        info = json.loads((out / "study.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return info if isinstance(info, dict) and "study" in info else None


def check_folder(out: Path, study: Study, resume: bool, inputs: tuple[str, ...] = ()) -> None:
    """Refuse a folder that holds something other than this study's earlier sweep, or one that
    holds it without ``--resume`` (a sweep never overwrites results it was not asked to continue).
    ``inputs``: files of the folder that the study itself reads (its study and scenario file).

    Raises
    ------
    ScenarioError
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise ScenarioError(
            str(out),
            None,
            "the output path exists and is not a folder.",
            "give --out (out= in Python) a folder path.",
        )
    entries = sorted(set(os.listdir(out)) - set(inputs))
    if not entries:
        return
    info = folder_info(out)
    if info is None:
        raise ScenarioError(
            str(out),
            None,
            "the folder is not empty and holds no study.json of a snakectl study "
            f"({', '.join(entries[:3])}...).",
            "give --out (out=) a new or empty folder.",
        )
    if resume and info["study"] != study.name:
        raise ScenarioError(
            str(out),
            None,
            f"the folder holds the results of another study, {info['study']!r}, not {study.name!r}.",
            "give --out this study's own folder (default runs/study-NAME), or a new one.",
        )
    if not resume:
        raise ScenarioError(
            str(out),
            None,
            f"the folder holds the results of the study {info['study']!r} "
            f"({len(info.get('points', []))} points).",
            "give --resume (resume=True in Python) to continue it (points already done with the same "
            "scenario are kept), or another --out (out=).",
        )


def _done_before(folder: Path, point: Point) -> dict | None:
    """The summary of an earlier run of this point that completed with the same resolved scenario."""
    try:
        s = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if (
        isinstance(s, dict)
        and s.get("completed") is True
        and s.get("settings_sha256") == point.digest
        and (s.get("versions") or {}).get("snakectl_sources") == source_digest()
    ):
        return s
    return None


def _task(study: Study, point: Point, out: Path, sweep_id: str, kind: str = "run") -> dict:
    rec = study.spec.outputs.recordings
    return {
        "kind": kind,
        "sweep": sweep_id,
        "point": point.id,
        "nonce": uuid.uuid4().hex[:8],
        "base": str(study.base),
        "overrides": point.overrides,
        "out": str((out / "points" / point.id).resolve()),
        "artifacts": rec,  # the same three words as run_scenario's
    }


def _warm_tasks(study: Study, points: list[Point], out: Path, sweep_id: str) -> list[dict]:
    """One short run per kind of point (plant, controller, control mode) to build the kernels."""
    seen: dict[str, Point] = {}
    for p in points:
        seen.setdefault(p.kind, p)
    return [_task(study, p, out, sweep_id, kind="warm") for p in seen.values()]


def _row(point: Point, reply: dict, wall_s: float, timeout_s) -> dict:
    s = reply.get("summary")
    stop_reason = reply.get("stop_reason")
    message = reply.get("error")
    if reply.get("timed_out") and not (s or {}).get("completed"):  # not one that ended as time ran out
        stop_reason = "timeout"
        got = (s or {}).get("stop_message")
        message = (
            f"stopped at timeout_s = {timeout_s:g} s of wall time" + (f" ({got})" if got else "")
            if s
            else message
        )
    return make_row(
        point,
        s,
        wall_s=wall_s,
        folder=f"points/{point.id}",
        stop_reason=stop_reason,
        stop_message=message if stop_reason else None,
        error=reply.get("error"),
    )


def _write_info(out: Path, info: dict) -> None:
    tmp = out / "study.json.tmp"
    tmp.write_text(json.dumps(info, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    os.replace(tmp, out / "study.json")


def sweep(
    study: Study, out, executor, resume: bool = False, on_row=None, inputs: tuple[str, ...] = ()
) -> SweepOutcome:
    """Run every point of a study and write its folder.

    Parameters
    ----------
    study : Study
        From :func:`snakectl.study.points.load_study`.
    out : str or Path
        The study's folder (created; see :func:`check_folder`).
    executor : Executor
        :class:`~snakectl.study.pool.LocalPool` or :class:`~snakectl.study.cluster.DaskExecutor`.
    resume : bool
        Keep the points whose folder holds a completed summary of the same resolved scenario,
        run by the same sources of snakectl (their rows say ``resumed: true``); run the others,
        those that did not complete included.
    on_row : callable, optional
        ``on_row(row, done, total)`` as each point finishes (progress).
    inputs : tuple of str
        Files already in ``out`` that the study reads (:func:`check_folder`).

    Returns
    -------
    SweepOutcome
        Also when SIGINT or SIGTERM stopped the study: the points that finished are in the table,
        those that were running end as rows that say so, the others have no row.
    """
    from snakectl.study.figures import write_figures

    out = Path(out)
    check_folder(out, study, resume, inputs)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(
            str(out),
            None,
            f"the study's folder cannot be created ({exc.strerror}).",
            "give --out (out=) a writable folder path.",
        ) from None
    started = datetime.now(UTC)
    info = {
        "study": study.name,
        "study_file": str(study.path),
        "study_text": study.text,
        "base": str(study.base),
        "base_text": study.base.read_text(encoding="utf-8"),
        "swept": study.swept,
        "points": [
            {
                "id": p.id,
                "values": p.values,
                "overrides": p.overrides,
                "settings_sha256": p.digest,
                "folder": f"points/{p.id}",
                **({"refused": p.refused} if p.refused is not None else {}),
            }
            for p in study.points
        ],
        "executor": executor.describe(),
        "resume": resume,
        "versions": versions("pyarrow", "dask", "distributed"),
        "command": " ".join(sys.argv),
        "started_utc": started.isoformat(),
        "finished_utc": None,
        "status": "running",
        "figures": [],
    }
    _write_info(out, info)
    table = ResultsTable(out, [p.id for p in study.points])
    by_id = {p.id: p for p in study.points}
    pending = []
    for p in study.points:
        before = _done_before(out / "points" / p.id, p) if resume else None
        if p.refused is not None:  # its seed's draw cannot run: a row that says so, nothing started
            table.add(_row(p, {"stop_reason": "bad_input", "error": p.refused}, 0.0, None))
        elif before is not None:
            table.add(
                make_row(
                    p,
                    before,
                    wall_s=before.get("timing", {}).get("wall_s") or 0.0,
                    folder=f"points/{p.id}",
                    resumed=True,
                )
            )
        else:
            pending.append(p)
    total = len(study.points)
    if on_row is not None:
        on_row(None, len(table.rows), total)
    timeout_s = study.spec.timeout_s
    sweep_id = uuid.uuid4().hex
    tasks = [_task(study, p, out, sweep_id) for p in pending]
    t_start = time.perf_counter()
    signum = None
    n0 = len(signals.received())
    try:
        executor.start(tasks, _warm_tasks(study, pending, out, sweep_id), timeout_s)
    except KeyboardInterrupt:  # while the kernels were built: no point had started
        got = signals.received()[n0:]
        signum = got[0] if got else signal.SIGINT
        executor.interrupt(signum)
    while True:
        try:
            row = None
            with signals.atomic():  # a reply taken is a row written; a signal waits for both
                item = executor.poll()
                if item is not None:
                    task, reply = item
                    p = by_id[task["point"]]
                    row = _row(p, reply, reply.get("wall_s", time.perf_counter() - t_start), timeout_s)
                    table.add(row)
            if row is None:
                if executor.finished():
                    break
                continue
            if on_row is not None:
                on_row(row, len(table.rows), total)
        except KeyboardInterrupt:
            if signum is None:
                got = signals.received()[n0:]
                signum = got[0] if got else signal.SIGINT
                with signals.deferred():  # a second Ctrl-C must not lose the rows still coming
                    executor.interrupt(signum)
    executor.close()
    table.close()
    with signals.deferred():
        rows = table.sorted_rows()
        table.write()
        figures, figure_errors = write_figures(study, rows, out / "figures")
        status = "completed" if signum is None else signals.STOP_SIGNALS.get(signum, "interrupted")
        if status == "completed" and len(rows) < total:  # an executor lost points: say so, never "completed"
            status = "incomplete"
        info.update(
            finished_utc=datetime.now(UTC).isoformat(),
            status=status,
            figures=[f"figures/{f}" for f in figures],
            figures_failed=figure_errors,
            counts={
                "points": total,
                "rows": len(rows),
                "completed": sum(1 for r in rows if r["completed"]),
                "not_completed": sum(1 for r in rows if not r["completed"]),
                "resumed": sum(1 for r in rows if r["resumed"]),
            },
        )
        _write_info(out, info)
    return SweepOutcome(rows=rows, folder=out, status=status, signum=signum, figures=info["figures"])


def redraw(study: Study, out) -> list[str]:
    """Draw the study's figures again from the results table in ``out`` (after editing
    ``outputs.figures``); returns the files written, relative to ``out``.

    Raises
    ------
    ScenarioError
        ``out`` holds no results table.
    """
    from snakectl.study.figures import write_figures
    from snakectl.study.table import read_results

    out = Path(out)
    if not (out / "results.parquet").is_file():
        raise ScenarioError(
            str(out),
            None,
            "the folder holds no results.parquet.",
            "give --out the folder of a study that ran.",
        )
    rows = read_results(out).to_pylist()
    names, errors = write_figures(study, rows, out / "figures")
    for name, err in errors.items():
        print(f"snakectl: the figure {name} could not be drawn: {err}", file=sys.stderr)
    return [f"figures/{f}" for f in names]


__all__ = ["STUDY_FILES", "SweepOutcome", "check_folder", "folder_info", "redraw", "sweep"]
