"""The memory budget of a simulated dataset: refused before anything is allocated.

A dataset of ``minutes`` of training data also holds the validation and test recordings
(:mod:`dadyn.sim.plan`); all of it is simulated and held in memory as float64 tables. A
size past the budget (:data:`MAX_MINUTES` of training data, or ``$DADYN_MAX_MINUTES``, or
``--max-minutes``) is refused with its size, instead of growing until the kernel kills the
process.
"""

from __future__ import annotations

import math
import os

from dadyn.errors import DadynError
from dadyn.sim.plan import SplitMinutes, resolve_splits

__all__ = [
    "MAX_MINUTES",
    "MAX_MINUTES_ENV",
    "DatasetSizeError",
    "check_dataset_minutes",
    "dataset_bytes",
    "default_max_minutes",
]

MAX_MINUTES = 600.0
"""The default budget: minutes of training data of one simulated dataset (30 times the
default 20 minutes; every documented command stays far below it)."""

MAX_MINUTES_ENV = "DADYN_MAX_MINUTES"
"""Environment variable that replaces :data:`MAX_MINUTES`."""

_COLUMNS = 48
"""An upper bound on the float64 columns a simulated recording holds while it is built."""


class DatasetSizeError(DadynError):
    """A simulated dataset larger than the memory budget, or of a size that is no number."""


def default_max_minutes() -> float:
    """The budget: ``$DADYN_MAX_MINUTES`` when set (a positive number), else
    :data:`MAX_MINUTES`."""
    text = os.environ.get(MAX_MINUTES_ENV)
    if text is None:
        return MAX_MINUTES
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise DatasetSizeError(
            f"${MAX_MINUTES_ENV}={text!r} is not a positive number of minutes; set it to one "
            f"(e.g. {MAX_MINUTES:g}) or unset it"
        )
    return value


def dataset_bytes(minutes: float, sample_rate: float, splits: SplitMinutes | None = None) -> float:
    """About how many bytes a dataset of ``minutes`` of training data (and the validation and
    test recordings of ``splits``) holds in memory."""
    return resolve_splits(splits).total(minutes) * 60.0 * sample_rate * _COLUMNS * 8.0


def _size(n_bytes: float) -> str:
    if not math.isfinite(n_bytes):
        return "more bytes than a float counts"
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6)):
        if n_bytes >= scale:
            return f"{n_bytes / scale:.3g} {unit}"
    return f"{n_bytes / 1e3:.3g} kB"


def check_dataset_minutes(
    minutes: float,
    sample_rate: float,
    *,
    max_minutes: float | None = None,
    flag: str = "--minutes",
    budget_flag: str = "--max-minutes",
    splits: SplitMinutes | None = None,
) -> None:
    """Refuse ``minutes`` of training data that are not a positive number or exceed the
    budget (``max_minutes``, default :func:`default_max_minutes`); validation and test
    recordings (``splits``) longer than the default count against it too.

    Raises
    ------
    DatasetSizeError
        One line naming ``flag``, the planned size and the budget, e.g. ``"--minutes 1e+09:
        a dataset of 1e+09 min at 50 Hz is about 1.15e+03 TB in memory, more than the budget
        of 600 min (--max-minutes); ..."``.
    """
    budget = default_max_minutes() if max_minutes is None else max_minutes
    if not (math.isfinite(budget) and budget > 0):
        raise DatasetSizeError(
            f"{budget_flag} must be a positive number of minutes, got {budget:g}"
        )
    if not math.isfinite(minutes):
        raise DatasetSizeError(f"{flag} must be a finite number of minutes, got {minutes:g}")
    if minutes <= 0:
        raise DatasetSizeError(f"{flag} must be positive, got {minutes:g}")
    chosen = resolve_splits(splits)
    minutes_over = minutes + chosen.total(0) - resolve_splits(None).total(0)
    if minutes_over > budget:
        raise DatasetSizeError(
            f"{flag} {minutes:g}: a dataset of {minutes:g} min of training data at "
            f"{sample_rate:g} Hz is about {_size(dataset_bytes(minutes, sample_rate, chosen))} in "
            f"memory, more than the budget of {budget:g} min ({budget_flag} or "
            f"${MAX_MINUTES_ENV}); give fewer minutes, or raise the budget if the machine has "
            "the memory"
        )
