"""How windows are cut (a light module: no torch), so that the experiment config can be read
without the window sets."""

from __future__ import annotations

from pydantic import BaseModel, Field

from dadyn.plugin import CONFIG_RULES

__all__ = ["WindowConfig"]


class WindowConfig(BaseModel):
    """How windows are cut (in samples)."""

    model_config = CONFIG_RULES

    length: int = Field(default=50, gt=1, description="samples per window T")
    stride: int = Field(default=5, gt=0, description="samples between window starts")
    horizon: int = Field(
        default=10, gt=0, description="samples from x_t to the next window x_{t+1}"
    )
