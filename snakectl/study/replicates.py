"""A scenario's replicates: the scenario at the seeds ``seed``, ``seed + 1``, ..., run as a study
and held to its ``expect:`` bounds, each over its ``stat``
(:func:`snakectl.analysis.checks.check_replicates`).

A figure that spreads over the draws of a scenario's perturbations (a terrain, sensor noise), or
that a chaotic run moves with the last bits of a build, says nothing in one trajectory; its bound
is on a statistic of the replicates (the median, the share that completed).

The replicates' folder is a study's folder (``snakectl.Study.load`` reads it) with three more
files:
``scenario.yaml``, the scenario as resolved (overrides applied), which every replicate runs with
its own seed; ``study.yaml``, the study of those seeds; and ``check.json``, the verdict: each
bound's statistic with the value of every replicate, and the violations.
"""

from __future__ import annotations

import json
import re
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import yaml

from snakectl.analysis.checks import Statistic, Violation, check_replicates
from snakectl.io.errors import ScenarioError
from snakectl.io.run import strict_json
from snakectl.io.scenario import Scenario
from snakectl.study.points import Study, plan_study
from snakectl.study.sweep import STUDY_FILES, folder_info, sweep

#: What a replicate check writes besides a study's files.
REPLICATE_FILES = ("scenario.yaml", "study.yaml", "check.json")


def seeds_of(scen: Scenario) -> list[int]:
    """The replicates' seeds: ``seed`` to ``seed + replicates - 1``."""
    return list(range(scen.spec.seed, scen.spec.seed + scen.spec.replicates))


def study_name(scen: Scenario) -> str:
    """The study's name, ``NAME-replicates``, with any character a study's name may not hold
    (letters, digits, ``_.-``) written as ``_``: a scenario's name may hold spaces."""
    safe = re.sub(r"[^A-Za-z0-9_.-]", "_", scen.spec.name[:88])
    return f"{safe if safe[:1].isalnum() else 's' + safe}-replicates"


def check_replicable(scen: Scenario) -> None:
    """Refuse replicates that would all be the same run: the seed is all they differ in, and the
    scenario draws nothing from it (a run, a sweep, ignore ``replicates``: only a check runs them).

    Raises
    ------
    ScenarioError
    """
    spec = scen.spec
    if spec.replicates > 1 and not spec.perturbations.draws_from_seed():
        raise ScenarioError(
            str(scen.path),
            "replicates",
            f"the {spec.replicates} replicates would differ only in their seed, and this scenario draws "
            "nothing from it (no sensor noise, wheel-friction range or rough floor under perturbations): "
            "every replicate would be the same run.",
            "check it with replicates: 1, or add the random perturbation whose spread the bounds should "
            "cover.",
        )


def check_folder(out: Path, scen: Scenario) -> None:
    """Refuse a replicates' folder that is neither new, nor empty, nor an earlier replicate check
    of the same scenario (which :func:`prepare` empties): nothing a user put there is removed.

    Raises
    ------
    ScenarioError
    """
    check_replicable(scen)
    _clear(Path(out), study_name(scen), dry=True)


def _written(out: Path, name: str) -> list[Path] | None:
    """What an earlier replicate check of the study ``name`` wrote into ``out`` (every entry of the
    folder, each checked to be one), or None if the folder holds anything else: a file of the
    user's, another study's results, a point folder its ``study.json`` does not list."""
    entries = sorted(out.iterdir())
    info = folder_info(out)
    if info is None:  # stopped before its sweep began: only its two inputs, naming this study
        try:
            began = yaml.safe_load((out / "study.yaml").read_text(encoding="utf-8")).get("name")
        except (OSError, yaml.YAMLError, AttributeError):
            began = None
        ok = began == name and {e.name for e in entries} <= set(REPLICATE_FILES[:2])
        return entries if ok else None
    if info["study"] != name:
        return None
    points = {p.get("id") for p in info.get("points", []) if isinstance(p, dict)}
    figures = {Path(f).name for f in info.get("figures", [])}
    allowed = {
        "points": lambda e: e.is_dir() and e.name in points,
        "workers": lambda e: e.is_file() and re.fullmatch(r"worker-\d+\.log", e.name) is not None,
        "figures": lambda e: e.is_file() and e.name in figures,
    }
    for e in entries:
        if e.is_symlink():
            return None
        if e.name in allowed:
            if not e.is_dir() or not all(allowed[e.name](f) for f in e.iterdir()):
                return None
        elif e.name not in (*STUDY_FILES, *REPLICATE_FILES) or not e.is_file():
            return None
    return entries


def _clear(out: Path, name: str, dry: bool = False) -> None:
    if not out.exists():
        return
    if not out.is_dir():
        raise ScenarioError(
            str(out), None, "the output path exists and is not a folder.", "give --out a folder path."
        )
    written = _written(out, name)
    if written is None:
        raise ScenarioError(
            str(out),
            None,
            "the folder is not empty and does not hold an earlier replicate check of this scenario alone, "
            "which is all a check replaces.",
            "give --out a new or empty folder (default runs/NAME-replicates), or move your files out of it.",
        )
    if dry:
        return
    for path in written:
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()


