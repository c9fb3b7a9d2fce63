"""Toy two-robot data for the method tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from dadyn.data.dataset import TransferDataset, build_dataset
from dadyn.data.io import write_recording
from dadyn.data.recording import Recording
from dadyn.registry import registry
from dadyn.robot import RobotDescriptor
from tests.method.toy import toy_robot_recordings


@pytest.fixture(scope="session")
def toy_recordings() -> tuple[list[Recording], list[Recording]]:
    return (
        toy_robot_recordings("ucat", gain=2.0, seed=1),
        toy_robot_recordings("microcat", gain=1.0, seed=2),
    )


@pytest.fixture(scope="session")
def toy_descriptors() -> tuple[RobotDescriptor, RobotDescriptor]:
    """The built-in U-CAT's and Micro-CAT's descriptors, which the toy robots borrow."""
    return tuple(registry("robots").create(n).descriptor() for n in ("ucat", "microcat"))


@pytest.fixture(scope="session")
def toy_data(toy_recordings) -> TransferDataset:
    src, tgt = toy_recordings
    return build_dataset(src, tgt, source_name="ucat", target_name="microcat")


@pytest.fixture(scope="session")
def data_dirs(tmp_path_factory, toy_recordings) -> tuple[Path, Path]:
    """The toy robots as data folders (one Parquet file per recording)."""
    root = tmp_path_factory.mktemp("robots")
    dirs = []
    for name, recs in zip(("ucat", "microcat"), toy_recordings, strict=True):
        folder = root / name
        folder.mkdir()
        for r in recs:
            write_recording(r, folder / f"{r.recording_id}.parquet")
        dirs.append(folder)
    return dirs[0], dirs[1]


@pytest.fixture(scope="session")
def similarity_data(toy_recordings, toy_descriptors) -> TransferDataset:
    """The toy robots under the ``similarity`` scaler (label scales other than 1)."""
    src, tgt = toy_recordings
    return build_dataset(
        src,
        tgt,
        scaler=registry("scalers").create("similarity"),
        source_name="ucat",
        target_name="microcat",
        descriptors=toy_descriptors,
    )
