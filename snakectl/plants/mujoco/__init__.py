"""The snake on MuJoCo contact physics: the MJCF model and its editing
(:mod:`~snakectl.plants.mujoco.model`), its settings (:mod:`~snakectl.plants.mujoco.spec`), the
plant with its slip log and its compiled loop (:mod:`~snakectl.plants.mujoco.plant`,
:mod:`~snakectl.plants.mujoco.kernels`)."""

from snakectl.core.registry import register
from snakectl.plants.mujoco.spec import MujocoPlantSpec


def _build(spec: MujocoPlantSpec, gamma: float, physical=None, seed: int = 0):
    # MuJoCo and dm_control (some 70 MB and a second of imports) load when a MuJoCo plant is
    # built, not when the registry is read: a kinematic run never imports them
    from snakectl.plants.mujoco.plant import MujocoPlant

    return MujocoPlant(spec, gamma, physical=physical, seed=seed)


register(
    "plant",
    "mujoco",
    MujocoPlantSpec,
    _build,
    summary="the MJCF snake of snakectl/plants/mujoco/models/ on MuJoCo contact physics",
)


def __getattr__(name):
    if name == "MujocoPlant":
        from snakectl.plants.mujoco.plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["MujocoPlant", "MujocoPlantSpec"]
