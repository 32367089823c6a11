"""Rerun recordings of a run (timeline ``sim_time``).

A recording receives samples that the run already holds; it computes no physics or control.
Everything is sent column-wise (``send_columns``), one call per entity and block of
:data:`BLOCK` samples, each block flushed to the file before the next is built, so that writing
a recording costs a small fraction of the run and its memory does not grow with the run's
length. One ``_log_*`` function per stream:

* ``world/snake/{tail,mid,head}``: segment poses (transforms) with a capsule each, sized from
  the plant's geometry; ``world/snake/wheels``: the six wheels; ``world/snake/trail`` and
  ``world/snake/path``: the path of P_c;
* ``world/measured``: in a perturbed run, what the controller read: the measured frame R_c
  (axes), the measured snake as a grey polyline and its trail;
* ``world/reference/frame`` (g_r, with axes) and ``world/reference/path``; ``world/target``:
  the TF target ``g_r f_g`` that the snake tracks (controllers with a transverse function);
* ``plots/...``: ||z||, z_g, z_eta, position and heading errors, phi and phi_r, commanded and
  measured joint rates, v, the transversality margins (each where the run has it; a perturbed
  run adds the controller's own ||z|| from its measurements, the measured minus true pose and
  shape, and the applied joint rates), and for
  MuJoCo runs the per-wheel slip, normal force and friction use.

The blueprint (:func:`blueprint`) puts the 3-D view beside the plots. Recording properties carry
the scenario's text, the summary's top-level facts and the package versions.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from scipy.spatial.transform import Rotation

from snakectl.core import signals
from snakectl.plants.base import Geometry
from snakectl.plants.mujoco.spec import SEGMENTS, WHEELS

_COLORS = {"tail": (90, 160, 230), "mid": (240, 170, 60), "head": (110, 200, 120)}
_REFERENCE_RED = (230, 60, 60)
_PATH_BLUE = (60, 120, 230)
_TARGET_MAGENTA = (200, 60, 200)
_MEASURED_GREY = (150, 150, 150)
#: Facts of the summary stored as the recording's ``run`` property.
_FACTS = (
    "scenario",
    "plant",
    "controller",
    "control_mode",
    "control_rate_hz",
    "time_scale",
    "completed",
    "stop_reason",
    "recording_id",
)


def _yaw_quat(yaw) -> np.ndarray:
    """xyzw quaternions (rerun's order) of rotations by yaw (rad) about z, shape (n, 4)."""
    return Rotation.from_euler("z", np.asarray(yaw, float)[:, None]).as_quat()


def _segment_frames(g, phi, gamma, link_length):
    """World (centre, yaw, axle centre) of the three segments, vectorised over samples."""
    psi = g[:, 2] - gamma

    def e(a):
        return link_length * np.stack([np.cos(a), np.sin(a)], axis=-1)

    pc = g[:, :2]
    j1, j2 = pc + e(psi), pc - e(psi)
    ph, pt = psi + phi[:, 0], psi - phi[:, 1]
    head_axle, tail_axle = j1 + e(ph), j2 - e(pt)
    return {
        "tail": (0.5 * (j2 + tail_axle), pt, tail_axle),
        "mid": (pc, psi, pc),
        "head": (0.5 * (j1 + head_axle), ph, head_axle),
    }


def _flat(xy, z=0.0):
    return np.column_stack([xy, np.full(len(xy), z)])


#: Most points of a whole path drawn as one line (the per-sample trail keeps every sample).
PATH_POINTS = 50000


def _path(xy):
    """A whole path as 3-D points, every k-th sample (and the last) up to :data:`PATH_POINTS`."""
    k = max(1, -(-len(xy) // PATH_POINTS))
    return _flat(np.concatenate([xy[::k], xy[-1:]]) if k > 1 else xy)


#: Samples per block of a recording (the memory of writing one is bounded by a block's).
BLOCK = 5000


class _Log:
    """The recording stream and the time index of the block being written.

    ``first``: this is the first block (static data, such as names and whole paths, is logged
    with it); ``whole``: the run's whole time series, for the static paths.
    """

    def __init__(self, rec: rr.RecordingStream, t, whole: dict, first: bool):
        self.rec = rec
        self.n = len(t)
        self.index = [rr.TimeColumn("sim_time", duration=np.asarray(t, float))]
        self.whole = whole
        self.first = first

    def static(self, entity, archetype):
        if self.first:
            self.rec.log(entity, archetype, static=True)

    def scalars(self, entity, values, names=None, index=None):
        v = np.asarray(values, float)
        if v.ndim == 1:
            v = v[:, None]
        self.rec.send_columns(entity, indexes=index or self.index, columns=rr.Scalars.columns(scalars=v))
        if names is not None:
            self.static(entity, rr.SeriesLines(names=list(names)))


def _log_segments(log: _Log, ts, gamma, geo: Geometry):
    """The three segments as capsules and the six wheels as cylinders, moving with the run."""
    segs = _segment_frames(ts["g"], ts["phi"], gamma, geo.link_length)
    lengths = {"tail": geo.link_length, "mid": 2.0 * geo.link_length, "head": geo.link_length}
    along_x = Rotation.from_euler("y", 90.0, degrees=True).as_quat()  # a capsule's axis is its z
    wheel_centres, wheel_yaws = [], []
    for name in SEGMENTS:
        centre, yaw, axle = segs[name]
        log.rec.send_columns(
            f"world/snake/{name}",
            indexes=log.index,
            columns=rr.Transform3D.columns(
                translation=_flat(centre, geo.wheel_radius), quaternion=_yaw_quat(yaw)
            ),
        )
        log.static(
            f"world/snake/{name}/body",
            rr.Capsules3D(
                lengths=[lengths[name]],
                radii=[geo.link_radius],
                translations=[[-lengths[name] / 2, 0, 0]],
                quaternions=[along_x],
                colors=[_COLORS[name]],
            ),
        )
        n = np.stack([-np.sin(yaw), np.cos(yaw)], axis=-1) * (geo.track / 2)
        for side in (+1, -1):  # left, right: the order of WHEELS
            wheel_centres.append(axle + side * n)
            wheel_yaws.append(yaw)
    wc = np.stack(wheel_centres, axis=1)  # (n, 6, 2)
    wy = np.stack(wheel_yaws, axis=1)
    centres = np.concatenate([wc, np.full((*wc.shape[:2], 1), geo.wheel_radius)], axis=2).reshape(-1, 3)
    # a cylinder's axis is its local z: turn it onto the axle (90 deg about x, then the yaw)
    quats = (
        Rotation.from_euler("z", wy.reshape(-1)[:, None]) * Rotation.from_euler("x", 90.0, degrees=True)
    ).as_quat()
    log.rec.send_columns(
        "world/snake/wheels",
        indexes=log.index,
        columns=rr.Cylinders3D.columns(
            centers=centres,
            quaternions=quats,
            lengths=np.full(len(centres), geo.wheel_width),
            radii=np.full(len(centres), geo.wheel_radius),
        ).partition(np.full(log.n, len(WHEELS))),
    )


def _log_snake_path(log: _Log, ts):
    """The path of P_c: a growing trail and the whole path."""
    g = ts["g"]
    log.rec.send_columns(
        "world/snake/trail", indexes=log.index, columns=rr.Points3D.columns(positions=_flat(g[:, :2]))
    )
    log.static(
        "world/snake/path",
        rr.LineStrips3D([_path(log.whole["g"][:, :2])], colors=[_PATH_BLUE], radii=[0.005]),
    )


def _log_reference(log: _Log, ts):
    """The reference frame g_r with its axes, and its whole path."""
    gr = ts["g_r"]
    log.rec.send_columns(
        "world/reference/frame",
        indexes=log.index,
        columns=rr.Transform3D.columns(translation=_flat(gr[:, :2]), quaternion=_yaw_quat(gr[:, 2])),
    )
    log.static(
        "world/reference/frame/axes",
        rr.Arrows3D(vectors=[[0.4, 0, 0], [0, 0.4, 0]], colors=[_REFERENCE_RED, (60, 200, 60)]),
    )
    log.static(
        "world/reference/path",
        rr.LineStrips3D([_path(log.whole["g_r"][:, :2])], colors=[_REFERENCE_RED], radii=[0.01]),
    )


def _log_target(log: _Log, ts):
    """The TF target g_r f_g, for controllers that have a transverse function f."""
    if "f" not in ts or not np.any(np.isfinite(log.whole["f"])):
        return
    gr, f = ts["g_r"], ts["f"]
    c, s = np.cos(gr[:, 2]), np.sin(gr[:, 2])
    target = np.column_stack([gr[:, 0] + c * f[:, 0] - s * f[:, 1], gr[:, 1] + s * f[:, 0] + c * f[:, 1]])
    log.rec.send_columns(
        "world/target",
        indexes=log.index,
        columns=rr.Transform3D.columns(translation=_flat(target), quaternion=_yaw_quat(gr[:, 2] + f[:, 2])),
    )
    log.static(
        "world/target/axes",
        rr.Arrows3D(vectors=[[0.3, 0, 0], [0, 0.3, 0]], colors=[_TARGET_MAGENTA, _TARGET_MAGENTA]),
    )


def _log_measured(log: _Log, ts, gamma, geo: Geometry):
    """What the controller read in a perturbed run: the measured frame of R_c, the snake drawn
    from the measured pose and shape, its trail, and the measured minus true pose and shape."""
    if "g_measured" not in ts:
        return
    gm, pm = ts["g_measured"], ts["phi_measured"]
    log.rec.send_columns(
        "world/measured/frame",
        indexes=log.index,
        columns=rr.Transform3D.columns(
            translation=_flat(gm[:, :2], geo.wheel_radius), quaternion=_yaw_quat(gm[:, 2])
        ),
    )
    log.static(
        "world/measured/frame/axes",
        rr.Arrows3D(vectors=[[0.3, 0, 0], [0, 0.3, 0]], colors=[_MEASURED_GREY, _MEASURED_GREY]),
    )
    segs = _segment_frames(gm, pm, gamma, geo.link_length)
    psi = gm[:, 2] - gamma
    along = geo.link_length * np.stack([np.cos(psi), np.sin(psi)], axis=-1)
    # tail axle, joint 2, P_c, joint 1, head axle: the measured snake's backbone
    chain = np.stack(
        [segs["tail"][2], gm[:, :2] - along, gm[:, :2], gm[:, :2] + along, segs["head"][2]], axis=1
    )
    pts = np.concatenate([chain, np.full((*chain.shape[:2], 1), geo.wheel_radius)], axis=2)
    log.rec.send_columns(
        "world/measured/snake",
        indexes=log.index,
        columns=rr.LineStrips3D.columns(strips=list(pts)).partition(np.ones(log.n, dtype=int)),
    )
    log.static("world/measured/snake", rr.LineStrips3D.from_fields(colors=[_MEASURED_GREY], radii=[0.01]))
    log.rec.send_columns(
        "world/measured/trail", indexes=log.index, columns=rr.Points3D.columns(positions=_flat(gm[:, :2]))
    )
    log.static("world/measured/trail", rr.Points3D.from_fields(colors=[_MEASURED_GREY], radii=[0.005]))
    err = gm - ts["g"]
    err[:, 2] = (err[:, 2] + np.pi) % (2 * np.pi) - np.pi
    log.scalars("plots/sensing/pose_error", err, ["x_meas - x", "y_meas - y", "theta_meas - theta"])
    log.scalars("plots/sensing/phi_error", pm - ts["phi"], ["phi1_meas - phi1", "phi2_meas - phi2"])


def _log_tracking_error(log: _Log, ts):
    """||z|| with z_g and z_eta (where the controller has z), and the pose errors."""
    if "z" in ts:
        log.scalars("plots/z/norm", ts["z_norm"])
        log.scalars("plots/z/z_g", ts["z"][:, :3], ["x", "y", "theta"])
        log.scalars("plots/z/z_eta", ts["z"][:, 3:], ["eta1", "eta2"])
    if "z_norm_measured" in ts:  # the controller's own ||z||, from what it measured
        log.scalars("plots/z/norm_measured", ts["z_norm_measured"])
    log.scalars("plots/error/position_m", ts["position_error"])
    log.scalars("plots/error/heading_rad", ts["heading_error"])


def _log_shape(log: _Log, ts):
    """phi and phi_r."""
    log.scalars("plots/shape/phi", ts["phi"], ["phi1", "phi2"])
    log.scalars("plots/shape/phi_r", ts["phi_r"], ["phi_r1", "phi_r2"])


def _log_rates(log: _Log, ts):
    """Commanded and measured joint rates, and the body velocity v where the controller has it."""
    log.scalars("plots/rates/commanded", ts["phi_dot_cmd"], ["phi1_dot_cmd", "phi2_dot_cmd"])
    log.scalars("plots/rates/measured", ts["phi_dot"], ["phi1_dot", "phi2_dot"])
    if "phi_dot_applied" in ts:  # after delay, slew and saturation
        log.scalars("plots/rates/applied", ts["phi_dot_applied"], ["phi1_dot_applied", "phi2_dot_applied"])
    if "v" in ts:
        log.scalars("plots/v", ts["v"], ["v_l", "v_theta"])


def _log_transversality(log: _Log, ts):
    """The transversality margins along the run (sigma_min(H), the condition-2 gap)."""
    if "sigma_min_H" in ts:
        log.scalars("plots/transversality/sigma_min_H", ts["sigma_min_H"])
        log.scalars("plots/transversality/gap", ts["tf_gap"])


def _log_slip(rec: rr.RecordingStream, ts):
    """Per-wheel lateral slip, normal force and friction use of a physics run (on the slip
    log's own times), block by block."""
    if "slip_t" not in ts:
        return
    t = np.asarray(ts["slip_t"], float)
    for a in range(0, t.size, BLOCK):
        part = {
            k: ts[k][a : a + BLOCK] for k in ("slip_t", "slip_lateral", "slip_normal", "slip_friction_use")
        }
        log = _Log(rec, part["slip_t"], ts, first=a == 0)
        for key, entity in (
            ("slip_lateral", "lateral_m_s"),
            ("slip_normal", "normal_n"),
            ("slip_friction_use", "friction_use"),
        ):
            log.scalars(f"plots/slip/{entity}", part[key], WHEELS)
        rec.flush()


def _open(path: Path, summary: dict) -> rr.RecordingStream:
    """The stream saving to ``path``. A signal meanwhile waits: a stream cut off in its
    constructor is left half-built and rerun's destructor prints a traceback."""
    with signals.deferred():
        rec = rr.RecordingStream("snakectl", recording_id=_recording_id(summary))
        rec.save(str(path))
    return rec


def _recording_id(summary: dict) -> str:
    # one id per run (the summary's recording_id): two runs opened together stay two recordings
    return str(summary.get("recording_id") or summary["scenario"])


def _log_properties(rec: rr.RecordingStream, summary: dict, scenario_text: str):
    facts = {k: summary[k] for k in _FACTS if k in summary}
    rec.send_property("scenario", rr.AnyValues(text=scenario_text))
    rec.send_property("run", rr.AnyValues(facts=json.dumps(facts)))
    rec.send_property("versions", rr.AnyValues(versions=json.dumps(summary.get("versions", {}))))


def blueprint(ts) -> rrb.Blueprint:
    """The layout: the 3-D view on the left (three fifths), a column of plots on the right."""
    plots = []
    if "z" in ts:
        plots.append(rrb.TimeSeriesView(origin="plots/z", name="||z||, z_g, z_eta"))
    plots += [
        rrb.TimeSeriesView(origin="plots/error", name="tracking error"),
        rrb.TimeSeriesView(origin="plots/shape", name="phi and phi_r"),
        rrb.TimeSeriesView(origin="plots/rates", name="joint rates"),
    ]
    if "g_measured" in ts:
        plots.append(rrb.TimeSeriesView(origin="plots/sensing", name="measured - true"))
    if "sigma_min_H" in ts:
        plots.append(rrb.TimeSeriesView(origin="plots/transversality", name="transversality margins"))
    if "slip_t" in ts:
        plots.append(rrb.TimeSeriesView(origin="plots/slip", name="slip, loads, friction use"))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(origin="world", name="snake"), rrb.Vertical(*plots), column_shares=[3, 2]
        ),
        collapse_panels=True,
    )


def write_recording(
    path, summary: dict, scenario_text: str, ts: dict, gamma: float, geometry: Geometry
) -> Path:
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
        The columns of ``timeseries.npz`` (see :func:`snakectl.io.run.timeseries`).
    gamma : float
        gamma*, rad.
    geometry : Geometry
        The plant's dimensions, m.

    Returns
    -------
    Path
    """
    path = Path(path)
    rec = _open(path, summary)
    n = len(ts["t"])
    per_sample = {k: v for k, v in ts.items() if not k.startswith("slip_") and len(v) == n}
    for a in range(0, n, BLOCK):
        part = {k: v[a : a + BLOCK] for k, v in per_sample.items()}
        log = _Log(rec, part["t"], ts, first=a == 0)
        _log_segments(log, part, gamma, geometry)
        _log_snake_path(log, part)
        _log_reference(log, part)
        _log_target(log, part)
        _log_measured(log, part, gamma, geometry)
        _log_tracking_error(log, part)
        _log_shape(log, part)
        _log_rates(log, part)
        _log_transversality(log, part)
        rec.flush()  # the block is in the file: its memory is freed before the next is built
    _log_slip(rec, ts)
    _log_properties(rec, summary, scenario_text)
    rec.send_blueprint(blueprint(ts))
    rec.flush()
    return path


def write_empty_recording(path, summary: dict, scenario_text: str) -> Path:
    """A recording with the properties only, for a run stopped before its first sample."""
    rec = _open(Path(path), summary)
    _log_properties(rec, summary, scenario_text)
    rec.flush()
    return Path(path)


__all__ = ["blueprint", "write_empty_recording", "write_recording"]