def prepare(scen: Scenario, out: Path) -> Study:
    """Write the replicates' scenario and study into ``out`` and plan the study.

    Parameters
    ----------
    scen : Scenario
        With ``replicates`` >= 1 and its overrides applied.
    out : Path
        The folder: new, empty, or an earlier replicate check of this scenario (emptied first).

    Returns
    -------
    Study
        One point per seed.
    """
    check_replicable(scen)
    name = study_name(scen)
    _clear(out, name)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(
            str(out), None, f"the folder cannot be created ({exc.strerror}).", "give a writable --out."
        ) from None
    seeds = seeds_of(scen)
    data = {
        "name": name,
        "description": f"The {len(seeds)} replicates of {scen.spec.name} (seeds {seeds[0]} to {seeds[-1]}), "
        "held to its expect: bounds by snakectl check.",
        "base": "scenario.yaml",
        "set": {"outputs.figures": False},
        "seeds": seeds,
        "outputs": {"recordings": "failed"},
    }
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True)
    # the study first: a check stopped before its sweep began leaves a folder that names its study
    (out / "study.yaml").write_text(text, encoding="utf-8")
    resolved = scen.spec.model_dump(mode="json")
    (out / "scenario.yaml").write_text(
        f"# {scen.spec.name} as resolved from {scen.path} (overrides applied): the scenario every\n"
        "# replicate of this folder runs, each at its own seed.\n"
        + yaml.safe_dump(resolved, sort_keys=False, allow_unicode=True),
        encoding="utf-8",
    )
    return plan_study(out / "study.yaml", text, data)


@dataclass
class Verdict:
    """A scenario's verdict against its bounds, over one run or its replicates (its fields are
    documented where the API exports it, :class:`snakectl.api.check.Check`)."""

    scenario: str
    seeds: list[int]
    summaries: list[dict | None]
    violations: list[Violation]
    statistics: list[Statistic]
    folder: Path
    status: str = "completed"
    signum: int | None = None
    stop_reasons: list[str | None] = field(default_factory=list)

    @property
    def holds(self) -> bool:
        """Every run ended and every bound held."""
        return self.status == "completed" and not self.violations


def _summary(folder: Path) -> dict | None:
    try:
        return json.loads((folder / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def run_replicates(scen: Scenario, out, executor, on_row=None, result=Verdict) -> Verdict:
    """Run a scenario's replicates on an executor and hold them to the scenario's bounds.

    Parameters
    ----------
    scen : Scenario
    out : str or Path
        The folder (:func:`prepare`).
    executor : Executor
        :class:`~snakectl.study.pool.LocalPool` or :class:`~snakectl.study.cluster.DaskExecutor`.
    on_row : callable, optional
        ``on_row(row, done, total)`` as each replicate finishes (row None once at the start).
    result : type
        :class:`Verdict` or a subclass: the type returned.

    Returns
    -------
    Verdict
        Also when a signal stopped the replicates: its ``status`` says so, and the bounds are
        evaluated on the replicates that finished.
    """
    out = Path(out)
    plan = prepare(scen, out)
    outcome = sweep(plan, out, executor, on_row=on_row, inputs=REPLICATE_FILES[:2])
    seeds = seeds_of(scen)
    by_id = {r["point"]: r for r in outcome.rows}
    summaries = [_summary(out / "points" / p.id) for p in plan.points]
    reasons = [
        None if s is not None and s.get("completed") is True else (by_id.get(p.id) or {}).get("stop_reason")
        for p, s in zip(plan.points, summaries, strict=True)
    ]
    violations, statistics = check_replicates(summaries, seeds, scen.spec.expect, reasons)
    verdict = result(
        scen.spec.name, seeds, summaries, violations, statistics, out, outcome.status, outcome.signum, reasons
    )
    record = {
        "scenario": scen.spec.name,
        "scenario_file": str(scen.path),
        "seeds": seeds,
        "status": outcome.status,
        "completed": sum(1 for why in reasons if why is None),
        "holds": verdict.holds,
        "stop_reasons": reasons,
        "bounds": [
            {
                **{k: v for k, v in e.model_dump(mode="json").items() if v is not None},
                **{k: v for k, v in asdict(st).items() if k != "where"},
                "where": st.where,
            }
            for e, st in zip(scen.spec.expect, statistics, strict=True)
        ],
        "violations": [asdict(v) for v in violations],
    }
    text = json.dumps(strict_json(record), indent=2, allow_nan=False)
    (out / "check.json").write_text(text + "\n", encoding="utf-8")
    return verdict


__all__ = [
    "REPLICATE_FILES",
    "Verdict",
    "check_folder",
    "check_replicable",
    "prepare",
    "run_replicates",
    "seeds_of",
    "study_name",
]
