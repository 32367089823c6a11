"""Plants: what the controller drives, behind one interface (:class:`snakectl.plants.base.Plant`)."""

from snakectl.plants.base import STATE_FIELDS, STATE_SIZE, Plant, PlantError
from snakectl.plants.kinematic import KinematicPlant

__all__ = ["STATE_FIELDS", "STATE_SIZE", "KinematicPlant", "Plant", "PlantError"]
