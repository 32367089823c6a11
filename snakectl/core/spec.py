"""The base of every settings model: strict, frozen, finite.

Components receive their validated spec itself (no parallel dataclass validates it again);
defaults and documentation live on the fields, and ``snakectl/scenarios/README.md``'s key table is
generated from them (``python -m snakectl.io.schema_doc``).
"""

from __future__ import annotations

import typing
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator


def scalar_types(ann) -> set:
    """The plain types an annotation admits (through Annotated, unions, Optional and the items
    of lists; a Literal's values as their types)."""
    if isinstance(ann, type):
        return {ann}
    if typing.get_origin(ann) is typing.Literal:
        return {type(v) for v in typing.get_args(ann)}
    out = set()
    for a in typing.get_args(ann):
        out |= scalar_types(a)
    return out


class Spec(BaseModel):
    """Unknown keys refused, values frozen after validation, NaN and infinity refused, and a
    boolean refused where a number is meant (pydantic's lax mode would read ``true`` as 1)."""

    model_config = ConfigDict(
        extra="forbid", frozen=True, strict=False, allow_inf_nan=False, use_attribute_docstrings=True
    )

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_a_number(cls, value, info: ValidationInfo):
        if isinstance(value, bool):
            admits = scalar_types(cls.model_fields[info.field_name].annotation)
            if bool not in admits and admits & {int, float}:
                raise ValueError("must be a number, not a boolean")
        return value


#: A float > 0 (NaN and infinity refused).
PositiveFloat = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
#: A float >= 0.
NonNegativeFloat = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
#: Three floats.
Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
#: Two floats.
Vec2 = Annotated[list[float], Field(min_length=2, max_length=2)]


# Magnitude bounds. Every float64 key could otherwise take values near 1e308, where the first
# product overflows; each bound is far beyond anything the snake (2 m long, joint rates of tens
# of rad/s) can do, and well inside the range where its arithmetic stays exact enough.

#: Largest |coordinate| of a position, m: 1000 km, where float64 still resolves 1e-10 m.
MAX_POSITION_M = 1e6
#: Largest |velocity| of a reference, m/s or rad/s (the snake's servos reach 40 rad/s).
MAX_SPEED = 100.0
#: Largest |slope| of a reference velocity, m/s^2 or rad/s^2 (100 g).
MAX_ACCELERATION = 1000.0
#: Latest time a scenario may name, s (116 days; control steps are bounded separately).
MAX_TIME_S = 1e7
#: Largest rate of anything sampled, Hz (the control rate's own bound).
MAX_RATE_HZ = 1e5

#: A position coordinate (or a heading), |x| <= 1e6 m (rad).
Coordinate = Annotated[float, Field(ge=-MAX_POSITION_M, le=MAX_POSITION_M, allow_inf_nan=False)]
#: A planar pose (x m, y m, theta rad), each |.| <= 1e6.
Pose = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]
#: A body velocity (m/s, m/s, rad/s), each |.| <= 100.
Velocity3 = Annotated[
    list[Annotated[float, Field(ge=-MAX_SPEED, le=MAX_SPEED, allow_inf_nan=False)]],
    Field(min_length=3, max_length=3),
]
#: The slope of a body velocity (m/s^2, m/s^2, rad/s^2), each |.| <= 1000.
Acceleration3 = Annotated[
    list[Annotated[float, Field(ge=-MAX_ACCELERATION, le=MAX_ACCELERATION, allow_inf_nan=False)]],
    Field(min_length=3, max_length=3),
]
#: A time or duration, 0 < t <= 1e7 s.
Duration = Annotated[float, Field(gt=0.0, le=MAX_TIME_S, allow_inf_nan=False)]
#: A sampling rate, 0 < f <= 1e5 Hz.
Rate = Annotated[float, Field(gt=0.0, le=MAX_RATE_HZ, allow_inf_nan=False)]


def bounded(lo: float | None = None, hi: float | None = None, *, lo_open: bool = True) -> type:
    """A finite float in (lo, hi] (``[lo, hi]`` with ``lo_open=False``); None: no bound on that side."""
    low = {} if lo is None else ({"gt": lo} if lo_open else {"ge": lo})
    high = {} if hi is None else {"le": hi}
    return Annotated[float, Field(allow_inf_nan=False, **low, **high)]


__all__ = [
    "MAX_ACCELERATION",
    "MAX_POSITION_M",
    "MAX_RATE_HZ",
    "MAX_SPEED",
    "MAX_TIME_S",
    "Acceleration3",
    "Coordinate",
    "Duration",
    "NonNegativeFloat",
    "Pose",
    "PositiveFloat",
    "Rate",
    "Spec",
    "Vec2",
    "Vec3",
    "Velocity3",
    "bounded",
    "scalar_types",
]
