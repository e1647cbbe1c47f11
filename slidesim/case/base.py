"""What every case model shares: strict models (unknown keys and non-finite numbers refused),
points and line roles."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict

from slidesim.strict_types import Number

LineRole = Literal["rupture_surface", "buttress", "separation_surface", "wall"]

Point = tuple[Number, Number]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
