"""The command line of snakectl.

``snakectl run SCENARIO... [--out DIR] [--plant P] [--set key=value ...] [--progress MODE]`` runs
scenarios headless (a progress bar on a terminal); ``snakectl check ...`` runs them and holds
each to its ``expect:`` bounds; ``snakectl validate SCENARIO...`` checks the files against the
schema; ``snakectl tf-check SCENARIO...`` prints the transversality certificate over the
reference shapes a scenario visits; ``snakectl view SCENARIO [--speed S]`` runs a MuJoCo
scenario live in MuJoCo's viewer (a display needed; without one, exit 2 with where to look
instead); ``snakectl compare RUN_DIR... [--out DIR]`` overlays run folders in figures and one
recording file; ``snakectl episode SCENARIO [--policy tf|random] [--out DIR]`` runs a MuJoCo
scenario as an environment episode (:mod:`snakectl.envs`) under the TF law or random actions and
writes its run folder; ``snakectl --version`` prints the package's version.
``--plugin MODULE`` (any command, repeatable) imports a module or a ``.py`` file first, so that
the components it registers can be named in scenarios (``docs/extending.md``).

Exit status: 0 when every run completed (check: every bound held; tf-check: every margin above
the threshold; --version); 1 when a run stopped early or failed (its folder still holds what it
recorded and a summary saying why; check: a bound violated; tf-check: a margin below the
threshold; a run folder that could not be written for lack of space); a batch goes on after a
failed run. 2 for input that cannot be run (a missing or malformed scenario, an unknown key, a
value out of range, a singular initial shape, a scenario name that is not one safe folder name,
two scenarios of a batch with the same name, an --out that is empty, not writable or a folder
snakectl did not write): then a one-paragraph message names the file, the key and the fix, and
no run folder is written. 130 on SIGINT (Ctrl-C) and 143 on SIGTERM, in any phase: the run in
progress ends with a summary that says ``completed: false``, ``stop_reason: interrupted`` or
``terminated`` and its ``stop_phase`` (or, before any run started, with nothing written), and
the batch stops there.

With ``--progress lines`` the command announces on stderr ``snakectl: phase imports`` as it
starts, then for each run ``NAME: phase P`` as the run enters each phase P of
:data:`snakectl.io.run.PHASES` (compile, govern, settle, loop, metrics, figures, recording), besides
``NAME: started`` and a line per tenth of the loop.
"""

from __future__ import annotations

import argparse
import hashlib
import importlib
import importlib.util
import itertools
import math
import shlex
import sys
import traceback
from importlib import metadata
from pathlib import Path

from snakectl.core import signals

if __name__ == "__main__":  # python -m: before the slower imports below (main installs them too)
    signals.install()

import yaml

from snakectl.analysis.slip import NON_SLIP_LATERAL_RMS_PCT
from snakectl.core import registry
from snakectl.io.errors import RunWriteError, ScenarioError
from snakectl.study.fastest import DEFAULT_LADDER

EXIT_OK = 0
EXIT_RUN_STOPPED = 1
EXIT_BAD_INPUT = 2


def _parse_sets(items: list[str]) -> dict:
    from snakectl.io.loading import CommandLineValue

    out = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ScenarioError(
                "--set",
                item,
                "an override must be written key=value.",
                "write e.g. --set control_rate_hz=1000.",
            )
        # parsed by the loader once the key's type is known: name=123 stays the text "123"
        out[key] = CommandLineValue(raw, item)
    return out


