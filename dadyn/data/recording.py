"""A recording: one continuous run of one robot, as a canonical table plus its sidecar."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import pandas as pd
from pydantic import BaseModel, ConfigDict, Field

Split = Literal["train", "val", "test"]


class RecordingMeta(BaseModel):
    """The JSON sidecar ``<recording>.json`` of a canonical recording."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    robot: str = Field(min_length=1, description="robot plugin name or data-folder robot name")
    recording_id: str = Field(min_length=1)
    sample_rate: float = Field(
        gt=0, allow_inf_nan=False, strict=True, description="[Hz]; a JSON number"
    )
    split: Split | None = Field(default=None, description="split hint, or none")
    provenance: dict[str, Any] = Field(
        default_factory=dict,
        description="simulator seed and version, or source file and hash",
    )


@dataclass(frozen=True)
class Recording:
    """A canonical table (one row per sample) and its metadata."""

    meta: RecordingMeta
    table: pd.DataFrame

    @property
    def recording_id(self) -> str:
        return self.meta.recording_id

    @property
    def duration(self) -> float:
        """Seconds from the first sample to the last."""
        t = self.table["time"]
        return float(t.iloc[-1] - t.iloc[0]) if len(t) else 0.0
