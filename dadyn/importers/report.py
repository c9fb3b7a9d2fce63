"""The import report: what came in, what went out, and every sample dropped or filled.

Written as ``<recording>.import.json`` beside the recording; ``dadyn import`` prints it as a
table. Per column, ``exact + interpolated + filled + nan_out = rows_out``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field

__all__ = ["ColumnKind", "ColumnReport", "ImportReport", "report_path"]

ColumnKind = Literal["linear", "hold", "frames", "labels", "derived", "constant"]


class ColumnReport(BaseModel):
    """How one canonical column was made."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    column: str = Field(description="canonical column")
    source: str = Field(description="where it comes from, in words")
    kind: ColumnKind = Field(description="how it was resampled")
    rate_in: float | None = Field(description="median source sample rate [Hz]")
    samples_in: int = Field(description="source rows or messages")
    missing_in: int = Field(description="source samples without a value (NaN or ±inf)")
    dropped: int = Field(
        description="source samples that reach no output row (duplicates, outside the span, "
        "a second frame on one row, incomplete frames)"
    )
    exact: int = Field(description="output rows at a source sample (or a placed frame)")
    interpolated: int = Field(description="output rows interpolated, held or derived")
    filled: int = Field(description="output rows bridging missing source samples")
    nan_out: int = Field(description="output rows left NaN")


class ImportReport(BaseModel):
    """The report of one import."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: str
    source_format: str = Field(
        description="what the format's reader found: csv, parquet, rosbag1, rosbag2, mcap, or "
        "a format plugin's own name for it"
    )
    source_sha256: str
    mapping: str
    recording: str = Field(description="the recording table written")
    recording_id: str
    robot: str
    split: str | None
    sample_rate: float
    rows_in: int = Field(description="source rows (CSV/Parquet) or messages on mapped topics")
    rows_out: int
    duration_in: float = Field(description="[s] first to last source time stamp")
    duration_out: float = Field(description="[s] first to last output row")
    dropped_rows: dict[str, int] = Field(
        default_factory=dict, description="whole source rows dropped, by reason"
    )
    columns: list[ColumnReport]
    warnings: list[str] = Field(default_factory=list)


def report_path(recording: Path | str) -> Path:
    """``<dir>/<stem>.import.json`` beside a recording table."""
    recording = Path(recording)
    return recording.with_name(f"{recording.stem}.import.json")
