"""Rerun recordings of a run (timeline ``sim_time``).

A recording receives samples that the run already holds; it computes no physics or control.
Everything is sent column-wise (``send_columns``), one call per entity, so that writing a
recording costs a small fraction of the run. Layout:

* ``world/snake/{tail,mid,head}``: segment poses (transforms) with a capsule each;
  ``world/snake/wheels``: the six wheels (cylinders, poses from (g, phi) with the model's own
  wheel radius, width and track); ``world/snake/trail``: the path of P_c so far;
* ``world/reference/frame`` (g_r, with axes) and ``world/reference/path``; ``world/target``:
  the TF target ``g_r f_g`` that the snake tracks;
* ``plots/...``: ||z||, z_g, z_eta, position and heading errors, phi and phi_r, commanded and
  measured joint rates, v, the transversality margins, and for MuJoCo runs the per-wheel slip,
  normal force and friction use.

A blueprint puts the 3-D view beside the plots. Recording properties carry the scenario's text,
the summary's top-level facts and the package versions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from snakectl.slip import WHEEL_ORDER

_SEGMENT_LEN = {"tail": 1.0, "mid": 2.0, "head": 1.0}
_COLORS = {"tail": (90, 160, 230), "mid": (240, 170, 60), "head": (110, 200, 120)}


def _yaw_quat(yaw):
    h = 0.5 * np.asarray(yaw)
    return np.stack([np.zeros_like(h), np.zeros_like(h), np.sin(h), np.cos(h)], axis=-1)  # xyzw


def _segment_frames(g, phi, gamma):
    """World poses (centre, yaw) of the three segments and the six wheel centres, vectorised."""
    psi = g[:, 2] - gamma
    e = lambda a: np.stack([np.cos(a), np.sin(a)], axis=-1)  # noqa: E731
    pc = g[:, :2]
    j1, j2 = pc + e(psi), pc - e(psi)
    ph, pt = psi + phi[:, 0], psi - phi[:, 1]
    head_axle, tail_axle = j1 + e(ph), j2 - e(pt)
    segs = {
        "tail": (0.5 * (j2 + tail_axle), pt, tail_axle),
        "mid": (pc, psi, pc),
        "head": (0.5 * (j1 + head_axle), ph, head_axle),
    }
    return segs


def write_recording(path, summary: dict, scenario_text: str, ts: dict, gamma: float, geometry: dict) -> Path:
    """Write ``recording.rrd`` from the run's time series.

    Parameters
    ----------
    path : str or Path
        The .rrd file to write.
    summary : dict
        The run's summary (its top-level facts become recording properties).
    scenario_text : str
        The scenario file's text, stored as a property.
    ts : dict of str to ndarray
        The columns of ``timeseries.npz`` (see :func:`snakectl.runner.timeseries`).
    gamma : float
        gamma*, rad.
    geometry : dict
        ``wheel_radius``, ``wheel_width``, ``track`` (m), ``height`` (axle height, m).

    Returns
    -------
    Path
    """
    path = Path(path)
    rec = rr.RecordingStream("snakectl", recording_id=f"{summary['scenario']}")
    rec.save(str(path))
    t = np.asarray(ts["t"], float)
    tc = [rr.TimeColumn("sim_time", duration=t)]
    z0 = geometry["height"]

    def scalars(entity, values, names=None):
        v = np.asarray(values, float)
        if v.ndim == 1:
            v = v[:, None]
        rec.send_columns(entity, indexes=tc, columns=rr.Scalars.columns(scalars=v))
        if names is not None:
            rec.log(entity, rr.SeriesLines(names=names), static=True)

    # 3-D scene ---------------------------------------------------------------------------------
    g, phi = ts["g"], ts["phi"]
    segs = _segment_frames(g, phi, gamma)
    r, w, tr = geometry["wheel_radius"], geometry["wheel_width"], geometry["track"]
    wheel_centres, wheel_yaws = [], []
    for name, (centre, yaw, axle) in segs.items():
        pos = np.column_stack([centre, np.full(len(t), z0)])
        rec.send_columns(
            f"world/snake/{name}",
            indexes=tc,
            columns=rr.Transform3D.columns(translation=pos, quaternion=_yaw_quat(yaw)),
        )
        rec.log(
            f"world/snake/{name}/body",
            rr.Capsules3D(
                lengths=[_SEGMENT_LEN[name]],
                radii=[0.03],
                translations=[[-_SEGMENT_LEN[name] / 2, 0, 0]],
                quaternions=[[0.0, np.sqrt(0.5), 0.0, np.sqrt(0.5)]],
                colors=[_COLORS[name]],
            ),
            static=True,
        )
        n = np.stack([-np.sin(yaw), np.cos(yaw)], axis=-1) * (tr / 2)
        for side in (+1, -1):
            wheel_centres.append(axle + side * n)
            wheel_yaws.append(yaw)
    wc = np.stack(wheel_centres, axis=1)  # (n, 6, 2)
    wy = np.stack(wheel_yaws, axis=1)
    centres = np.concatenate([wc, np.full((*wc.shape[:2], 1), z0)], axis=2).reshape(-1, 3)
    # a cylinder's axis is its local z: turn it onto the axle (world yaw + 90 deg about x, then yaw)
    qy = _yaw_quat(wy.reshape(-1))
    qx = np.array([np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])
    quats = _quat_mul(qy, np.broadcast_to(qx, qy.shape))
    rec.send_columns(
        "world/snake/wheels",
        indexes=tc,
        columns=rr.Cylinders3D.columns(
            centers=centres,
            quaternions=quats,
            lengths=np.full(len(centres), w),
            radii=np.full(len(centres), r),
        ).partition(np.full(len(t), 6)),
    )
    rec.send_columns(
        "world/snake/trail",
        indexes=tc,
        columns=rr.Points3D.columns(positions=np.column_stack([g[:, :2], np.zeros(len(t))])),
    )
    gr = ts["g_r"]
    rec.send_columns(
        "world/reference/frame",
        indexes=tc,
        columns=rr.Transform3D.columns(
            translation=np.column_stack([gr[:, :2], np.zeros(len(t))]), quaternion=_yaw_quat(gr[:, 2])
        ),
    )
    rec.log(
        "world/reference/frame/axes",
        rr.Arrows3D(vectors=[[0.4, 0, 0], [0, 0.4, 0]], colors=[(230, 60, 60), (60, 200, 60)]),
        static=True,
    )
    rec.log(
        "world/reference/path",
        rr.LineStrips3D(
            [np.column_stack([gr[:, :2], np.zeros(len(t))])], colors=[(230, 60, 60)], radii=[0.01]
        ),
        static=True,
    )
    rec.log(
        "world/snake/path",
        rr.LineStrips3D(
            [np.column_stack([g[:, :2], np.zeros(len(t))])], colors=[(60, 120, 230)], radii=[0.005]
        ),
        static=True,
    )
    f = ts["f"]
    if np.any(np.isfinite(f)):
        c, s = np.cos(gr[:, 2]), np.sin(gr[:, 2])
        tx = gr[:, 0] + c * f[:, 0] - s * f[:, 1]
        ty = gr[:, 1] + s * f[:, 0] + c * f[:, 1]
        rec.send_columns(
            "world/target",
            indexes=tc,
            columns=rr.Transform3D.columns(
                translation=np.column_stack([tx, ty, np.zeros(len(t))]),
                quaternion=_yaw_quat(gr[:, 2] + f[:, 2]),
            ),
        )
        rec.log(
            "world/target/axes",
            rr.Arrows3D(vectors=[[0.3, 0, 0], [0, 0.3, 0]], colors=[(200, 60, 200), (200, 60, 200)]),
            static=True,
        )

    # time series -------------------------------------------------------------------------------
    scalars("plots/z/norm", ts["z_norm"])
    scalars("plots/z/z_g", ts["z"][:, :3], ["x", "y", "theta"])
    scalars("plots/z/z_eta", ts["z"][:, 3:], ["eta1", "eta2"])
    scalars("plots/error/position_m", ts["position_error"])
    scalars("plots/error/heading_rad", ts["heading_error"])
    scalars("plots/shape/phi", ts["phi"], ["phi1", "phi2"])
    scalars("plots/shape/phi_r", ts["phi_r"], ["phi_r1", "phi_r2"])
    scalars("plots/rates/commanded", ts["phi_dot_cmd"], ["phi1_dot_cmd", "phi2_dot_cmd"])
    scalars("plots/rates/measured", ts["phi_dot"], ["phi1_dot", "phi2_dot"])
    scalars("plots/v", ts["v"], ["v_l", "v_theta"])
    scalars("plots/transversality/sigma_min_H", ts["sigma_min_H"])
    scalars("plots/transversality/gap", ts["tf_gap"])
    if "slip_t" in ts:
        ts_slip = [rr.TimeColumn("sim_time", duration=np.asarray(ts["slip_t"], float))]
        for key, entity in (
            ("slip_lateral", "lateral_m_s"),
            ("slip_normal", "normal_n"),
            ("slip_friction_use", "friction_use"),
        ):
            rec.send_columns(
                f"plots/slip/{entity}",
                indexes=ts_slip,
                columns=rr.Scalars.columns(scalars=np.asarray(ts[key], float)),
            )
            rec.log(f"plots/slip/{entity}", rr.SeriesLines(names=list(WHEEL_ORDER)), static=True)

    # properties and blueprint ------------------------------------------------------------------
    facts = {
        k: summary[k]
        for k in (
            "scenario",
            "plant",
            "controller",
            "control_mode",
            "control_rate_hz",
            "time_scale",
            "completed",
            "stop_reason",
        )
        if k in summary
    }
    rec.send_property("scenario", rr.AnyValues(text=scenario_text))
    rec.send_property("run", rr.AnyValues(facts=json.dumps(facts)))
    rec.send_property("versions", rr.AnyValues(versions=json.dumps(summary.get("versions", {}))))
    plots = [
        rrb.TimeSeriesView(origin="plots/z", name="||z||, z_g, z_eta"),
        rrb.TimeSeriesView(origin="plots/error", name="tracking error"),
        rrb.TimeSeriesView(origin="plots/shape", name="phi and phi_r"),
        rrb.TimeSeriesView(origin="plots/rates", name="joint rates"),
        rrb.TimeSeriesView(origin="plots/transversality", name="transversality margins"),
    ]
    if "slip_t" in ts:
        plots.append(rrb.TimeSeriesView(origin="plots/slip", name="slip, loads, friction use"))
    rec.send_blueprint(
        rrb.Blueprint(
            rrb.Horizontal(
                rrb.Spatial3DView(origin="world", name="snake"), rrb.Vertical(*plots), column_shares=[3, 2]
            ),
            collapse_panels=True,
        )
    )
    rec.flush()
    return path


def write_empty_recording(path, summary: dict, scenario_text: str) -> Path:
    """A recording with the properties only, for a run stopped before its first sample."""
    rec = rr.RecordingStream("snakectl", recording_id=f"{summary['scenario']}")
    rec.save(str(path))
    rec.send_property("scenario", rr.AnyValues(text=scenario_text))
    rec.send_property(
        "run",
        rr.AnyValues(facts=json.dumps({k: summary.get(k) for k in ("scenario", "completed", "stop_reason")})),
    )
    rec.flush()
    return Path(path)


def _quat_mul(a, b):
    """Hamilton product of xyzw quaternions, row-wise."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


__all__ = ["write_empty_recording", "write_recording"]
