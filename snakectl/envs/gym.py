"""The tracking environment for Gymnasium, through shimmy's ``DmControlCompatibilityV0``.

``import snakectl.envs`` registers it as ``snakectl/Tracking-v0``::

    env = gymnasium.make("snakectl/Tracking-v0", scenario="paper_section5_mujoco_fast",
                         render_mode="rgb_array")

Observations are a ``Dict`` of the task's arrays, actions a ``Box`` of the two joint rates
(rad/s). ``rgb_array`` frames come from dm_control's offscreen renderer, by default through the
scene's ``track`` camera; without a display they need MuJoCo's EGL back end, which
``import snakectl.envs`` selects when it comes before MuJoCo's first import (or set
``MUJOCO_GL=egl``).
"""

from __future__ import annotations

#: The environment's Gymnasium id.
ENV_ID = "snakectl/Tracking-v0"
#: Frames of ``rgb_array`` rendering, unless ``render_kwargs`` say otherwise.
RENDER_KWARGS = {"height": 480, "width": 640, "camera_id": "track"}


def make(scenario=None, render_mode: str | None = None, render_kwargs: dict | None = None, **overrides):
    """A Gymnasium environment of a scenario's tracking task (the entry point of ``snakectl/Tracking-v0``).

    Parameters
    ----------
    scenario : str or Path, optional
        As for :func:`snakectl.envs.load` (default: the paper's path on MuJoCo, per-row slow-down).
    render_mode : {None, "rgb_array", "depth_array", "multi_camera", "human"}
        ``human`` needs a display.
    render_kwargs : dict, optional
        ``height``, ``width`` (pixels) and ``camera_id`` of the frames (default
        :data:`RENDER_KWARGS`).
    **overrides
        Dotted scenario keys, as for :func:`snakectl.envs.load`.

    Returns
    -------
    shimmy.DmControlCompatibilityV0
    """
    from shimmy import DmControlCompatibilityV0

    from snakectl.envs.environment import load

    kwargs = dict(RENDER_KWARGS if render_kwargs is None else render_kwargs)
    if render_mode == "multi_camera":  # every camera of the scene, side by side
        kwargs.pop("camera_id", None)
    return DmControlCompatibilityV0(
        load(scenario, **overrides), render_mode=render_mode, render_kwargs=kwargs
    )


def register() -> bool:
    """Register ``snakectl/Tracking-v0`` with Gymnasium, if Gymnasium is installed; True if it is
    (now or already) registered."""
    try:
        import gymnasium
    except ImportError:
        return False
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="snakectl.envs.gym:make", disable_env_checker=False)
    return True


__all__ = ["ENV_ID", "RENDER_KWARGS", "make", "register"]
