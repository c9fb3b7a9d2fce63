"""The optimisation settings of every training loop (a light module: no torch), so that the
experiment config and the CLI's help can be read without importing the loops."""

from __future__ import annotations

from pydantic import BaseModel, Field

from dadyn.plugin import CONFIG_RULES

__all__ = ["TrainConfig"]


class TrainConfig(BaseModel):
    """Optimisation settings (the paper's by default)."""

    model_config = CONFIG_RULES

    epochs: int = Field(default=50, gt=0, description="training epochs of each model")
    batch_size: int = Field(default=256, gt=1)
    lr: float = Field(default=1e-3, gt=0)
    lambda_dyn: float = Field(default=0.5, ge=0, description="weight of L_dyn")
    lambda_align: float = Field(default=0.5, ge=0, description="weight of L_align")
    detach_dyn_target: bool = Field(
        default=True,
        description="stop the gradient through z_{t+1} in L_dyn, so the latent cannot "
        "shrink towards a trivially predictable point",
    )
