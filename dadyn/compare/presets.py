"""Named comparisons (``dadyn compare --preset NAME``): the aligners, encoders, swept keys and
ablations of the studies the docs report, so that none is a list written into a command.

A flag given with a preset replaces that part of it (``--aligners``, ``--encoders``,
``--ablations``); ``--grid KEY=...`` replaces the preset's values of KEY or adds the key.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from dadyn.compare.plan import CompareError, GridAxes

BUILT_IN_ALIGNERS = ("mmd", "kl", "dann", "coral", "none")


@dataclass(frozen=True)
class Preset:
    """A named comparison: what it is for, and its axes."""

    description: str
    aligners: tuple[str, ...]
    encoders: tuple[str, ...] = ("cnn",)
    grid: GridAxes = ()
    ablations: tuple[str, ...] = ()


PRESETS: dict[str, Preset] = {
    "aligners": Preset("every built-in aligner, paired against none", BUILT_IN_ALIGNERS),
    "ablations": Preset(
        "the paper's ablations: MMD as configured, without the dynamics loss (λ_dyn = 0) and "
        "without the alignment loss (λ_align = 0), with none as the paired reference",
        ("mmd", "none"),
        ablations=("dyn", "align"),
    ),
    "lambda-sweep": Preset(
        "every built-in aligner over the alignment weight λ_align ∈ {0, 0.1, 0.5, 2}: the "
        "grid of the selection scores' ρ in docs/method.md",
        BUILT_IN_ALIGNERS,
        grid=(("train.lambda_align", ("0", "0.1", "0.5", "2")),),
    ),
}
"""The presets by name."""

DEFAULT_PRESET = "aligners"
"""The comparison run when no preset and no aligners are named."""


@dataclass(frozen=True)
class Axes:
    """A comparison's aligners, encoders, swept keys and ablations."""

    aligners: tuple[str, ...]
    encoders: tuple[str, ...]
    grid: GridAxes
    ablations: tuple[str, ...]


def preset(name: str) -> Preset:
    """The preset ``name``.

    Raises
    ------
    CompareError
        An unknown name, with the known ones.
    """
    if name not in PRESETS:
        raise CompareError(f"unknown preset {name!r}; choose from: {', '.join(sorted(PRESETS))}")
    return PRESETS[name]


def resolve_axes(
    name: str | None,
    *,
    aligners: Sequence[str] | None = None,
    encoders: Sequence[str] | None = None,
    grid: Sequence[tuple[str, Sequence[Any]]] = (),
    ablations: Sequence[str] | None = None,
) -> Axes:
    """The preset ``name`` (None: :data:`DEFAULT_PRESET`) with the given parts laid over it:
    each of ``aligners``, ``encoders`` and ``ablations`` that is not None replaces the
    preset's; each key of ``grid`` replaces the preset's values of that key, or is added
    after its keys."""
    base = preset(name or DEFAULT_PRESET)
    given = [(key, tuple(values)) for key, values in grid]
    keys = [key for key, _ in given]
    for key in keys:
        if keys.count(key) > 1:
            raise CompareError(f"grid key {key!r} is given twice")
    merged = {**dict(base.grid), **dict(given)}
    return Axes(
        aligners=base.aligners if aligners is None else tuple(aligners),
        encoders=base.encoders if encoders is None else tuple(encoders),
        grid=tuple(merged.items()),
        ablations=base.ablations if ablations is None else tuple(ablations),
    )
