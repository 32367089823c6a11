"""The paper's figures, drawn from a run: Fig. 2 (||z||), Fig. 3 (paths) and Fig. 4 (shape).

Figures are drawn from recorded samples only; nothing here computes control or physics beyond
placing the snake's parts from (g, phi) with :func:`snakectl.kinematics.snake.segment_poses`.
A long run is drawn from its min-max envelope (:func:`envelope`: per pixel-wide bin of time, the
lowest and the highest sample), which looks the same at the figure's resolution and keeps every
extreme, and its paths from every k-th sample up to :data:`PATH_POINTS`.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from snakectl.kinematics.snake import segment_poses
from snakectl.plants.base import Geometry

_DPI = 130
#: Time bins of a plotted series: more than the figures' width in pixels (8 in x 130 dpi).
ENVELOPE_BINS = 2000
#: Most points of a drawn x-y path.
PATH_POINTS = 20000


#: The keywords of :func:`subplots` that go to the figure, not to its axes.
_FIGURE_KEYS = ("figsize", "layout", "dpi")


def subplots(nrows: int = 1, ncols: int = 1, **kw):
    """A figure and its axes made outside pyplot: no global figure registry and no backend
    chosen, so that a notebook that imports snakectl keeps its own (inline) backend.

    Parameters
    ----------
    nrows, ncols : int
        The grid of axes.
    **kw
        ``figsize`` (in), ``layout``, ``dpi`` for the figure; the rest for
        :meth:`matplotlib.figure.Figure.subplots` (``sharex``, ``squeeze``, ...).

    Returns
    -------
    fig : Figure
    axes : Axes or ndarray of Axes
    """
    fig = Figure(**{k: kw.pop(k) for k in _FIGURE_KEYS if k in kw})
    return fig, fig.subplots(nrows, ncols, **kw)


def envelope(t, y, bins: int = ENVELOPE_BINS):
    """The min-max envelope of a series for drawing: (t, y) if short, else per time bin the
    samples of the lowest and the highest y, in time order (NaNs ignored).

    Parameters
    ----------
    t : ndarray, shape (n,)
        s.
    y : ndarray, shape (n,)
    bins : int

    Returns
    -------
    t, y : ndarray, shape (m,), m <= max(n, 2 bins)
    """
    t, y = np.asarray(t), np.asarray(y, float)
    n = t.size
    if n <= 2 * bins:
        return t, y
    edges = np.linspace(0, n, bins + 1).astype(int)
    keep = []
    for a, b in itertools.pairwise(edges):
        seg = y[a:b]
        if not np.any(np.isfinite(seg)):
            keep.append(a)
            continue
        lo, hi = a + int(np.nanargmin(seg)), a + int(np.nanargmax(seg))
        keep += [min(lo, hi), max(lo, hi)]
    idx = np.unique(np.array(keep))
    return t[idx], y[idx]


def _thin(*arrays, most: int = PATH_POINTS):
    """Every k-th row of each array (and the last), for at most ``most`` points."""
    n = len(arrays[0])
    k = max(1, -(-n // most))
    idx = np.unique(np.append(np.arange(0, n, k), n - 1))
    return [a[idx] for a in arrays]


def _breaklines(ax, breakpoints):
    for tb in breakpoints:
        ax.axvline(tb, color="0.85", lw=0.8, zorder=0)


def figure_z_norm(t, z_norm, breakpoints, path: Path) -> Path:
    """Fig. 2: ||z|| against time, on a linear and on a log axis."""
    fig, (a1, a2) = subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax in (a1, a2):
        _breaklines(ax, breakpoints)
        ax.plot(*envelope(t, z_norm), color="C0", lw=1.0)
        ax.grid(alpha=0.3)
    a1.set_ylabel("||z||")
    a2.set_yscale("log")
    a2.set_ylabel("||z|| (log)")
    a2.set_xlabel("t (s)")
    a1.set_title("Fig. 2 - norm of the tracking error z = (z_g, z_eta)")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path


def _draw_snake(ax, g, phi, gamma, color, geometry: Geometry):
    sp = segment_poses(g, phi, gamma, geometry.link_length)
    line = sp.polyline()
    ax.plot(line[:, 0], line[:, 1], "-", color=color, lw=2.0, solid_capstyle="round")
    ax.plot([sp.joint1[0], sp.joint2[0]], [sp.joint1[1], sp.joint2[1]], "o", color=color, ms=3)
    for centre, heading in (
        (sp.tail_axle, sp.heading_tail),
        (sp.p_c, sp.heading_mid),
        (sp.head_axle, sp.heading_head),
    ):
        n = np.array([-np.sin(heading), np.cos(heading)]) * (0.5 * geometry.track)
        a, b = centre - n, centre + n
        ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="k", lw=1.0)
        ax.plot([a[0], b[0]], [a[1], b[1]], "s", color="k", ms=2.5)


def _draw_frame(ax, g, color, scale=0.35):
    c, s = np.cos(g[2]), np.sin(g[2])
    ax.annotate(
        "",
        xy=(g[0] + scale * c, g[1] + scale * s),
        xytext=(g[0], g[1]),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 1.2},
    )
    ax.annotate(
        "",
        xy=(g[0] - scale * s, g[1] + scale * c),
        xytext=(g[0], g[1]),
        arrowprops={"arrowstyle": "->", "color": color, "lw": 0.8, "alpha": 0.6},
    )


def figure_paths(
    t, g, g_r, phi, gamma, path: Path, every_s: float = 10.0, geometry: Geometry | None = None
) -> Path:
    """Fig. 3: reference and robot x-y paths, with the snake and g_r drawn every 10 s (every
    longer round interval on a long run, so that at most 13 snakes are drawn)."""
    geometry = Geometry() if geometry is None else geometry
    if t[-1] > 12 * every_s:
        every_s = float(10 ** np.ceil(np.log10(t[-1] / 12)))
        every_s *= 0.5 if t[-1] / (0.5 * every_s) <= 12 else 1.0
    fig, ax = subplots(figsize=(8, 7))
    (gr_path,) = _thin(g_r)
    (g_path,) = _thin(g)
    ax.plot(gr_path[:, 0], gr_path[:, 1], ":", color="C3", lw=1.5, label="reference origin (x_r, y_r)")
    ax.plot(g_path[:, 0], g_path[:, 1], "--", color="C0", lw=1.0, label="robot P_c (x, y)")
    snaps = np.arange(0.0, t[-1] + 1e-9, every_s)
    cmap = matplotlib.colormaps["viridis"]
    for i, ts in enumerate(snaps):
        k = int(np.argmin(np.abs(t - ts)))
        col = cmap(i / max(1, len(snaps) - 1))
        _draw_snake(ax, g[k], phi[k], gamma, col, geometry)
        _draw_frame(ax, g_r[k], "C3")
        ax.annotate(
            f"{ts:.0f} s", g_r[k, :2], textcoords="offset points", xytext=(6, 6), fontsize=8, color="C3"
        )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"Fig. 3 - paths; snake and reference frame every {every_s:g} s")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path


def figure_shape(t, phi, phi_r, breakpoints, path: Path) -> Path:
    """Fig. 4: reference and actual joint angles against time."""
    fig, ax = subplots(figsize=(8, 4.5))
    _breaklines(ax, breakpoints)
    ax.plot(*envelope(t, phi[:, 0]), color="C0", lw=0.8, label="phi_1")
    ax.plot(*envelope(t, phi[:, 1]), color="C1", lw=0.8, label="phi_2")
    ax.plot(*envelope(t, phi_r[:, 0]), color="C0", lw=2.0, ls="--", label="phi_r1")
    ax.plot(*envelope(t, phi_r[:, 1]), color="C1", lw=2.0, ls="--", label="phi_r2")
    for y in (np.pi, -np.pi):
        ax.axhline(y, color="r", lw=0.8, ls=":")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("rad")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, ncol=4)
    ax.set_title("Fig. 4 - shape angles phi (oscillating) and phi_r (piecewise smooth); +-pi dotted")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    return path


#: Every figure a run may write (Fig. 2 only for controllers with a tracking error z).
FIGURE_FILES = ("fig2_z_norm.png", "fig3_paths.png", "fig4_shape.png")


def figure_files(result) -> list[str]:
    """The names :func:`write_figures` writes for this run."""
    return list(FIGURE_FILES if result.has("z") else FIGURE_FILES[1:])


def write_figures(result, gamma: float, geometry: Geometry, breakpoints, out: Path) -> list[str]:
    """The paper's figures of a run into the folder ``out``; returns the file names written.

    Fig. 2 needs the tracking error z, so a controller without one (an open-loop gait) gets
    Figs. 3 and 4 only.
    """
    files = []
    if result.has("z"):
        figure_z_norm(result.t, result.z_norm, breakpoints, out / "fig2_z_norm.png")
        files.append("fig2_z_norm.png")
    figure_paths(
        result.t, result.g, result.ref.g_r, result.phi, gamma, out / "fig3_paths.png", geometry=geometry
    )
    figure_shape(result.t, result.phi, result.ref.phi_r, breakpoints, out / "fig4_shape.png")
    return [*files, "fig3_paths.png", "fig4_shape.png"]


__all__ = [
    "FIGURE_FILES",
    "envelope",
    "figure_files",
    "figure_paths",
    "figure_shape",
    "figure_z_norm",
    "write_figures",
]
