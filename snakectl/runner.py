"""From a scenario to a run folder: build the pieces, run the loop, write the results.

A run folder holds ``summary.json`` (written last, so a folder without it is not a result),
``timeseries.npz`` (at the scenario's record rate) and the figures. The summary of a run that
stopped early says ``completed: false`` with the reason; what was recorded up to that point
is kept.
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

from snakectl import figures
from snakectl.certificate import margins_along
from snakectl.continuous import run_continuous
from snakectl.controller import TFController, initial_alpha
from snakectl.errors import ScenarioError
from snakectl.loop import RunResult, StopConditions, run_loop
from snakectl.metrics import heading_error, position_error, summary_metrics
from snakectl.mujoco_loop import run_tf_mujoco
from snakectl.open_loop import OpenLoopController
from snakectl.plants import STATE_SIZE, KinematicPlant, PlantError
from snakectl.plants.mujoco_plant import MujocoPlant, MujocoPlantConfig
from snakectl.recording import write_empty_recording, write_recording
from snakectl.scenario import Scenario
from snakectl.slip import slip_series, slip_summary

#: Width of a wheel as drawn, m (the MuJoCo model's visual cylinders have the same).
_WHEEL_WIDTH = 0.04


@dataclass
class RunOutcome:
    """What :func:`run_scenario` returns.

    Attributes
    ----------
    summary : dict
        The content of ``summary.json``.
    result : RunResult
        The in-memory history at the control rate.
    out_dir : Path
    """

    summary: dict
    result: RunResult
    out_dir: Path


def build_plant(scen: Scenario):
    """The plant a scenario asks for, reset to its initial state (MuJoCo: settled on its wheels)."""
    spec = scen.spec.plant
    if spec.type == "mujoco":
        cfg = MujocoPlantConfig(
            model=scen.model_config(),
            settle_s=spec.settle_s,
            slip_rate_hz=spec.slip_rate_hz,
            tilt_limit_rad=spec.tilt_limit_rad,
            slew_limit=spec.slew_limit,
            hold_gain=spec.hold_gain,
        )
        plant = MujocoPlant(cfg)
    else:
        plant = KinematicPlant(scen.gamma, max_phi_step=spec.max_phi_step)
    try:
        plant.reset(np.asarray(scen.spec.initial.g, float), scen.initial_phi())
    except PlantError as exc:
        raise ScenarioError(
            str(scen.path), "initial", str(exc) + ".", "choose a non-singular initial shape on flat ground."
        ) from None
    return plant


def simulate_with_plant(scen: Scenario, progress=None, n_steps: int | None = None):
    """:func:`simulate`, also returning the plant (whose diagnostics the summary reads)."""
    ref = scen.reference()
    n = scen.n_steps if n_steps is None else min(n_steps, scen.n_steps)
    t = np.arange(n) * scen.dt
    continuous = scen.spec.control_mode == "continuous"
    samples = ref.sample(t[:1] if continuous else t)
    plant = build_plant(scen)
    meas = np.empty(STATE_SIZE)
    plant.observe(meas)  # the settled state: the MuJoCo snake may have moved a little
    g0, phi0 = meas[:3].copy(), meas[3:5].copy()
    stop = StopConditions(singular_margin=scen.spec.stop.singular_margin)
    init: dict = {"g0": g0.tolist(), "phi0": phi0.tolist()}
    if scen.is_tf:
        cfg = scen.controller_config()
        alpha0, z0 = initial_alpha(g0, phi0, samples.g_r[0], samples.eta_r[0], cfg)
        init.update({"alpha0": alpha0.tolist(), "z_norm0": z0, "method": "argmin ||z(0)||"})
        if continuous:
            result = run_continuous(ref, cfg, g0, phi0, alpha0, scen.dt, n, stop=stop, progress=progress)
            return result, init, plant
        ctl = TFController(cfg, alpha0)
        if isinstance(plant, MujocoPlant):
            result = run_tf_mujoco(plant, ctl, samples, scen.dt, stop=stop, progress=progress)
            return result, init, plant
    else:
        ctl = OpenLoopController(scen.gait())
        init["method"] = "open loop"
    result = run_loop(plant, ctl, samples, scen.dt, stop=stop, progress=progress)
    return result, init, plant


def simulate(scen: Scenario, progress=None, n_steps: int | None = None) -> tuple[RunResult, dict]:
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
    init : dict
        The settled initial state (``g0``, ``phi0``) and how alpha(0) was chosen (``alpha0``,
        ``z_norm0``).
    """
    result, init, _ = simulate_with_plant(scen, progress, n_steps)
    return result, init


