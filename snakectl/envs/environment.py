"""A scenario as a ``dm_control.rl.control.Environment``: :func:`load`."""

from __future__ import annotations

from dm_control.rl import control

from snakectl.envs.physics import SnakePhysics
from snakectl.envs.task import Tracking
from snakectl.io import shipped
from snakectl.io.errors import ScenarioError
from snakectl.io.loading import load_scenario
from snakectl.io.run import build_plant

#: The scenario :func:`load` and ``snakectl/Tracking-v0`` use when none is given.
DEFAULT_SCENARIO = shipped.folder("scenario") / "paper_section5_mujoco_fast.yaml"


def _check(scen) -> None:
    """Refuse what an environment episode cannot run as the native loop does."""
    path = str(scen.path)
    spec = scen.spec
    if spec.plant.type != "mujoco":
        raise ScenarioError(
            path,
            "plant.type",
            f"the environment runs on MuJoCo contact physics; this scenario's plant is {spec.plant.type!r}.",
            "use a MuJoCo scenario (e.g. paper_section5_mujoco_fast) or pass "
            "plant={'type': 'mujoco'} to load (snakectl episode: --plant mujoco).",
        )
    if spec.control_mode != "zoh":
        raise ScenarioError(
            path,
            "control_mode",
            "an environment holds each action for one control period; a continuous-time loop has none.",
            "set control_mode: zoh.",
        )
    if scen.governed:
        raise ScenarioError(
            path,
            "governor",
            "a governed clock is built by running the scenario's own controller first; an "
            "environment's policy is not known in advance.",
            "remove the governor: block (a per-row time_scale list keeps a varying clock).",
        )


def load(scenario=None, **overrides) -> control.Environment:
    """The tracking task of a MuJoCo scenario as a dm_control environment.

    Parameters
    ----------
    scenario : str or Path, optional
        A scenario YAML (default :data:`DEFAULT_SCENARIO`, the paper's path on MuJoCo at 679 s).
    **overrides
        Dotted scenario keys, as ``snakectl run --set`` takes them:
        ``load(path, duration=10.0, **{"controller.k_g": 2.0})``.

    Returns
    -------
    dm_control.rl.control.Environment
        Its ``physics`` is a :class:`~snakectl.envs.physics.SnakePhysics`, its ``task`` a
        :class:`~snakectl.envs.task.Tracking`; the control timestep is ``1 / control_rate_hz``
        (s), a whole number of the plant's physics timesteps.

    Raises
    ------
    ScenarioError
        For a scenario the environment cannot run (not on MuJoCo, continuous-time, governed),
        or one ``snakectl validate`` refuses.
    """
    scen = load_scenario(DEFAULT_SCENARIO if scenario is None else scenario, overrides)
    _check(scen)
    plant = build_plant(scen)  # settles once here, so that a bad model fails at load
    physics = SnakePhysics.from_plant(plant, scen.dt)
    task = Tracking(scen)
    return control.Environment(
        physics,
        task,
        time_limit=float("inf"),  # the task ends an episode at the reference's end
        control_timestep=scen.dt,
    )


__all__ = ["DEFAULT_SCENARIO", "load"]
