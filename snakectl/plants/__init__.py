"""Plants: what the controller drives, behind one interface (:class:`~snakectl.plants.base.Plant`):
the exact kinematic model (:mod:`~snakectl.plants.kinematic`) and MuJoCo contact physics
(:mod:`~snakectl.plants.mujoco`). Importing this package registers both."""

from snakectl.plants.base import STATE_FIELDS, STATE_SIZE, Plant, PlantError
from snakectl.plants.kinematic import KinematicPlant, KinematicPlantSpec
from snakectl.plants.mujoco import MujocoPlantSpec  # registered after the kinematic plant


def __getattr__(name):
    if name == "MujocoPlant":  # imported on first use: it loads MuJoCo
        from snakectl.plants.mujoco.plant import MujocoPlant

        return MujocoPlant
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "STATE_FIELDS",
    "STATE_SIZE",
    "KinematicPlant",
    "KinematicPlantSpec",
    "MujocoPlant",
    "MujocoPlantSpec",
    "Plant",
    "PlantError",
]