class _Progress:
    """Progress on stderr: a one-line bar (``bar``, the default on a terminal), a line per tenth
    of the run (``lines``, for logs), or nothing (``none``, the default otherwise)."""

    def __init__(self, label: str, mode: str | None):
        self.label = label
        self.mode = mode or ("bar" if sys.stderr.isatty() else "none")
        self._tenth = -1

    def started(self) -> None:
        if self.mode == "lines":
            print(f"{self.label}: started", file=sys.stderr, flush=True)

    def phase(self, name: str) -> None:
        """``NAME: phase P`` (``lines`` only) as the run enters phase P: scripts wait on it."""
        if self.mode == "lines":
            print(f"{self.label}: phase {name}", file=sys.stderr, flush=True)

    def __call__(self, k: int, n: int) -> None:
        frac = k / max(1, n - 1)
        if self.mode == "bar":
            bar = "#" * int(30 * frac)
            sys.stderr.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}%")
            sys.stderr.flush()
        elif self.mode == "lines" and k > 0 and int(10 * frac) > self._tenth:
            self._tenth = int(10 * frac)
            print(f"{self.label}: {100 * frac:.0f}% ({k} of {n} control steps)", file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.mode == "bar":
            sys.stderr.write("\r" + " " * (len(self.label) + 40) + "\r")


def _mapping(text: str):
    """A --set value read as a YAML mapping, or None."""
    from snakectl.io.loading import parse_yaml

    try:
        value = parse_yaml(text)
    except yaml.YAMLError:
        return None
    return value if isinstance(value, dict) else None


def _overrides(args) -> dict:
    # --plant replaces the file's plant mapping first; --set plant.x=... then applies to it
    overrides = {"plant": {"type": args.plant}} if getattr(args, "plant", None) else {}
    for key, value in _parse_sets(args.set or []).items():
        mapping = _mapping(value) if key == "plant" and "plant" in overrides else None
        if isinstance(mapping, dict):
            overrides["plant"] = {**mapping, "type": args.plant}
        else:
            overrides[key] = value
    return overrides


def _report(scen, s: dict, out: Path) -> str:
    m = s["metrics"]
    state = "completed" if s["completed"] else f"STOPPED ({s['stop_message']})"
    parts = [f"{scen.spec.name}: {state}", f"t = {s['duration_s']:.3f} s"]
    if m is None:
        return "; ".join([*parts, f"-> {out}"])
    if m["z_norm_max"] is not None:
        parts.append(f"max ||z|| = {m['z_norm_max']:.4g}")
    parts += [
        f"max position error = {m['position_error_max_m']:.4g} m",
        f"|phi| max = {m['phi_abs_max_rad']:.3f} rad",
        f"min |phi1 - phi2| = {m['phi_gap_min_rad']:.3f} rad",
    ]
    if "slip" in m:
        sl = m["slip"]
        parts += [
            f"worst wheel lateral slip RMS = {sl['worst_wheel_lateral_rms_pct']:.3g} % of speed",
            f"max lift-off fraction = {sl['liftoff_fraction_max']:.3g}",
            f"max friction use = {sl['friction_use_max']:.3g}",
        ]
    parts.append(f"wall {s['timing']['wall_s']:.2f} s -> {out}")
    line = "; ".join(parts)
    verdict = (m.get("slip") or {}).get("non_slip")
    return line if verdict is None else line + "\n" + _non_slip_line(m["slip"], verdict)


def _non_slip_line(slip: dict, verdict: dict) -> str:
    """The physics run's verdict on the kinematic model's non-slip assumption, in one line."""
    lat, lift = slip["worst_wheel_lateral_rms_pct"], slip["liftoff_fraction_max"]
    drift = (slip.get("replay_drift") or {}).get("position_max_pct_of_path")
    if verdict["holds"] is None:
        return (
            "  non-slip assumption: not measured (the wheels did not move enough to compare slip with speed)"
        )
    head = "holds" if verdict["holds"] else "DOES NOT HOLD"
    lifted = (
        "no wheel lifted off" if lift == 0.0 else f"a wheel off the floor {100 * lift:.3g} % of the steps"
    )
    text = (
        f"  non-slip assumption {head}: worst wheel lateral slip RMS {lat:.3g} % of speed "
        f"(criterion < {verdict['lateral_rms_pct_bound']:g} %), {lifted}"
    )
    return text + (f"; the kinematic replay drifts {drift:.3g} % of the path" if drift is not None else "")


def _replicated(args, scen) -> bool:
    """A check of a scenario with replicates runs them as a study (:func:`snakectl.check`)."""
    return getattr(args, "command", None) == "check" and scen.spec.replicates > 1


def _run_folder(args, scen, n_scenarios: int) -> Path:
    from snakectl.study.replicates import study_name

    name = study_name(scen) if _replicated(args, scen) else scen.spec.name
    if args.out is None:
        return Path("runs") / name
    if n_scenarios == 1:
        return Path(args.out)
    return Path(args.out) / scen.spec.name


def _check_folders(args, scenarios) -> list[Path]:
    """The run folder of each scenario, refused before anything runs if two scenarios would
    share one or a folder cannot be used (:func:`snakectl.io.run.stale_files`)."""
    from snakectl.io.run import stale_files

    folders = [_run_folder(args, scen, len(scenarios)) for scen in scenarios]
    first: dict[Path, object] = {}
    for scen, out in zip(scenarios, folders, strict=True):
        other = first.setdefault(out, scen)
        if other is not scen:
            raise ScenarioError(
                str(scen.path),
                "name",
                f"the name {scen.spec.name!r} is also the name of {other.path} in this batch: both runs "
                f"would write the folder {out}.",
                "give each scenario of a batch its own name (or run them one at a time with --out).",
            )
    for scen, out in zip(scenarios, folders, strict=True):
        if _replicated(args, scen):
            from snakectl.study.replicates import check_folder

            check_folder(out, scen)
        else:
            stale_files(out)
    return folders


def _signalled(got: tuple[int, ...], name: str, out: Path, rest: list[str]) -> int:
    """The batch stops at the first signal: say where, and exit 128 + the signal's number."""
    left = f"; not run: {', '.join(rest)}" if rest else ""
    state = (
        "its summary says where it stopped"
        if (out / "summary.json").is_file()
        else "no summary was written, it holds no result"
    )
    print(
        f"snakectl: {signals.name(got[0])} received during the run {name}: the batch stops ({out}: "
        f"{state}){left}.",
        file=sys.stderr,
    )
    return signals.exit_status(got[0])


def _run_all(args, check: bool) -> int:
    from snakectl.analysis.checks import check_expectations
    from snakectl.api.run import run
    from snakectl.api.scenario import load_scenario
    from snakectl.io.budget import check_budget

    if args.out is not None and not args.out.strip():
        raise ScenarioError(
            "--out",
            None,
            "the output folder is empty.",
            "give --out a folder path, or leave it out (runs/NAME).",
        )
    overrides = _overrides(args)
    if getattr(args, "replicates", None) is not None:
        from snakectl.io.loading import CommandLineValue

        overrides["replicates"] = CommandLineValue(str(args.replicates), f"replicates={args.replicates}")
    # every file and every run folder is checked before anything runs: bad input runs nothing
    scenarios = [load_scenario(p, overrides) for p in args.scenarios]
    if getattr(args, "workers", None) is not None:
        from snakectl.api.study import check_executor

        check_executor(args.workers, None, None)
    folders = _check_folders(args, scenarios)
    for scen, out in zip(scenarios, folders, strict=True):  # memory and disk, before any run
        check_budget(scen, out, scen.build_controller().signals.size)
    status = EXIT_OK
    for i, (scen, out) in enumerate(zip(scenarios, folders, strict=True)):
        rest = [s.spec.name for s in scenarios[i + 1 :]]
        if _replicated(args, scen):
            code = _check_replicates(args, scen, out, rest)
            if code >= 128:  # a signal stops the batch
                return code
            status = max(status, code)
            continue
        bar = _Progress(scen.spec.name, args.progress)
        n0 = len(signals.received())
        try:
            outcome = run(
                scen, out, progress=bar, on_start=bar.started, on_phase=bar.phase, on_interrupt="return"
            )
            bar.done()
        except KeyboardInterrupt:  # a signal where the run could not catch it (e.g. a second one)
            bar.done()
            return _signalled(signals.received()[n0:] or (2,), scen.spec.name, out, rest)
        except ScenarioError as exc:
            bar.done()
            print(exc.message, file=sys.stderr)
            status = max(status, EXIT_BAD_INPUT)
            continue
        except RunWriteError as exc:
            bar.done()
            print(exc.message, file=sys.stderr)
            status = max(status, exc.status)
            continue
        except Exception as exc:  # a failing run must not stop the batch; report it and go on
            bar.done()
            if signals.received()[n0:]:  # a library turned the signal into its own error
                return _signalled(signals.received()[n0:], scen.spec.name, out, rest)
            print(
                f"{scen.spec.name}: FAILED ({type(exc).__name__}: {exc}); "
                f"the run folder {out} has no summary.",
                file=sys.stderr,
            )
            status = max(status, EXIT_RUN_STOPPED)
            continue
        s = outcome.summary
        got = signals.received()[n0:]
        with signals.deferred():  # the report of a run that a signal stopped is printed whole
            print(_report(scen, s, out), flush=True)
        if got:
            return _signalled(got, scen.spec.name, out, rest)
        if not s["completed"] and not check:
            status = max(status, EXIT_RUN_STOPPED)
        if check:  # a check fails on a violated bound only (a scenario may expect its run to stop)
            bad = check_expectations(s, scen.spec.expect)
            for v in bad:
                print(f"  VIOLATED {scen.spec.name}: {v.where} {v.message}")
            if bad:
                status = max(status, EXIT_RUN_STOPPED)
            else:
                print(f"  {scen.spec.name}: all {len(scen.spec.expect)} expectations hold")
    return status


def _check_replicates(args, scen, out: Path, rest: list[str]) -> int:
    """A check over a scenario's replicates: the verdict of each bound, with its spread."""
    import time

    from snakectl.api.check import check

    bar = _SweepProgress(f"{scen.spec.name} replicates", args.progress)
    t0 = time.perf_counter()
    try:
        result = check(scen, out, workers=args.workers, on_row=bar)
    except ScenarioError as exc:
        bar.done()
        print(exc.message, file=sys.stderr)
        return EXIT_BAD_INPUT
    bar.done()
    n = len(result.seeds)
    stopped = [(seed, why) for seed, why in zip(result.seeds, result.stop_reasons, strict=True) if why]
    done = n - len(stopped)
    why = ", ".join(f"seed {seed}: {reason}" for seed, reason in stopped)
    print(
        f"{scen.spec.name}: {n} replicates (seeds {result.seeds[0]} to {result.seeds[-1]}): {done} completed"
        + (f", {n - done} not ({why})" if done < n else "")
        + f"; wall {time.perf_counter() - t0:.1f} s -> {result.folder}",
        flush=True,
    )
    for e, st in zip(scen.spec.expect, result.statistics, strict=True):
        bound = " and ".join(
            f"{k} {getattr(e, k)!r}" for k in ("min", "max", "equals") if getattr(e, k) is not None
        )
        if st.stat == "each":
            head = f"{'every' if st.holds else 'not every'} replicate holds {bound}"
        else:
            value = "none" if st.value is None else f"{st.value:.4g}"
            head = f"{st.stat} {value} {'holds' if st.holds else 'breaks'} {bound}"
        spread = st.spread()
        print(f"  {st.where}: {head}" + (f" ({spread})" if spread else ""))
    if result.signum is not None:
        left = f"; not run: {', '.join(rest)}" if rest else ""
        print(
            f"snakectl: {signals.name(result.signum)} received during the replicates of {scen.spec.name}: "
            f"the batch stops ({out}/check.json holds the bounds over the replicates that finished){left}.",
            file=sys.stderr,
        )
        return signals.exit_status(result.signum)
    for v in result.violations:
        print(f"  VIOLATED {scen.spec.name}: {v.where} {v.message}")
    if result.status != "completed":
        print(f"  {scen.spec.name}: the replicates did not all run ({result.status}).")
        return EXIT_RUN_STOPPED
    if result.violations:
        return EXIT_RUN_STOPPED
    print(f"  {scen.spec.name}: all {len(scen.spec.expect)} expectations hold over {n} replicates")
    return EXIT_OK


def _cmd_run(args) -> int:
    return _run_all(args, check=False)


def _cmd_check(args) -> int:
    return _run_all(args, check=True)


def _cmd_episode(args) -> int:
    """One environment episode under a policy, written as a run folder."""
    import snakectl.envs as envs

    for flag, value in (("--scale", args.scale), ("--seed", args.seed)):
        if value is not None and args.policy != "random":
            raise ScenarioError(
                flag,
                None,
                f"{flag} sets the random policy; the TF law draws nothing.",
                "drop it, or use --policy random.",
            )
    scale = 1.0 if args.scale is None else args.scale
    if not 0.0 < scale <= 1.0:
        raise ScenarioError(
            "--scale", None, f"the share of the action range is {scale:g}.", "give one in (0, 1]."
        )
    env = envs.load(args.scenario, **_overrides(args))
    scen = env.task.scenario
    if args.policy == "tf":
        policy = envs.tf_policy(env)
    else:
        policy = envs.random_policy(env, seed=0 if args.seed is None else args.seed, scale=scale)
    label = args.policy if args.policy == "tf" else f"random-seed{policy.seed}"
    out = Path(args.out) if args.out else Path("runs") / f"{scen.spec.name}-episode-{label}"
    bar = _Progress(f"{scen.spec.name} ({args.policy} policy)", args.progress)
    n0 = len(signals.received())
    try:
        outcome = envs.record_episode(env, policy, out, progress=bar)
    except RunWriteError as exc:
        bar.done()
        print(exc.message, file=sys.stderr)
        return exc.status
    bar.done()
    s = outcome.summary
    ep = s["episode"]
    tail = f"{ep['actions']} actions of the {ep['policy']} policy, return {ep['return']:.6g}"
    print(f"{_report(scen, s, out)}; {tail}", flush=True)
    got = signals.received()[n0:]
    if got:
        return signals.exit_status(got[0])
    return EXIT_OK if s["completed"] else EXIT_RUN_STOPPED


def _cmd_list(args) -> int:
    """The shipped scenarios and studies, with what each is for."""
    from snakectl.io import shipped

    kinds = [{"scenarios": "scenario", "studies": "study"}[args.kind]] if args.kind else ["scenario", "study"]
    for i, kind in enumerate(kinds):
        entries = shipped.catalog(kind)
        verb = "snakectl run NAME" if kind == "scenario" else "snakectl sweep NAME"
        print(
            ("\n" if i else "")
            + f"shipped {shipped.KINDS[kind]} ({verb}; a path to a file of your own works too):"
        )
        width = max(len(e.name) for e in entries)
        for e in entries:
            plant = f"{e.plant:<10}" if e.plant else ""
            print(f"  {e.name:<{width}}  {plant}{e.path if args.paths else e.description}")
        print(f"  (the files: {shipped.folder(kind)})")
    return EXIT_OK


def _cmd_validate(args) -> int:
    from snakectl.api.scenario import load_scenario

    status = EXIT_OK
    overrides = _overrides(args)
    for p in args.scenarios:
        try:
            scen = load_scenario(p, overrides)
        except ScenarioError as exc:
            print(exc.message, file=sys.stderr)
            status = EXIT_BAD_INPUT
            continue
        print(
            f"{p}: valid ({scen.spec.name}: {scen.spec.plant.type} plant, {scen.spec.controller.type} "
            f"controller, {'at most ' if scen.governed else ''}{scen.duration:g} s"
            f"{' (the governor sets it)' if scen.governed else ''}, {len(scen.spec.expect)} expectations)"
        )
    return status


def _cmd_view(args) -> int:
    from snakectl.api.scenario import load_scenario
    from snakectl.io.live import display_problem, view_scenario

    scen = load_scenario(args.scenario, _overrides(args))
    if scen.spec.plant.type != "mujoco":
        raise ScenarioError(
            str(scen.path),
            "plant",
            "snakectl view shows the MuJoCo scene, and this scenario runs on the "
            f"{scen.spec.plant.type} plant.",
            "add --plant mujoco, or run it with `snakectl run` and open its recording.",
        )
    problem = display_problem()
    if problem is not None:
        name = scen.spec.name
        print(
            f"snakectl view: {problem}, so the live viewer cannot open a window. Run the scenario "
            f"headless and look at its recording instead: `snakectl run {args.scenario}` writes "
            f"runs/{name}/recording.rrd; open it with `rerun runs/{name}/recording.rrd` on a machine "
            f"with a display, or serve it to a browser with `rerun --serve-web --bind 127.0.0.1 "
            f"runs/{name}/recording.rrd` (then open http://127.0.0.1:9090).",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    how = view_scenario(scen, speed=args.speed)
    print(f"{scen.spec.name}: {how}")
    return EXIT_OK if how in ("completed", "closed") else EXIT_RUN_STOPPED


def _cmd_compare(args) -> int:
    from snakectl.api.compare import compare

    if len(args.runs) < 2:
        raise ScenarioError(
            "snakectl compare", "RUN_DIR", "a comparison needs two run folders or more.", "give two or more."
        )
    result = compare(args.runs, args.out or None)
    for path in [*result.figures, result.recording]:
        print(path)
    return EXIT_OK


def _cmd_fastest(args) -> int:
    from snakectl.api.scenario import load_scenario
    from snakectl.study.fastest import Criteria, scenario_text, search_fastest, split_heads

    scen = load_scenario(args.scenario, _overrides(args))  # refuses a bad file before any run
    if not getattr(scen.spec.plant, "keeps_slip_log", False):
        raise ScenarioError(
            str(scen.path),
            "plant",
            f"snakectl fastest measures slip, and the {scen.spec.plant.type} plant keeps no slip log.",
            "use a MuJoCo scenario, e.g. paper_section5_mujoco_slow.",
        )
    try:
        ladder = sorted({float(x) for x in args.ladder.split(",")})
    except ValueError:
        ladder = []
    if not ladder or not all(math.isfinite(x) for x in ladder) or ladder[0] < 1.0 or ladder[-1] > 1000.0:
        raise ScenarioError(
            "--ladder",
            None,
            f"{args.ladder!r} is not a comma-separated list of slow-downs between 1 and 1000.",
            "give e.g. --ladder 1,2,4,8,16,32.",
        )
    if not args.slip > 0.0:
        raise ScenarioError(
            "--slip", None, f"the slip bound must be positive (got {args.slip:g}).", "give e.g. --slip 0.5."
        )
    if args.friction_budget is not None and not args.friction_budget > 0.0:
        raise ScenarioError(
            "--friction-budget",
            None,
            f"the friction budget must be positive (got {args.friction_budget:g}; 1 is the friction cone).",
            "give e.g. --friction-budget 0.9, or leave it out.",
        )
    blend = scen.spec.reference.blend_s
    if not math.isfinite(args.head) or args.head < 0.0 or (args.head > 0.0 and blend > args.head + 1e-12):
        raise ScenarioError(
            "--head",
            None,
            f"--head {args.head:g} s: "
            + (
                "the head split off each row must be a number of paper seconds >= 0."
                if not (math.isfinite(args.head) and args.head >= 0.0)
                else f"the heads would be shorter than the scenario's reference.blend_s = {blend:g} s, and "
                "two blends would overlap in each."
            ),
            f"give --head 0 (no split) or at least {max(blend, 0.0):g} s.",
        )
    if scen.governed:
        raise ScenarioError(
            str(args.scenario),
            "governor",
            "fastest searches one slow-down per row, and the scenario's governor sets the slow-down itself.",
            "search with --set governor.enabled=false.",
        )
    ramp = scen.spec.time_scale_ramp_s
    if ramp > 0.0:
        rows = [r for r in scen.spec.reference.rows if r.t0 < scen.spec.duration]
        table = split_heads([{"t0": r.t0, "t1": r.t1, "v": list(r.v)} for r in rows], args.head)
        need = blend + 2.0 * ramp  # a row between two others may hold a ramp at each end
        short = [r for r in table[1:-1] if r["t1"] - r["t0"] < need - 1e-12]
        if short:
            r = short[0]
            raise ScenarioError(
                str(args.scenario),
                "time_scale_ramp_s",
                f"the row {r['t0']:g} - {r['t1']:g} s (paper time"
                + (", after --head" if args.head else "")
                + f") is shorter than reference.blend_s + 2 x time_scale_ramp_s = {need:g} s, which a row "
                "may need when both its neighbours run at other slow-downs: the search would fail on it.",
                "give a shorter time_scale_ramp_s or reference.blend_s"
                + (", or a longer --head." if args.head else "."),
            )
    name = scen.spec.name if scen.spec.name.endswith("_fast") else f"{scen.spec.name}_fast"
    out = Path(args.out or f"runs/{name}.yaml")
    if out.is_dir():
        raise ScenarioError(
            str(out), None, "--out is a folder; it names the scenario file to write.", "give a .yaml path."
        )
    if out.exists() and out.resolve() == Path(args.scenario).resolve():
        raise ScenarioError(
            str(out),
            None,
            "--out is the scenario being searched; writing it would replace it.",
            "give another path.",
        )
    criteria = Criteria(args.slip, args.friction_budget)

    runs = []

    def progress(trial) -> None:
        runs.append(trial)
        if args.progress == "none":
            return
        state = "ok" if trial.ok else trial.verdict
        print(
            f"{name}: row {trial.row} at s = {trial.factors[trial.row]:g}: {state}",
            file=sys.stderr,
            flush=True,
        )

    n0 = len(signals.received())
    try:
        sched = search_fastest(
            args.scenario,
            _overrides(args),
            criteria,
            ladder,
            head=args.head,
            progress=progress,
        )
    except KeyboardInterrupt:
        got = signals.received()[n0:] or (2,)
        print(
            f"{name}: {signals.name(got[0])} during the search, after {len(runs)} runs; nothing written.",
            file=sys.stderr,
        )
        return signals.exit_status(got[0])
    for line in sched.table_lines():
        print(line)
    print(
        f"total {sched.run_time_s:.1f} s simulated, {len(sched.trials)} runs (each run up to a row's end "
        "was held to the bound)"
    )
    if not sched.feasible:
        print(
            f"{name}: row {sched.stuck_row} meets the criteria at no slow-down of the ladder (up to "
            f"{ladder[-1]:g}); nothing written.",
            file=sys.stderr,
        )
        return EXIT_RUN_STOPPED
    replaced = out.exists()
    words = ["snakectl", "fastest", str(args.scenario), "--slip", f"{args.slip:g}", "--ladder", args.ladder]
    if args.friction_budget is not None:
        words += ["--friction-budget", f"{args.friction_budget:g}"]
    if args.head:
        words += ["--head", f"{args.head:g}"]
    for item in args.set or []:
        words += ["--set", item]
    command = " ".join(shlex.quote(w) for w in words)
    out.parent.mkdir(parents=True, exist_ok=True)
    dumped = scen.spec.model_dump(mode="json")
    settings = dict(_dotted(dumped, key) for key in _overrides(args))
    out.write_text(
        scenario_text(
            scen.text, sched, name, criteria, source=str(args.scenario), command=command, settings=settings
        )
    )
    print(f"wrote {out}" + (" (replacing the file that was there)" if replaced else ""))
    return EXIT_OK


def _dotted(data: dict, key: str) -> tuple[str, object]:
    """(key, the value at the dotted key of a nested dict); a key that runs into a list gives its
    top-level key and that key's whole value."""
    node = data
    for part in key.split("."):
        if not isinstance(node, dict):
            top = key.split(".")[0]
            return top, data[top]
        node = node[part]
    return key, node


class _SweepProgress:
    """A study's progress on stderr: a bar with points done, not completed and the ETA (``bar``),
    a line per finished point (``lines``), or nothing."""

    def __init__(self, name: str, mode: str | None):
        import time

        self.name = name
        self.mode = mode or ("bar" if sys.stderr.isatty() else "none")
        self.t0 = time.monotonic()
        self.n_start = None
        self.failed = 0

    def __call__(self, row, done: int, total: int) -> None:
        import time

        if row is None:
            self.n_start = done
            if self.mode == "lines":
                print(f"{self.name}: {total} points, {done} kept from before", file=sys.stderr, flush=True)
            elif self.mode == "bar":  # before the first point ends (the kernels may be compiling)
                bar = "#" * int(30 * done / max(1, total))
                sys.stderr.write(f"\r{self.name} [{bar:<30}] {done}/{total} points, starting the workers ")
                sys.stderr.flush()
            return
        self.failed += 0 if row["completed"] else 1
        if self.mode == "lines":
            state = "completed" if row["completed"] else f"NOT completed ({row['stop_reason']})"
            print(
                f"{self.name}: {row['point']} {state} in {row['wall_s']:.1f} s ({done}/{total})",
                file=sys.stderr,
                flush=True,
            )
        elif self.mode == "bar":
            ran = done - (self.n_start or 0)
            left = total - done
            el = time.monotonic() - self.t0
            eta = el / ran * left if ran else float("nan")
            eta_s = f"{int(eta // 60)}m{int(eta % 60):02d}s" if eta == eta else "?"
            bar = "#" * int(30 * done / max(1, total))
            sys.stderr.write(
                f"\r{self.name} [{bar:<30}] {done}/{total} points, {self.failed} not completed, ETA {eta_s} "
            )
            sys.stderr.flush()

    def done(self) -> None:
        if self.mode == "bar":
            sys.stderr.write("\n")


def _cmd_sweep(args) -> int:
    from snakectl.api.study import check_executor, sweep
    from snakectl.study.points import load_study
    from snakectl.study.sweep import check_folder

    scheduler = args.scheduler or None  # --scheduler '' is the local pool, as it always was
    check_executor(args.workers, scheduler, args.security)
    study = load_study(args.study)
    if args.out is not None and not args.out.strip():
        raise ScenarioError("--out", None, "the output folder is empty.", "give --out a folder path.")
    out = Path(args.out) if args.out else Path("runs") / f"study-{study.name}"
    if args.redraw:
        from snakectl.study.sweep import redraw

        names = redraw(study, out)
        print(
            f"{study.name}: {len(names)} figure(s) drawn from {out / 'results.parquet'}: {', '.join(names)}"
        )
        return EXIT_OK
    if args.dry_run:
        check_folder(out, study, args.resume)
        print(
            f"{args.study}: valid ({study.name}: {len(study.points)} points over "
            f"{', '.join(study.swept) or 'nothing'}; base {study.base})"
        )
        for p in study.points[:20]:
            print(
                f"  {p.id}: "
                + (", ".join(f"{k} = {v!r}" for k, v in p.values.items()) or "(the base scenario)")
            )
        if len(study.points) > 20:
            print(f"  ... and {len(study.points) - 20} more")
        return EXIT_OK
    bar = _SweepProgress(study.name, args.progress)
    result = sweep(
        study,
        args.workers,
        scheduler,
        out=out,
        resume=args.resume,
        security=args.security,
        on_row=bar,
    )
    bar.done()
    rows, failed = result.results, result.failed
    print(
        f"{study.name}: {result.status}; {len(rows)} of {len(study.points)} points in the table, "
        f"{len(rows) - len(failed)} completed, {len(failed)} not"
        + (f" ({', '.join(sorted({str(r) for r in failed['stop_reason']}))})" if len(failed) else "")
        + f" -> {out / 'results.parquet'}"
        + (f"; figures: {', '.join(result.info['figures'])}" if result.info.get("figures") else ""),
        flush=True,
    )
    if result.signum is not None:
        print(
            f"snakectl: {signals.name(result.signum)} received: the study stopped; its table holds the "
            "points "
            f"that finished (--resume continues it).",
            file=sys.stderr,
        )
        return signals.exit_status(result.signum)
    if result.status == "incomplete":
        print(
            f"snakectl: {len(study.points) - len(rows)} point(s) have no row: the executor lost "
            "them (see the workers' logs); --resume runs them.",
            file=sys.stderr,
        )
        return EXIT_RUN_STOPPED
    return EXIT_RUN_STOPPED if len(failed) else EXIT_OK


#: Most samples of alpha per eta_r (n_theta x n_rot): two float64 grids of 80 MB each.
MAX_TF_GRID = 10_000_000
#: Most evaluations of H a tf-check may make (samples x distinct eta_r): about 4 us each on
#: the machine of docs/performance.md, so 1e8 is about 7 minutes.
MAX_TF_EVALUATIONS = 100_000_000
#: Most instants at which the reference is sampled for its shapes (duration / step).
MAX_TF_TIMES = 1_000_000


def _check_tf_args(args) -> None:
    """Refuse tf-check arguments that cannot give a certificate, before anything is sampled."""
    import math
    import os

    for flag, value in (("--n-theta", args.n_theta), ("--n-rot", args.n_rot)):
        if value < 1:
            raise ScenarioError(
                flag, None, f"must be a positive integer (got {value}).", f"give e.g. {flag} 32."
            )
    if args.n_theta * args.n_rot > MAX_TF_GRID:
        raise ScenarioError(
            "--n-theta x --n-rot",
            None,
            f"{args.n_theta} x {args.n_rot} = {args.n_theta * args.n_rot:.3g} samples of alpha per eta_r is "
            f"more than {MAX_TF_GRID:.0e} (two float64 grids, {16 * MAX_TF_GRID / 1e6:.0f} MB).",
            "lower --n-theta or --n-rot (the defaults 32 x 1024 resolve the paper's margins).",
        )
    if not (math.isfinite(args.step) and args.step > 0.0):
        raise ScenarioError(
            "--step", None, f"must be a finite time > 0 s (got {args.step}).", "give e.g. --step 0.25."
        )
    if not (math.isfinite(args.threshold) and args.threshold >= 0.0):
        raise ScenarioError(
            "--threshold",
            None,
            f"must be a finite margin >= 0 (got {args.threshold}).",
            "give e.g. --threshold 1e-3.",
        )
    if args.json:
        target = Path(args.json)
        parent = target.parent
        problem = None
        if target.is_dir():
            problem = "is a folder"
        elif not parent.is_dir():
            problem = f"is in {parent}, which is not an existing folder"
        elif not os.access(parent, os.W_OK) or (target.exists() and not os.access(target, os.W_OK)):
            problem = "cannot be written"
        if problem:
            raise ScenarioError(
                "--json",
                None,
                f"the certificate file {target} {problem}, and would fail only after the whole sample.",
                "give --json the path of a new or writable file in an existing folder.",
            )


def _cmd_tf_check(args) -> int:
    from snakectl.api.scenario import load_scenario
    from snakectl.control.tf.certificate import certify
    from snakectl.reference.table import visited_shapes

    _check_tf_args(args)
    # every file is read and every sample sized before anything is sampled
    plans = []
    for path in args.scenarios:
        scen = load_scenario(path, _parse_sets(args.set or []))
        cfg = scen.controller_spec()
        if not hasattr(cfg, "tf"):
            plans.append((scen, cfg, None, None))
            continue
        # --step is paper time: on the run's axis it is stretched by the largest slow-down
        step = args.step * float(max(scen.clock.scales))
        n_times = scen.duration / step
        if n_times > MAX_TF_TIMES:
            raise ScenarioError(
                str(path),
                None,
                f"--step {args.step:g} s samples the {scen.spec.duration:g} s reference at "
                f"{n_times:.3g} instants, more than {MAX_TF_TIMES:.0e}.",
                f"raise --step to at least {scen.spec.duration / MAX_TF_TIMES:.3g} s.",
            )
        times, shapes = visited_shapes(scen.reference(), scen.duration, step=step)
        n_eval = args.n_theta * args.n_rot * len(shapes)
        if n_eval > MAX_TF_EVALUATIONS:
            raise ScenarioError(
                str(path),
                None,
                f"the certificate would evaluate H {args.n_theta} x {args.n_rot} x {len(shapes)} (distinct "
                f"eta_r) = {n_eval:.3g} times, more than {MAX_TF_EVALUATIONS:.0e} (about 4 us each: "
                f"{n_eval * 4e-6 / 60:.0f} min).",
                "lower --n-theta or --n-rot, or raise --step (fewer distinct eta_r).",
            )
        plans.append((scen, cfg, times, shapes))
    status = EXIT_OK
    for scen, cfg, times, shapes in plans:
        if shapes is None:
            print(f"{scen.spec.name}: the {cfg.type} controller has no transverse function to certify")
            continue
        cert = certify(
            cfg.tf, cfg.gamma, shapes, n_theta=args.n_theta, n_rot=args.n_rot, threshold=args.threshold
        )
        print(
            f"{scen.spec.name}: transversality over {cert.n_alpha} samples of alpha in S^1 x SO(3), "
            f"for the {len(shapes)} distinct eta_r the reference visits "
            f"(gamma* = {cfg.gamma:.4f} rad, eps = {cfg.tf.eps:g})"
        )
        print(
            f"  {'first t (s)':>11}  {'eta_r1':>8}  {'eta_r2':>8}  {'min sigma(H)':>12}  "
            f"{'min gap':>9}  {'share < thr':>11}"
        )
        for t, e in zip(times, cert.entries, strict=True):
            flag = "" if (e.sigma_min > cert.threshold and e.gap_min > cert.threshold) else "  <-- below"
            print(
                f"  {t:11.2f}  {e.eta_r[0]:8.4f}  {e.eta_r[1]:8.4f}  {e.sigma_min:12.3e}  "
                f"{e.gap_min:9.3e}  {e.fraction_below:11.2e}{flag}"
            )
        verdict = "holds" if cert.holds else "does NOT hold everywhere"
        print(
            f"  worst: min sigma(H) = {cert.sigma_min:.3e}, min gap = {cert.gap_min:.3e}; "
            f"with threshold {cert.threshold:g} the certificate {verdict} on this sample"
        )
        if args.json:
            import json

            Path(args.json).write_text(
                json.dumps(
                    {
                        "scenario": scen.spec.name,
                        "n_alpha": cert.n_alpha,
                        "threshold": cert.threshold,
                        "entries": [
                            dict(e.__dict__, first_t=float(t))
                            for t, e in zip(times, cert.entries, strict=True)
                        ],
                    },
                    indent=2,
                )
            )
        if not cert.holds:
            status = EXIT_RUN_STOPPED
    return status


def _load_plugin(name: str) -> None:
    """Import a module by dotted name (from the current folder too, as ``python -m`` would), or a
    ``.py`` file by path, for its registrations; each once."""
    if name in _PLUGINS_LOADED:
        return
    path = Path(name)
    try:
        if name.endswith(".py"):
            if not path.is_file():
                raise ScenarioError(
                    name, None, "the plugin file does not exist.", "give --plugin the path of a .py file."
                )
            # the module's name follows the file's full path: two plugins called alike do not clash
            digest = hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:12]
            spec = importlib.util.spec_from_file_location(f"snakectl_plugin_{path.stem}_{digest}", path)
            module = importlib.util.module_from_spec(spec)
            sys.modules[spec.name] = module
            spec.loader.exec_module(module)
        else:
            if str(Path.cwd()) not in sys.path:
                sys.path.insert(0, str(Path.cwd()))
            importlib.import_module(name)
    except ScenarioError:
        raise
    except Exception as exc:  # the user's code: report it as bad input, not a traceback
        frames = [
            f for f in traceback.extract_tb(exc.__traceback__) if "snakectl" not in Path(f.filename).parts
        ]
        where = f" at {frames[-1].filename}:{frames[-1].lineno}" if frames else ""
        fix = (
            "correct the registration (docs/extending.md shows one)."
            if "register" in "".join(f.name for f in traceback.extract_tb(exc.__traceback__))
            else "correct the plugin's code there, or give --plugin a module importable from here "
            "(dotted name) or a .py file path."
        )
        raise ScenarioError(
            name, None, f"the plugin could not be imported ({type(exc).__name__}{where}: {exc}).", fix
        ) from None
    _PLUGINS_LOADED.add(name)


#: The plugins this process has loaded (a plugin named twice is loaded once).
_PLUGINS_LOADED: set[str] = set()


def _add_common(sp) -> None:
    sp.add_argument(
        "--plugin",
        action="append",
        metavar="MODULE",
        help="import a module (dotted name) or a .py file that registers components; repeatable",
    )
    sp.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a scenario key, dotted (e.g. controller.k_g=2); repeatable",
    )


