"""Toy two-robot data for the method tests."""

from __future__ import annotations

import pytest

from dadyn.data.dataset import TransferDataset, build_dataset
from dadyn.data.recording import Recording
from tests.method.toy import toy_robot_recordings


@pytest.fixture(scope="session")
def toy_recordings() -> tuple[list[Recording], list[Recording]]:
    return (
        toy_robot_recordings("ucat", gain=2.0, seed=1),
        toy_robot_recordings("microcat", gain=1.0, seed=2),
    )


@pytest.fixture(scope="session")
def toy_data(toy_recordings) -> TransferDataset:
    src, tgt = toy_recordings
    return build_dataset(src, tgt, source_name="ucat", target_name="microcat")
