"""From a scenario to a run folder: build the components, run the loop, analyse, write.

A run folder holds ``summary.json`` (written last, so a folder without it is not a result),
``timeseries.npz`` (at the scenario's record rate), the figures and ``recording.rrd``. The
summary of a run that stopped early says ``completed: false`` with the reason; what was
recorded up to that point is kept.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np

from snakectl.analysis.metrics import heading_error, position_error, summary_metrics
from snakectl.analysis.slip import physics_validation
from snakectl.core.stop import StopReason
from snakectl.io import figures
from snakectl.io.errors import ScenarioError
from snakectl.io.recording import write_empty_recording, write_recording
from snakectl.io.scenario import RESERVED_COLUMNS, Scenario
from snakectl.plants.base import PlantError
from snakectl.sim.result import RunResult
from snakectl.sim.run import simulate


def _jsonable(value):
    """numpy values in a summary (e.g. from a controller's reset) as plain JSON."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


@dataclass
class RunOutcome:
    """What :func:`run_scenario` returns.

    Attributes
    ----------
    summary : dict
        The content of ``summary.json``.
    result : RunResult or None
        The in-memory history at the control rate (None if interrupted before the first step).
    out_dir : Path
    """

    summary: dict
    result: RunResult | None
    out_dir: Path


def build_plant(scen: Scenario):
    """The plant a scenario asks for, reset to its initial state (MuJoCo: settled on its wheels)."""
    plant = scen.build_plant()
    try:
        plant.reset(np.asarray(scen.spec.initial.g, float), scen.initial_phi())
    except PlantError as exc:
        if exc.reason == StopReason.SINGULAR_SHAPE:
            raise ScenarioError(
                str(scen.path),
                "initial",
                str(exc) + ".",
                "choose a non-singular initial shape on flat ground.",
            ) from None
        # anything else at reset is the physics failing at rest (MuJoCo settling): the plant's doing
        raise ScenarioError(
            str(scen.path),
            "plant",
            f"the plant failed before t = 0 ({exc}).",
            "keep the masses, friction, wheel radius, contact settings and timestep near their defaults.",
        ) from None
    return plant


def simulate_scenario(scen: Scenario, progress=None, n_steps: int | None = None):
    """Run a scenario's closed loop in memory.

    Parameters
    ----------
    scen : Scenario
    progress : callable, optional
        ``progress(k, n)``.
    n_steps : int, optional
        Stop after this many control instants (default: the whole duration).

    Returns
    -------
    result : RunResult
    initial : dict
        The settled initial state (``g0``, ``phi0``) and how the controller was initialised
        (TF: ``alpha0``, ``z_norm0``).
    plant : Plant
        After the run (its diagnostics, e.g. the MuJoCo slip log).
    controller : Controller
    """
    n = scen.n_steps if n_steps is None else min(n_steps, scen.n_steps)
    plant = build_plant(scen)
    controller = scen.build_controller()
    result, initial = simulate(
        plant,
        controller,
        scen.reference(),
        scen.dt,
        n,
        mode=scen.spec.control_mode,
        stop=scen.spec.stop,
        progress=progress,
    )
    return result, initial, plant, controller


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for pkg in ("snakectl", "numpy", "numba", "scipy", "mujoco", "rerun-sdk"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def record_indices(result: RunResult, dt: float, rate_hz: float) -> np.ndarray:
    """The control samples written at ``rate_hz`` (the last sample always included)."""
    stride = max(1, round(1.0 / (rate_hz * dt)))
    idx = np.arange(0, result.t.size, stride)
    if idx[-1] != result.t.size - 1:
        idx = np.append(idx, result.t.size - 1)
    return idx


def timeseries(result: RunResult, controller, idx: np.ndarray) -> dict[str, np.ndarray]:
    """The named columns of ``timeseries.npz`` at the sample indices idx: time, measurement,
    every output block of the controller by name, the reference, the errors, and the series
    the controller derives (TF: the transversality margins)."""
    ts = {"t": result.t[idx], "g": result.g[idx], "phi": result.phi[idx], "phi_dot": result.phi_dot[idx]}
    diag = {name: result.signal(name)[idx] for name in result.signals.names}
    ts.update(diag)
    if result.has("z"):
        ts["z_norm"] = result.z_norm[idx]
    eta_r = result.ref.eta_r[idx]
    ts.update(
        {
            "g_r": result.ref.g_r[idx],
            "v_r": result.ref.v_r[idx],
            "eta_r": eta_r,
            "eta_r_dot": result.ref.eta_r_dot[idx],
            "phi_r": result.ref.phi_r[idx],
            "position_error": position_error(result)[idx],
            "heading_error": heading_error(result)[idx],
        }
    )
    derived = controller.series(diag, eta_r)
    clash = sorted(set(derived) & (set(ts) | set(RESERVED_COLUMNS)))
    if clash:
        raise ValueError(f"the {controller.name} controller's series reuse the names {clash}")
    ts.update(derived)
    return ts


def _nanmin(a):
    a = np.asarray(a, float)
    return float(np.min(a[np.isfinite(a)])) if np.any(np.isfinite(a)) else None


def _interrupted_before_start(scen: Scenario, out: Path) -> RunOutcome:
    """Ctrl-C while the run was being set up: an honest, empty result."""
    summary = {
        "scenario": scen.spec.name,
        "scenario_file": str(scen.path),
        "plant": scen.spec.plant.type,
        "controller": scen.spec.controller.type,
        "duration_s": 0.0,
        "duration_requested_s": scen.duration,
        "completed": False,
        "stop_reason": "interrupted",
        "stop_message": "interrupted by the user before the first control step",
        "metrics": None,
        "files": ["recording.rrd"],
        "versions": _versions(),
    }
    write_empty_recording(out / "recording.rrd", summary, scen.text)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return RunOutcome(summary=summary, result=None, out_dir=out)


def _check_folder(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise ScenarioError(
            str(out),
            None,
            "the output path exists and is not a folder.",
            "give --out a folder path (it is created if missing).",
        )


def _prepare_folder(out: Path) -> None:
    _check_folder(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(
            str(out),
            None,
            f"the run folder cannot be created ({exc.strerror}).",
            "give --out a writable folder path.",
        ) from None
    (out / "summary.json").unlink(missing_ok=True)


def run_scenario(scen: Scenario, out_dir, progress=None, on_start=None) -> RunOutcome:
    """Run a scenario and write its run folder.

    Parameters
    ----------
    scen : Scenario
    out_dir : str or Path
        Created if needed; a previous ``summary.json`` there is removed first.
    progress : callable, optional
        ``progress(k, n)``.
    on_start : callable, optional
        Called once the kernels are compiled and the run itself begins.

    Returns
    -------
    RunOutcome
    """
    out = Path(out_dir)
    _check_folder(out)
    try:
        # a three-step dry run compiles (or loads from cache) every kernel, so that the run's
        # wall time measures the simulation alone; Ctrl-C here stops the run honestly too. It
        # comes before the folder is made: a plant that fails at rest (a long MuJoCo settling
        # that validation does not repeat) is bad input and leaves no folder behind
        c0 = time.perf_counter()
        simulate_scenario(scen, n_steps=3)
        compile_s = time.perf_counter() - c0
        _prepare_folder(out)
        if on_start is not None:
            on_start()
        result, init, plant, controller = simulate_scenario(scen, progress=progress)
    except KeyboardInterrupt:
        _prepare_folder(out)
        return _interrupted_before_start(scen, out)
    rows = [(a, min(b, scen.duration + scen.dt)) for a, b in scen.rows if a < scen.duration]
    metrics = summary_metrics(result, rows)
    idx = record_indices(result, scen.dt, scen.spec.outputs.record_rate_hz)
    ts = timeseries(result, controller, idx)
    if hasattr(plant, "slip_log"):
        metrics["slip"], slip_ts = physics_validation(
            plant, result.command, result.phi_dot, scen.duration, scen.spec.outputs.record_rate_hz
        )
        ts.update(slip_ts)
    np.savez(out / "timeseries.npz", **ts)
    files = ["timeseries.npz"]
    if scen.spec.outputs.figures:
        files += figures.write_figures(result, scen.gamma, plant.geometry, [r[0] for r in rows[1:]], out)
    ns = result.controller_ns[result.controller_ns > 0]
    summary = {
        "scenario": scen.spec.name,
        "scenario_file": str(scen.path),
        "plant": scen.spec.plant.type,
        "controller": scen.spec.controller.type,
        "controller_variant": getattr(scen.spec.controller, "variant", None),
        "control_rate_hz": scen.spec.control_rate_hz,
        "control_mode": scen.spec.control_mode,
        "seed": scen.spec.seed,
        "duration_s": float(result.t[-1]),
        "duration_requested_s": scen.duration,
        "time_scale": scen.time_scale,
        "completed": result.completed,
        "stop_reason": result.stop_reason,
        "stop_message": result.stop_message,
        "initial": init,
        "metrics": metrics,
        "transversality_along_run": {
            "sample_rate_hz": scen.spec.outputs.record_rate_hz,
            "sigma_min_H_min": _nanmin(ts.get("sigma_min_H", [])),
            "tf_gap_min": _nanmin(ts.get("tf_gap", [])),
        },
        "timing": {
            "wall_s": result.wall_s,
            "compile_or_load_s": compile_s,
            "controller_us_median": float(np.median(ns)) / 1e3 if ns.size else None,
            "controller_us_p99": float(np.percentile(ns, 99)) / 1e3 if ns.size else None,
            "steps": int(result.t.size),
            "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        },
        "files": files,
        "versions": _versions(),
        "command": " ".join(sys.argv),
    }
    write_recording(out / "recording.rrd", summary, scen.text, ts, scen.gamma, plant.geometry)
    summary["files"].append("recording.rrd")
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, allow_nan=False, default=_jsonable))
    tmp.replace(out / "summary.json")
    return RunOutcome(summary=summary, result=result, out_dir=out)


__all__ = ["RunOutcome", "build_plant", "record_indices", "run_scenario", "simulate_scenario", "timeseries"]
