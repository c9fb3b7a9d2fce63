"""Benchmark fixtures: the toy two-robot dataset of the method tests, at a larger size."""

from __future__ import annotations

import pytest

from dadyn.data.dataset import TransferDataset, build_dataset
from tests.method.toy import toy_recording


@pytest.fixture(scope="session")
def bench_data() -> TransferDataset:
    def recs(robot: str, gain: float, seed: int):
        splits = ["train"] * 4 + ["val", "test"]
        return [
            toy_recording(robot, f"{s}-{k:03d}", s, n=6000, gain=gain, seed=seed * 10 + k)
            for k, s in enumerate(splits)
        ]

    return build_dataset(recs("ucat", 2.0, 1), recs("microcat", 1.0, 2))
