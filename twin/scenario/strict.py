"""The base of every scenario model (unknown keys, NaN and ±inf are bad input; a loaded scenario is frozen;
each field's docstring is its description in ``twin schema``) and the field types the models share."""

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, use_attribute_docstrings=True)


MAX_TIME_S = 3600.0
"""The longest run [s]: no time or period in a scenario may exceed it (an hour of simulated lab time)."""
Time = Annotated[float, Field(ge=0, le=MAX_TIME_S)]
"""A time in a run [s]."""
Vec2 = tuple[float, float]
