"""The snake on MuJoCo contact physics: the MJCF model and its editing
(:mod:`~snakectl.plants.mujoco.model`), its settings (:mod:`~snakectl.plants.mujoco.spec`), the
plant with its slip log and its compiled loop (:mod:`~snakectl.plants.mujoco.plant`,
:mod:`~snakectl.plants.mujoco.kernels`)."""

from snakectl.core.registry import register
from snakectl.plants.mujoco.plant import MujocoPlant
from snakectl.plants.mujoco.spec import MujocoPlantSpec

register(
    "plant",
    "mujoco",
    MujocoPlantSpec,
    MujocoPlant,
    summary="the MJCF snake of models/ on MuJoCo contact physics",
)

__all__ = ["MujocoPlant", "MujocoPlantSpec"]