def _versions() -> dict:
    out = {"python": platform.python_version()}
    for pkg in ("snakectl", "numpy", "numba", "scipy", "mujoco", "rerun-sdk"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def _record_indices(result: RunResult, dt: float, rate_hz: float) -> np.ndarray:
    stride = max(1, round(1.0 / (rate_hz * dt)))
    idx = np.arange(0, result.t.size, stride)
    if idx[-1] != result.t.size - 1:
        idx = np.append(idx, result.t.size - 1)
    return idx


def timeseries(result: RunResult, scen: Scenario, idx: np.ndarray) -> dict[str, np.ndarray]:
    """The named columns of ``timeseries.npz`` at the sample indices idx."""
    alpha = result.ctrl_field("alpha")[idx]
    eta_r = result.ref.eta_r[idx]
    ok = np.all(np.isfinite(alpha), axis=1)
    sig = np.full(idx.size, np.nan)
    gap = np.full(idx.size, np.nan)
    if scen.is_tf and np.any(ok):
        cfg = scen.controller_config()
        s, g = margins_along(
            np.ascontiguousarray(alpha[ok]), np.ascontiguousarray(eta_r[ok]), cfg.gamma, cfg.tf.packed()
        )
        sig[ok], gap[ok] = s, g
    return {
        "t": result.t[idx],
        "g": result.g[idx],
        "phi": result.phi[idx],
        "phi_dot": result.state[idx, 5:7],
        "phi_dot_cmd": result.ctrl_field("phi_dot_cmd")[idx],
        "v": result.ctrl_field("v")[idx],
        "omega": result.ctrl_field("omega")[idx],
        "z": result.z[idx],
        "z_norm": result.z_norm[idx],
        "f": result.ctrl_field("f")[idx],
        "xi": result.ctrl_field("xi")[idx],
        "alpha": alpha,
        "g_r": result.ref.g_r[idx],
        "v_r": result.ref.v_r[idx],
        "eta_r": eta_r,
        "eta_r_dot": result.ref.eta_r_dot[idx],
        "phi_r": result.ref.phi_r[idx],
        "position_error": position_error(result)[idx],
        "heading_error": heading_error(result)[idx],
        "sigma_min_H": sig,
        "tf_gap": gap,
    }


def _physics_validation(plant: MujocoPlant, result: RunResult, scen: Scenario):
    """The ``metrics.slip`` block and the slip columns of the time series."""
    log = plant.slip_log()
    cfg = plant.config.model
    weight = float(np.sum(plant.model.body_mass)) * float(np.linalg.norm(plant.model.opt.gravity))
    summary = slip_summary(log, plant.layout, cfg.wheel_radius, weight / 6.0, scen.gamma)
    # lift-off from every physics step (the slip log may be sparser)
    lifted = plant.liftoff_fraction()
    for w, frac in zip(summary["wheels"], lifted, strict=True):
        summary["wheels"][w]["liftoff_fraction_every_step"] = float(frac)
    summary["liftoff_fraction_max"] = max(summary["liftoff_fraction_max"], float(lifted.max()))
    cmd = result.ctrl_field("phi_dot_cmd")
    force = log[:, plant.layout.columns["act_force"]]
    summary["actuators"] = {
        "command_saturated_fraction": float(np.mean(np.any(np.abs(cmd) >= cfg.ctrl_limit, axis=1))),
        "force_saturated_fraction": float(np.mean(np.any(np.abs(force) >= 0.999 * cfg.force_limit, axis=1))),
        "force_abs_max_n_m": float(np.abs(force).max()) if force.size else None,
        "rate_tracking_error_rms_rad_s": float(np.sqrt(np.nanmean((result.state[:, 5:7] - cmd) ** 2))),
    }
    series = slip_series(log, plant.layout, cfg.wheel_radius)
    t = log[:, plant.layout.columns["t"]][:, 0]
    stride = max(1, round(t.size / max(1.0, scen.duration * scen.spec.outputs.record_rate_hz)))
    sel = slice(0, None, stride)
    ts = {
        "slip_t": t[sel],
        "slip_lateral": series["lateral"][sel],
        "slip_rolling": series["rolling"][sel],
        "slip_normal": series["normal"][sel],
        "slip_friction_use": series["friction_use"][sel],
        "slip_axle_lateral": series["axle_lateral"][sel],
        "slip_speed": series["speed"][sel],
    }
    return summary, ts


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


def run_scenario(scen: Scenario, out_dir, progress=None) -> RunOutcome:
    """Run a scenario and write its run folder.

    Parameters
    ----------
    scen : Scenario
    out_dir : str or Path
        Created if needed; a previous ``summary.json`` there is removed first.
    progress : callable, optional
        ``progress(k, n)``.

    Returns
    -------
    RunOutcome
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ScenarioError(
            str(out),
            None,
            "the output path exists and is not a folder.",
            "give --out a folder path (it is created if missing).",
        )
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
    # a three-step dry run compiles (or loads from cache) every kernel, so that the run's wall
    # time measures the simulation alone
    c0 = time.perf_counter()
    simulate(scen, n_steps=3)
    compile_s = time.perf_counter() - c0
    try:
        result, init, plant = simulate_with_plant(scen, progress=progress)
    except KeyboardInterrupt:
        return _interrupted_before_start(scen, out)
    rows = [(a, min(b, scen.duration + scen.dt)) for a, b in scen.rows if a < scen.duration]
    metrics = summary_metrics(result, rows)
    idx = _record_indices(result, scen.dt, scen.spec.outputs.record_rate_hz)
    ts = timeseries(result, scen, idx)
    if isinstance(plant, MujocoPlant):
        metrics["slip"], slip_ts = _physics_validation(plant, result, scen)
        ts.update(slip_ts)
    np.savez(out / "timeseries.npz", **ts)
    files = ["timeseries.npz"]
    bps = [r[0] for r in rows[1:]]
    if scen.spec.outputs.figures:
        if scen.is_tf:
            figures.figure_z_norm(result.t, result.z_norm, bps, out / "fig2_z_norm.png")
            files.append("fig2_z_norm.png")
        figures.figure_paths(
            result.t, result.g, result.ref.g_r, result.phi, scen.gamma, out / "fig3_paths.png"
        )
        figures.figure_shape(result.t, result.phi, result.ref.phi_r, bps, out / "fig4_shape.png")
        files += ["fig3_paths.png", "fig4_shape.png"]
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
            "sigma_min_H_min": _nanmin(ts["sigma_min_H"]),
            "tf_gap_min": _nanmin(ts["tf_gap"]),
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
    if isinstance(plant, MujocoPlant):
        cfg = plant.config.model
        geometry = {
            "wheel_radius": cfg.wheel_radius,
            "wheel_width": _WHEEL_WIDTH,
            "track": cfg.track,
            "height": cfg.wheel_radius,
        }
    else:
        geometry = {"wheel_radius": 0.1, "wheel_width": _WHEEL_WIDTH, "track": 0.3, "height": 0.1}
    write_recording(out / "recording.rrd", summary, scen.text, ts, scen.gamma, geometry)
    summary["files"].append("recording.rrd")
    tmp = out / "summary.json.tmp"
    tmp.write_text(json.dumps(summary, indent=2, allow_nan=False))
    tmp.replace(out / "summary.json")
    return RunOutcome(summary=summary, result=result, out_dir=out)


__all__ = ["RunOutcome", "build_plant", "run_scenario", "simulate", "timeseries"]
