"""The arithmetic behind the recording's drawing, the video and the viewer snapshots, without
running anything."""

from __future__ import annotations

import numpy as np
import pytest

from snakectl.io.budget import estimate
from snakectl.io.loading import load_scenario
from snakectl.io.recording import _friction_colors, blueprint
from snakectl.io.video import frame_times, frames_qpos
from snakectl.io.viewer import _fronts

from conftest import ROOT

MUJOCO = ROOT / "snakectl" / "scenarios" / "paper_section5_mujoco.yaml"


@pytest.mark.parametrize(
    ("t_end", "fps", "speed", "n", "step"),
    [(2.0, 12.5, 1.0, 25, 0.08), (4.0, 30.0, 2.0, 60, 1 / 15), (1.0, 30.0, 0.5, 60, 1 / 60)],
)
def test_frame_times_hold_duration_x_fps_over_speed_frames(t_end, fps, speed, n, step):
    t = frame_times(t_end, fps, speed)
    assert t.size == n
    np.testing.assert_allclose(np.diff(t), step, rtol=1e-12)
    assert t[0] == 0.0 and t[-1] < t_end


def test_a_frame_shows_the_last_logged_pose_at_or_before_its_time():
    t_log = np.array([0.0, 0.1, 0.2])
    qpos = np.array([[0.0], [1.0], [2.0]])
    got = frames_qpos(t_log, qpos, [0.0, 0.05, 0.1, 0.19999, 0.25])
    np.testing.assert_array_equal(got[:, 0], [0.0, 0.0, 1.0, 1.0, 2.0])


def test_friction_colours_run_from_green_to_red_at_the_cone():
    c = _friction_colors(np.array([0.0, 0.5, 1.0, 3.0, np.nan]))
    assert tuple(c[0]) == (0, 255, 38) and tuple(c[2]) == (255, 0, 38)
    assert tuple(c[1][:2]) == (255, 255)  # yellow half way
    np.testing.assert_array_equal(c[3], c[2])  # beyond the cone: as at it
    np.testing.assert_array_equal(c[4], c[0])  # no contact: no friction used


def test_snapshot_brings_each_tab_to_the_front_for_its_views():
    bp = {
        "/container/root": {
            "ContainerBlueprint": {"container_kind": "Horizontal", "contents": ["view/a", "container/tabs"]}
        },
        "/container/tabs": {
            "ContainerBlueprint": {
                "container_kind": "Tabs",
                "contents": ["container/g", "container/v"],
                "active_tab": "container/g",
            }
        },
        "/container/g": {"ContainerBlueprint": {"container_kind": "Grid", "contents": ["view/b", "view/c"]}},
        "/container/v": {"ContainerBlueprint": {"container_kind": "Vertical", "contents": "view/d"}},
    }
    groups = list(_fronts(bp))
    assert groups[0] == (None, ["a"])
    assert groups[1] == (
        {"/container/tabs": {"ContainerBlueprint": {"active_tab": "container/g"}}},
        ["b", "c"],
    )
    assert groups[2] == ({"/container/tabs": {"ContainerBlueprint": {"active_tab": "container/v"}}}, ["d"])


def test_the_blueprint_has_one_view_per_quantity_and_unit():
    """The views of a MuJoCo TF run with perturbation signals: each origin holds one unit."""
    n = 10
    ts = {
        "t": np.linspace(0, 1, n),
        "g": np.zeros((n, 3)),
        "g_r": np.zeros((n, 3)),
        "z": np.zeros((n, 5)),
        "v": np.zeros((n, 2)),
        "sigma_min_H": np.zeros(n),
        "slip_t": np.linspace(0, 1, n),
        "g_measured": np.zeros((n, 3)),
    }
    names = _view_names(blueprint(ts, "snake_scene", video=True))
    for unit in (
        "||z||",
        "log10 ||z||",
        "position error, m",
        "heading error, rad",
        "v_l, m/s",
        "v_theta, rad/s",
    ):
        assert unit in names
    for unit in ("lateral slip, m/s", "normal force, N", "sigma_min(H)", "condition-2 gap", "video"):
        assert unit in names
    assert len(names) == len(set(names))


def _view_names(bp) -> list[str]:
    import rerun.blueprint as rrb

    out = []

    def walk(node):
        if isinstance(node, rrb.View):
            out.append(str(node.name))
        for child in getattr(node, "contents", []) or []:
            walk(child)

    walk(bp.root_container)
    return out


def test_a_video_adds_its_frames_to_the_disk_estimate():
    base = load_scenario(MUJOCO, {"duration": 10.0})
    video = load_scenario(MUJOCO, {"duration": 10.0, "outputs.video.enabled": True})
    big = load_scenario(MUJOCO, {"duration": 10.0, "outputs.video.enabled": True, "outputs.video.fps": 60.0})
    d0, d1, d2 = (estimate(s, 20).disk_bytes for s in (base, video, big))
    assert d1 - d0 == 300 * 16000  # 10 s x 30 fps, 16 kB a 640 x 480 frame (twice 8 kB)
    assert d2 - d0 == 2 * (d1 - d0)
