"""A simulated dataset's plan: which recordings, how long, with which seeds.

A dataset of ``minutes`` of training data holds training recordings of about
:data:`TRAIN_CHUNK_MINUTES` each (``train-000``, ...), one validation recording (``val-000``)
and :data:`N_TEST` held-out test recordings (``test-000``, ...), each a different seeded mixed
program; :class:`SplitMinutes` says how long the validation and test recordings are.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import TYPE_CHECKING

from dadyn.errors import DadynError

if TYPE_CHECKING:
    from dadyn.data.recording import Split

TRAIN_CHUNK_MINUTES = 5.0
VAL_MINUTES = 3.0
TEST_MINUTES = 4.0
N_TEST = 3

_SPLIT_CODE = {"train": 0, "val": 1, "test": 2}


@dataclass(frozen=True)
class SplitMinutes:
    """Minutes of the validation recording and of each test recording of a dataset."""

    val: float = VAL_MINUTES
    test: float = TEST_MINUTES

    def total(self, train: float) -> float:
        """Minutes simulated for ``train`` minutes of training data."""
        return train + self.val + N_TEST * self.test

    def describe(self, train: float) -> str:
        """``"35 min (20 training, 3 validation, 3 × 4 test)"``."""
        return (
            f"{self.total(train):g} min ({train:g} training, {self.val:g} validation, "
            f"{N_TEST} × {self.test:g} test)"
        )


DEFAULT_SPLITS = SplitMinutes()
"""3 minutes of validation, 3 × 4 minutes of test data."""


def split_minutes(val: float | None, test: float | None) -> SplitMinutes | None:
    """The splits with ``val`` and ``test`` minutes where given, the defaults' elsewhere;
    None when neither is given (the defaults, looked up where they are used)."""
    if val is None and test is None:
        return None
    default = resolve_splits(None)
    return SplitMinutes(
        val=default.val if val is None else val, test=default.test if test is None else test
    )


def resolve_splits(splits: SplitMinutes | None) -> SplitMinutes:
    """``splits``, or :data:`DEFAULT_SPLITS` (looked up at the call) for None."""
    return DEFAULT_SPLITS if splits is None else splits


@dataclass(frozen=True)
class PlannedRecording:
    """One recording of a dataset plan."""

    recording_id: str
    split: Split
    minutes: float
    scenario: str
    program_seed: int
    seed: int


def _robot_code(robot: str) -> int:
    return int.from_bytes(hashlib.sha256(robot.encode()).digest()[:4], "little")


def dataset_plan(
    minutes: float, seed: int, *, robot: str, splits: SplitMinutes | None = None
) -> list[PlannedRecording]:
    """The recordings of ``robot``'s dataset with ``minutes`` of training data and
    ``splits`` (default :data:`DEFAULT_SPLITS`) of validation and test data.

    Seeds come from ``SeedSequence([seed, robot, split, index])``: two robots get independent
    programs (as two real robots swim different trajectories), and adding training minutes
    leaves the validation and test recordings unchanged.
    """
    splits = resolve_splits(splits)
    sizes = (("minutes", minutes), ("val_minutes", splits.val), ("test_minutes", splits.test))
    for what, value in sizes:
        if not value > 0:
            raise DadynError(f"{what} must be positive, got {value}")
    n_train = max(1, round(minutes / TRAIN_CHUNK_MINUTES))
    parts: list[tuple[Split, int, float]] = [
        ("train", i, minutes / n_train) for i in range(n_train)
    ]
    parts += [("val", 0, splits.val)]
    parts += [("test", i, splits.test) for i in range(N_TEST)]
    import numpy as np

    plan = []
    for split, i, length in parts:
        program_seed, sensor_seed = np.random.SeedSequence(
            [seed, _robot_code(robot), _SPLIT_CODE[split], i]
        ).generate_state(2)
        plan.append(
            PlannedRecording(
                recording_id=f"{split}-{i:03d}",
                split=split,
                minutes=length,
                scenario="mixed",
                program_seed=int(program_seed),
                seed=int(sensor_seed),
            )
        )
    return plan