def _version() -> str:
    try:
        return metadata.version("snakectl")
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


def _announces_phases(argv: list[str]) -> bool:
    """``--progress lines`` among the arguments, read before argparse (whose parser needs the
    slow imports that the ``imports`` phase announces)."""
    return "--progress=lines" in argv or ("--progress", "lines") in itertools.pairwise(argv)


def build_parser() -> argparse.ArgumentParser:
    import snakectl.plants  # noqa: F401  (registers the built-in plants: the --plant choices)

    p = argparse.ArgumentParser(prog="snakectl", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"snakectl {_version()}")
    sub = p.add_subparsers(dest="command", required=True)
    for name, func, help_ in (
        ("run", _cmd_run, "run scenarios headless and write their run folders"),
        ("check", _cmd_check, "run scenarios and hold each to its expect: bounds (exit 1 on a violation)"),
    ):
        r = sub.add_parser(name, help=help_)
        r.add_argument("scenarios", nargs="+", help="scenario YAML files or shipped scenarios' names")
        r.add_argument(
            "--out", help="run folder (one scenario) or parent folder (several); default runs/NAME"
        )
        r.add_argument(
            "--plant",
            metavar="TYPE",
            help=f"run on this plant with its default settings: {', '.join(registry.types('plant'))}, "
            "or one a --plugin registers",
        )
        r.add_argument(
            "--progress",
            choices=("bar", "lines", "none"),
            help="progress on stderr (default: bar on a terminal, none otherwise)",
        )
        if name == "check":
            r.add_argument(
                "--replicates",
                type=int,
                metavar="N",
                help="hold the bounds over N seeds (seed, seed + 1, ...): the scenario's replicates key",
            )
            r.add_argument(
                "--workers", type=int, help="worker processes for the replicates (default: the cores)"
            )
        _add_common(r)
        r.set_defaults(func=func)
    ls = sub.add_parser("list", help="list the shipped scenarios and studies (run them by name)")
    ls.add_argument("kind", nargs="?", choices=("scenarios", "studies"), help="list only these")
    ls.add_argument("--paths", action="store_true", help="the path of each file instead of its description")
    ls.set_defaults(func=_cmd_list)
    v = sub.add_parser("validate", help="check scenario files against the schema; run nothing")
    v.add_argument("scenarios", nargs="+", help="scenario YAML files or shipped scenarios' names")
    v.add_argument("--plant", help=argparse.SUPPRESS)
    _add_common(v)
    v.set_defaults(func=_cmd_validate)
    c = sub.add_parser("tf-check", help="transversality certificate over the eta_r a scenario visits")
    c.add_argument("scenarios", nargs="+", help="scenario YAML files or shipped scenarios' names")
    c.add_argument("--n-theta", type=int, default=32, help="theta3 samples (default 32)")
    c.add_argument("--n-rot", type=int, default=1024, help="SO(3) samples (default 1024)")
    c.add_argument("--step", type=float, default=0.25, help="time step for sampling eta_r, s")
    c.add_argument("--threshold", type=float, default=1e-3, help="margin counted as failing")
    c.add_argument("--json", help="also write the certificate to this JSON file")
    _add_common(c)
    c.set_defaults(func=_cmd_tf_check)
    w = sub.add_parser(
        "sweep",
        help="run a study: a scenario over a grid, zipped lists, random draws and seeds "
        "(snakectl/studies/README.md)",
    )
    w.add_argument("study", help="study YAML file or a shipped study's name")
    w.add_argument("--out", help="the study's folder (default runs/study-NAME)")
    w.add_argument("--workers", type=int, help="worker processes of the local pool (default: the cores)")
    w.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on a Dask scheduler (tcp://HOST:PORT or tls://...)"
    )
    w.add_argument(
        "--security",
        metavar="FILE",
        help="YAML of Dask TLS settings for --scheduler (tls_ca_file, tls_client_cert, ...)",
    )
    w.add_argument(
        "--resume", action="store_true", help="keep the points an earlier sweep into --out completed"
    )
    w.add_argument(
        "--dry-run", action="store_true", help="validate the study and list its points; run nothing"
    )
    w.add_argument(
        "--redraw",
        action="store_true",
        help="draw the study's figures again from the results in --out; run nothing",
    )
    w.add_argument(
        "--progress", choices=("bar", "lines", "none"), help="progress on stderr (default: bar on a terminal)"
    )
    w.set_defaults(func=_cmd_sweep)
    vw = sub.add_parser("view", help="run a MuJoCo scenario live in MuJoCo's viewer (needs a display)")
    vw.add_argument("scenario", help="scenario YAML file or a shipped scenario's name")
    vw.add_argument(
        "--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1: real time)"
    )
    vw.add_argument("--plant", metavar="TYPE", help="run on this plant (view needs mujoco)")
    _add_common(vw)
    vw.set_defaults(func=_cmd_view)
    f = sub.add_parser(
        "fastest", help="search the per-row time scale under which a MuJoCo scenario stays physically real"
    )
    f.add_argument("scenario", help="scenario YAML file or a shipped scenario's name")
    f.add_argument(
        "--slip",
        type=float,
        default=NON_SLIP_LATERAL_RMS_PCT,
        help=f"worst wheel's lateral slip RMS bound, %% (default {NON_SLIP_LATERAL_RMS_PCT:g}: the non-slip "
        "criterion)",
    )
    f.add_argument(
        "--friction-budget", type=float, help="bound on the friction use (1 = the cone); default none"
    )
    ladder = ",".join(f"{s:g}" for s in DEFAULT_LADDER)
    f.add_argument(
        "--ladder", default=ladder, help=f"candidate slow-downs, comma-separated (default {ladder})"
    )
    f.add_argument(
        "--head", type=float, default=0.0, help="paper seconds split off each row start (default 0)"
    )
    f.add_argument("--out", help="the scenario file to write (default runs/NAME_fast.yaml)")
    f.add_argument(
        "--progress",
        choices=("bar", "lines", "none"),
        default="lines",
        help="a line per run of the search on stderr (lines, the default, and bar), or none",
    )
    f.add_argument("--plant", metavar="TYPE", help=argparse.SUPPRESS)
    _add_common(f)
    f.set_defaults(func=_cmd_fastest)
    ep = sub.add_parser(
        "episode",
        help="run a MuJoCo scenario as an environment episode under a policy and write its run folder",
    )
    ep.add_argument("scenario", help="scenario YAML file or a shipped scenario's name (a MuJoCo plant)")
    ep.add_argument(
        "--policy",
        choices=("tf", "random"),
        default="tf",
        help="the TF law (default) or uniform random actions",
    )
    ep.add_argument("--seed", type=int, help="seed of the random policy (default 0)")
    ep.add_argument(
        "--scale", type=float, help="share of the action range the random policy draws from (default 1)"
    )
    ep.add_argument("--out", help="run folder (default runs/NAME-episode-tf, runs/NAME-episode-random-seedN)")
    ep.add_argument("--plant", metavar="TYPE", help="run on this plant (an episode needs mujoco)")
    ep.add_argument(
        "--progress", choices=("bar", "lines", "none"), help="progress on stderr (default: bar on a terminal)"
    )
    _add_common(ep)
    ep.set_defaults(func=_cmd_episode)
    cm = sub.add_parser("compare", help="overlay run folders in figures and one recording file")
    cm.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders written by snakectl run")
    cm.add_argument("--out", help="folder for the comparison (default runs/compare)")
    cm.set_defaults(func=_cmd_compare)
    return p


