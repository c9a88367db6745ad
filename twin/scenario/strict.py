"""The base of every scenario model: unknown keys, NaN and ±inf are bad input; a loaded scenario is frozen."""

from pydantic import BaseModel, ConfigDict


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
