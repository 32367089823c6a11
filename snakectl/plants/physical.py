"""What contact physics can do to the snake that the kinematic model cannot express: the
settings of the physical perturbations of a scenario's ``perturbations:`` block.

Per-wheel friction drawn from a range, payloads on named segments, a sloped or rough floor and
pushes on a body are properties of the physical plant, stated here as settings that any
contact-physics plant can take (they name the snake's segments and wheels, not a simulator's
bodies); the MuJoCo plant builds them into its model or applies them during the run
(:class:`~snakectl.plants.mujoco.plant.MujocoPlant`), and a plant without contact physics (the
kinematic model) refuses them. They live beside the plant interface, not inside the MuJoCo
package, so that the layers above read them without importing a simulator.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import Field, model_validator

from snakectl.core.spec import MAX_TIME_S, Spec, Vec2, Vec3, bounded
from snakectl.plants.base import SEGMENTS

#: The bodies a push may act on.
PUSH_BODIES = SEGMENTS


class PayloadSpec(Spec):
    """A point-like mass fixed to one segment."""

    segment: Literal["tail", "mid", "head"]
    """The segment that carries it."""
    mass_kg: bounded(0.0, 1e3)
    """Its mass, kg (0 < m <= 1000)."""
    offset_m: Vec3 | None = None
    """Where it sits in the segment's body frame (x forward along the segment from its joint or, for
    the mid-segment, from P_c; z up), m, each within +-10; null: 5 cm above the segment's axle
    (``[-L, 0, 0.05]`` on the tail, ``[0, 0, 0.05]`` on the mid-segment, ``[L, 0, 0.05]`` on the
    head). Over an axle it loads that axle's wheels only; elsewhere it pitches the snake about the
    line of its axles, which in the nominal stance is one straight line, so that a payload off it
    can tip the snake over.
    """

    def position(self, link_length: float) -> list[float]:
        """Its offset in the segment's body frame, m, for a snake of link length L (m)."""
        if self.offset_m is not None:
            return [float(v) for v in self.offset_m]
        x = {"tail": -link_length, "mid": 0.0, "head": link_length}[self.segment]
        return [float(x), 0.0, 0.05]

    @model_validator(mode="after")
    def _offset_bounded(self):
        if self.offset_m is not None and any(abs(v) > 10.0 for v in self.offset_m):
            raise ValueError("offset_m: each component must be within +-10 m")
        return self


class RoughnessSpec(Spec):
    """A seeded height field: smooth random terrain of a given amplitude and wavelength."""

    amplitude_m: bounded(0.0, 1.0)
    """Standard deviation of the terrain height, m (0 < a <= 1)."""
    wavelength_m: bounded(0.0, 100.0)
    """Dominant wavelength of the terrain's bumps, m (0 < l <= 100); the grid spacing is at most a
    1/8 of it, and the grid at most 1024 x 1024 points.
    """
    extent_m: bounded(0.0, 1000.0) = 20.0
    """Half-width of the square of terrain centred on the origin, m; beyond it the snake would
    drive off the height field (the run is refused if the reference leaves it).
    """


class FloorSpec(Spec):
    """The floor's slope and roughness."""

    slope_deg: Annotated[float, Field(ge=0.0, le=45.0, allow_inf_nan=False)] = 0.0
    """Inclination of the floor, degrees (0 <= s <= 45): gravity gets a component along the floor
    (pose, path and slip stay in the floor's frame).
    """
    slope_direction_deg: Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)] = 0.0
    """Direction of steepest descent in the floor's x-y plane, degrees from +x."""
    roughness: RoughnessSpec | None = None
    """A seeded height field instead of a flat floor; null: flat."""


class PushSpec(Spec):
    """A force on a segment for a short time: an impulse of ``force_n x duration_s``."""

    t_s: Annotated[float, Field(ge=0.0, le=MAX_TIME_S, allow_inf_nan=False)]
    """Start time on the run's time axis, s (the first control instant at or after it)."""
    duration_s: bounded(0.0, 100.0) = 0.1
    """How long the force acts, s (rounded to whole control periods, at least one)."""
    body: Literal["tail", "mid", "head"] = "mid"
    """The segment pushed (at its centre of mass)."""
    force_n: bounded(0.0, 1e5)
    """Magnitude of the horizontal force, N."""
    direction_deg: Annotated[float, Field(ge=-360.0, le=360.0, allow_inf_nan=False)] = 90.0
    """Direction of the force in the world x-y plane, degrees from +x."""

    def instants(self, dt: float) -> tuple[int, int]:
        """The control instants the push acts on: the first ``k0`` (the first ``k dt >= t_s``, to
        1e-9 of a period) and how many, ``max(1, round(duration_s / dt))``; dt in s."""
        return math.ceil(self.t_s / dt - 1e-9), max(1, round(self.duration_s / dt))

    def window(self, dt: float) -> tuple[float, float]:
        """``[t_start, t_end)`` of the control instants it acts on, s (dt in s)."""
        k0, n = self.instants(dt)
        return k0 * dt, (k0 + n) * dt


