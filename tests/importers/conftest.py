"""Fixtures: a lab log as CSV and Parquet with its mapping, in a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.importers.factory import LAB_MAPPING, lab_log


@pytest.fixture
def lab(tmp_path: Path) -> Path:
    """A folder with ``lab.csv``, ``lab.parquet`` (2000 rows at 100 Hz) and ``map.toml``."""
    frame = lab_log()
    frame.to_csv(tmp_path / "lab.csv", index=False)
    frame.to_parquet(tmp_path / "lab.parquet", index=False)
    (tmp_path / "map.toml").write_text(LAB_MAPPING)
    return tmp_path
