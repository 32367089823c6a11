"""The results table of a study: one row per point, written as the points finish.

Every row is appended to ``results.jsonl`` (flushed and synced) the moment its point ends, and
``results.parquet`` and ``results.csv`` are then rewritten whole (to a temporary file, then
renamed): a crash or a Ctrl-C leaves both tables valid and holding every point already done.
Past :data:`EVERY_ROW` rows the two tables are rewritten at most every :data:`MIN_INTERVAL_S`
(a rewrite grows with the table; the journal still has every row at once), and always at the end.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

#: The columns of every row besides the swept keys and the summary's values: the point's id,
#: whether it completed and why not, its wall time seen from the study (s, loading included),
#: its run folder (relative to the study's folder), whether it was taken from an earlier
#: sweep (``--resume``), and the error of a point that produced no summary.
ROW_COLUMNS = ("point", "completed", "stop_reason", "stop_message", "wall_s", "folder", "resumed", "error")
FILES = ("results.jsonl", "results.parquet", "results.csv")
#: Summary keys a row leaves out.
NOT_IN_ROWS = ("timeseries_units",)
#: Up to this many rows, both tables are rewritten after every row.
EVERY_ROW = 1000
#: Beyond it, at most one rewrite per this many seconds.
MIN_INTERVAL_S = 10.0


def flatten(value, prefix: str = "") -> dict:
    """The scalars of a JSON value under dotted names (``metrics.windows[4].slip.friction_use_max``).

    Mappings add ``.key``, lists ``[i]``; numbers, booleans, text and None are kept.
    """
    out: dict = {}
    if isinstance(value, dict):
        for k, v in value.items():
            out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    elif isinstance(value, list | tuple):
        for i, v in enumerate(value):
            out.update(flatten(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = value
    return out


def make_row(
    point,
    summary: dict | None,
    *,
    wall_s: float,
    folder: str,
    resumed: bool = False,
    stop_reason: str | None = None,
    stop_message: str | None = None,
    error: str | None = None,
) -> dict:
    """One row: the point's id and values, the row columns, then the summary flattened.

    ``stop_reason`` / ``stop_message`` replace the summary's (a point stopped by the study's
    timeout says ``timeout``); without a summary the point did not complete.
    """
    row = {"point": point.id}
    for k, v in point.values.items():
        row[k] = json.dumps(v) if isinstance(v, list) else v
    s = summary or {}
    row["completed"] = bool(s.get("completed", False)) and stop_reason is None
    row["stop_reason"] = stop_reason or s.get("stop_reason")
    row["stop_message"] = stop_message or s.get("stop_message")
    row["wall_s"] = float(wall_s)
    row["folder"] = folder
    row["resumed"] = resumed
    row["error"] = error
    # the units of the time series describe a file, not a result: they stay in the summary
    for k, v in flatten({k: v for k, v in s.items() if k not in NOT_IN_ROWS}).items():
        if k not in row:  # a swept key the summary repeats (time_scale, seed) keeps the point's value
            row[k] = v
    return row


def _column_type(values: list):
    present = [v for v in values if v is not None]
    if not present:
        return pa.null(), values
    if all(isinstance(v, bool) for v in present):
        return pa.bool_(), values
    if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.int64(), values
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in present):
        return pa.float64(), [None if v is None else float(v) for v in values]
    return pa.string(), [None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in values]


def arrow_table(rows: list[dict]) -> pa.Table:
    """The rows as an Arrow table: columns in first-seen order, each of one type (bool, int64,
    float64, or text where a column mixes kinds); a value a row lacks is null."""
    columns: dict[str, None] = {}
    for r in rows:
        for k in r:
            columns.setdefault(k, None)
    arrays = {}
    for name in columns:
        typ, values = _column_type([r.get(name) for r in rows])
        arrays[name] = pa.array(values, type=typ)
    return pa.table(arrays)


class ResultsTable:
    """The rows of a study, on disk after every point.

    Parameters
    ----------
    folder : Path
        The study's folder: ``results.jsonl``, ``results.parquet`` and ``results.csv`` there.
    order : sequence of str
        The point ids in the study's order (the tables are sorted by it).
    """

    def __init__(self, folder: Path, order):
        self.folder = Path(folder)
        self._rank = {pid: i for i, pid in enumerate(order)}
        self.rows: dict[str, dict] = {}
        self._written = 0.0
        self._journal = open(self.folder / "results.jsonl", "w", encoding="utf-8")

    def add(self, row: dict) -> None:
        """Keep a finished point's row: journal it, then rewrite both tables."""
        self.rows[row["point"]] = row
        self._journal.write(json.dumps(row, allow_nan=False) + "\n")
        self._journal.flush()
        os.fsync(self._journal.fileno())
        if len(self.rows) <= EVERY_ROW or time.monotonic() - self._written >= MIN_INTERVAL_S:
            self.write()

    def sorted_rows(self) -> list[dict]:
        return sorted(self.rows.values(), key=lambda r: self._rank.get(r["point"], len(self._rank)))

    def write(self) -> None:
        """Rewrite ``results.parquet`` and ``results.csv`` (each replaced whole, never half-written)."""
        self._written = time.monotonic()
        table = arrow_table(self.sorted_rows())
        for name, write in (("results.parquet", pq.write_table), ("results.csv", pacsv.write_csv)):
            tmp = self.folder / (name + ".tmp")
            write(table, tmp)
            os.replace(tmp, self.folder / name)

    def close(self) -> None:
        self._journal.close()


def read_results(folder) -> pa.Table:
    """A study's ``results.parquet`` as an Arrow table (``.to_pylist()`` for rows)."""
    return pq.read_table(Path(folder) / "results.parquet")


__all__ = [
    "EVERY_ROW",
    "FILES",
    "MIN_INTERVAL_S",
    "ROW_COLUMNS",
    "ResultsTable",
    "arrow_table",
    "flatten",
    "make_row",
    "read_results",
]