class PhysicalPerturbations(Spec):
    """The MuJoCo-only part of ``perturbations:``, as the MuJoCo plant receives it."""

    wheel_friction: Vec2 | None = None
    """Range ``[lo, hi]`` of the sliding friction coefficient, drawn uniformly and independently
    for each of the six wheels from the scenario's seed (0 < lo <= hi <= 100); null: every wheel
    has ``plant.friction``.
    """
    payload: list[PayloadSpec] = []
    """Masses fixed to segments."""
    floor: FloorSpec | None = None
    """A sloped or rough floor; null: flat and level."""
    pushes: list[PushSpec] = []
    """Force impulses on segments at given times."""
    torque_limit_nm: bounded(0.0, 1e6) | None = None
    """Largest joint torque of each velocity servo, N m (the actuators' force range); null: the
    plant's ``force_limit``.
    """

    @model_validator(mode="after")
    def _range_ordered(self):
        w = self.wheel_friction
        if w is not None and not (0.0 < w[0] <= w[1] <= 100.0):
            raise ValueError("wheel_friction must be [lo, hi] with 0 < lo <= hi <= 100")
        return self

    def draws_from_seed(self) -> bool:
        """Whether the plant draws from the scenario's seed: a range of wheel frictions wider than
        a point, or a rough floor."""
        w = self.wheel_friction
        return (w is not None and w[0] < w[1]) or (
            self.floor is not None and self.floor.roughness is not None
        )

    def is_null(self) -> bool:
        """Whether this changes nothing of the plant."""
        f = self.floor
        flat = f is None or (f.slope_deg == 0.0 and f.roughness is None)
        return (
            self.wheel_friction is None
            and not self.payload
            and flat
            and not self.pushes
            and self.torque_limit_nm is None
        )


#: Grid cells per dominant wavelength of the terrain, at least: the triangulated height field then
#: follows a sinusoid of that wavelength to within 1 - cos(pi / 8) = 8 % of its amplitude.
TERRAIN_CELLS_PER_WAVELENGTH = 8
#: Most grid points per side of the height field (1024 x 1024 float32 heights are 4 MiB, and
#: MuJoCo's height-field collision stays local, so only memory and build time grow with it).
MAX_TERRAIN_POINTS = 1024
#: Fewest grid cells per side, so that even a terrain far wider than its square has some shape.
MIN_TERRAIN_CELLS = 16


def terrain_grid(roughness: RoughnessSpec) -> tuple[int, float]:
    """The grid of a rough floor's height field.

    Parameters
    ----------
    roughness : RoughnessSpec

    Returns
    -------
    points : int
        Grid points per side (the grid is ``points x points`` over ``[-extent, extent]^2``);
        may exceed :data:`MAX_TERRAIN_POINTS`, which the plant's validation refuses.
    spacing : float
        Distance between neighbouring points, m (at most ``wavelength_m / 8``).
    """
    extent = float(roughness.extent_m)
    cell = float(roughness.wavelength_m) / TERRAIN_CELLS_PER_WAVELENGTH
    # the tolerance keeps an exact ratio (e.g. extent 20, wavelength 1: 320 cells) from rounding up
    cells = max(MIN_TERRAIN_CELLS, math.ceil(2.0 * extent / cell * (1.0 - 1e-12)))
    return cells + 1, 2.0 * extent / cells


__all__ = [
    "MAX_TERRAIN_POINTS",
    "MIN_TERRAIN_CELLS",
    "PUSH_BODIES",
    "TERRAIN_CELLS_PER_WAVELENGTH",
    "FloorSpec",
    "PayloadSpec",
    "PhysicalPerturbations",
    "PushSpec",
    "RoughnessSpec",
    "terrain_grid",
]