def main(argv=None) -> int:
    # again here, for callers that import this module with other handlers in place
    previous = signals.install()
    # kept after main returns: the destructors of half-built objects run at interpreter exit
    if not getattr(sys.unraisablehook, "snakectl", False):
        sys.unraisablehook = _quiet_unraisable(sys.unraisablehook)
    try:
        return _main(argv)
    except BrokenPipeError:  # the reader of stdout went away (`snakectl list | head`): no traceback
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_RUN_STOPPED
    finally:
        signals.restore(previous)


def _main(argv) -> int:
    n0 = len(signals.received())
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if _announces_phases(argv):
            print("snakectl: phase imports", file=sys.stderr, flush=True)
        args = build_parser().parse_args(argv)
        for name in getattr(args, "plugin", None) or []:
            _load_plugin(name)
        if getattr(args, "plant", None) and args.plant not in registry.types("plant"):
            raise ScenarioError(
                "--plant",
                None,
                f"plant {args.plant!r} is not registered.",
                f"choose one of {', '.join(registry.types('plant'))} (or load its --plugin).",
            )
        return args.func(args)
    except ScenarioError as exc:
        print(exc.message, file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:  # outside a run (imports, validation): nothing was written
        got = signals.received()[n0:] or (2,)
        print(f"snakectl: {signals.name(got[0])} received outside a run: stopped.", file=sys.stderr)
        return signals.exit_status(got[0])
    except Exception:
        got = signals.received()[n0:]
        if not got:
            raise
        # a library imported meanwhile turned the signal into an error of its own
        print(f"snakectl: {signals.name(got[0])} received outside a run: stopped.", file=sys.stderr)
        return signals.exit_status(got[0])


def _quiet_unraisable(previous):
    """After a stop signal, an error in a destructor (an object a signal left half-built) is one
    line, not a traceback; before it, Python's own report."""

    def hook(unraisable) -> None:
        if signals.received():
            name = type(unraisable.exc_value).__name__
            print(f"snakectl: ignored after the signal: {name} in {unraisable.object!r}", file=sys.stderr)
        else:
            previous(unraisable)

    hook.snakectl = True
    return hook


if __name__ == "__main__":
    sys.exit(main())
