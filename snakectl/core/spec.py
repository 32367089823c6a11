"""The base of every settings model: strict, frozen, finite.

Components receive their validated spec itself (no parallel dataclass validates it again);
defaults and documentation live on the fields, and ``scenarios/README.md``'s key table is
generated from them (``python -m snakectl.io.schema_doc``).
"""

from __future__ import annotations

import typing
from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field, ValidationInfo, field_validator


def _scalar_types(ann) -> set:
    """The plain types an annotation admits (through Annotated, unions and Optional)."""
    if isinstance(ann, type):
        return {ann}
    out = set()
    for a in typing.get_args(ann):
        out |= _scalar_types(a)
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
            admits = _scalar_types(cls.model_fields[info.field_name].annotation)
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

__all__ = ["NonNegativeFloat", "PositiveFloat", "Spec", "Vec2", "Vec3"]
