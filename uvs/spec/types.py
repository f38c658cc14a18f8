"""The spec's shared field types: strict frozen models and bounded lengths and angles."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

# World lengths (positions, vertices, directions) and angles: bounded so that no product of
# them overflows; a scene a thousand times larger than the paper's fits easily.
Length = Annotated[float, Field(ge=-1e4, le=1e4)]
Angle = Annotated[float, Field(ge=-360, le=360)]
Vec3 = tuple[Length, Length, Length]
Rot3 = tuple[Angle, Angle, Angle]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
