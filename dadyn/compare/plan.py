"""Planning a comparison: the grid, its cells and their resolved configs, before anything runs.

:func:`plan` validates the whole grid (names, seeds, ablations, plugin parameters, every
cell's config) so that a bad comparison is refused before the first cell trains.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from dadyn.config_file import apply_overrides, validation_message
from dadyn.experiment import ExperimentConfig, resolve_config
from dadyn.registry import PluginConfigError, registry

ABLATIONS: dict[str, tuple[str, str]] = {
    "dyn": ("no_dyn", "train.lambda_dyn=0"),
    "align": ("no_align", "train.lambda_align=0"),
}
"""``--ablations`` name → (variant name, override), applied to the first aligner × encoder."""

FULL = "full"
"""The variant of the cells that train as configured (no ablation)."""


class CompareError(ValueError):
    """A comparison that cannot be planned or run (bad grid, overrides, plugin parameters,
    worker count or data)."""


@dataclass(frozen=True)
class CompareGrid:
    """What to compare.

    Attributes
    ----------
    base
        The experiment config as a mapping (a config file and overrides already applied);
        its ``aligner``, ``encoder`` and ``seed`` are set per cell.
    aligners, encoders
        Plugin names, in the order of the table.
    seeds
        Number of seeds per combination: seeds 0, 1, …, ``seeds`` − 1.
    ablations
        Names of :data:`ABLATIONS` to add for the first aligner × encoder.
    aligner_params, encoder_params
        Parameters per plugin name (e.g. ``{"mmd": {"sigma": 0.5}}``).
    reference
        The aligner every other one is compared against, paired over seeds and test
        recordings; None: ``none`` when it is compared, else no paired statistics.
    """

    base: Mapping[str, Any]
    aligners: tuple[str, ...]
    encoders: tuple[str, ...] = ("cnn",)
    seeds: int = 3
    ablations: tuple[str, ...] = ()
    aligner_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    encoder_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    reference: str | None = None


DEFAULT_REFERENCE = "none"
"""The reference aligner when none is named: no alignment at all."""


def reference_aligner(reference: str | None, aligners: Sequence[str]) -> str | None:
    """The aligner the paired statistics compare against: ``reference`` when it is compared,
    :data:`DEFAULT_REFERENCE` for None when that is compared, else None.

    Raises
    ------
    CompareError
        ``reference`` names an aligner that is not compared.
    """
    names = list(dict.fromkeys(aligners))
    if reference is None:
        return DEFAULT_REFERENCE if DEFAULT_REFERENCE in names else None
    if reference not in names:
        raise CompareError(
            f"reference aligner {reference!r} is not compared (aligners: {', '.join(names)})"
        )
    return reference


@dataclass(frozen=True)
class Cell:
    """One experiment of the grid, with its resolved config."""

    aligner: str
    encoder: str
    variant: str
    seed: int
    config: ExperimentConfig

    @property
    def key(self) -> str:
        """The cell's folder name under ``<out>/cells``."""
        mid = "" if self.variant == FULL else f"-{self.variant}"
        return f"{self.aligner}-{self.encoder}{mid}-seed{self.seed}"

    def config_json(self) -> dict[str, Any]:
        """The resolved config as its manifest holds it (JSON types)."""
        return json.loads(json.dumps(self.config.model_dump(mode="json")))


def cell_dir(out: Path, cell: Cell) -> Path:
    """Where a cell's run folder lies in the comparison folder ``out``."""
    return out / "cells" / cell.key


def _unique(names: Sequence[str], what: str) -> tuple[str, ...]:
    if not names:
        raise CompareError(f"no {what} to compare")
    for name in names:
        if list(names).count(name) > 1:
            raise CompareError(f"{what} name {name!r} twice")
    return tuple(names)


def _check_grid(grid: CompareGrid, aligners: tuple[str, ...], encoders: tuple[str, ...]) -> None:
    """Refuse bad seeds, ablations, a reference or parameters for an uncompared plugin; load
    each plugin."""
    if isinstance(grid.seeds, bool) or not isinstance(grid.seeds, int) or grid.seeds < 1:
        raise CompareError(f"seeds must be a positive number of seeds, got {grid.seeds!r}")
    for name in grid.ablations:
        if name not in ABLATIONS:
            raise CompareError(
                f"unknown ablation {name!r}; choose from: {', '.join(sorted(ABLATIONS))}"
            )
    if len(set(grid.ablations)) < len(grid.ablations):
        raise CompareError(f"an ablation is named twice: {', '.join(grid.ablations)}")
    for kind, names, params in (
        ("aligner", aligners, grid.aligner_params),
        ("encoder", encoders, grid.encoder_params),
    ):
        for name in params:
            if name not in names:
                raise CompareError(
                    f"parameters given for {kind} {name!r}, which is not compared "
                    f"({kind}s: {', '.join(names)})"
                )
    reference_aligner(grid.reference, aligners)
    for name in aligners:
        registry("aligners").load(name)
    for name in encoders:
        registry("encoders").load(name)


def _cell_config(
    grid: CompareGrid, aligner: str, encoder: str, seed: int, overrides: Sequence[str]
) -> ExperimentConfig:
    data = json.loads(json.dumps(dict(grid.base), default=str))
    data["aligner"] = {"name": aligner, "params": dict(grid.aligner_params.get(aligner, {}))}
    data["encoder"] = {"name": encoder, "params": dict(grid.encoder_params.get(encoder, {}))}
    data["seed"] = seed
    data = apply_overrides(data, list(overrides))
    try:
        config = ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        raise CompareError(validation_message(exc, "invalid experiment config")) from exc
    try:
        return resolve_config(config)
    except PluginConfigError as exc:
        raise CompareError(f"aligner {aligner!r} with encoder {encoder!r}: {exc}") from exc


def plan(grid: CompareGrid) -> list[Cell]:
    """Every cell of the grid with its resolved config, in table order: each aligner ×
    encoder × seed as configured, then each ablation of the first aligner × encoder.

    Raises
    ------
    CompareError
        A bad grid, config or plugin parameter (located as ``aligner.params.sigma``).
    PluginError
        An unknown or broken plugin (the message lists the installed names).
    """
    aligners = _unique(grid.aligners, "aligner")
    encoders = _unique(grid.encoders, "encoder")
    _check_grid(grid, aligners, encoders)
    cells: list[Cell] = []
    for a in aligners:
        for e in encoders:
            for seed in range(grid.seeds):
                cells.append(Cell(a, e, FULL, seed, _cell_config(grid, a, e, seed, [])))
    for name in grid.ablations:
        variant, override = ABLATIONS[name]
        a, e = aligners[0], encoders[0]
        for seed in range(grid.seeds):
            cfg = _cell_config(grid, a, e, seed, [override])
            cells.append(Cell(a, e, variant, seed, cfg))
    keys = [c.key for c in cells]
    for key in keys:
        if keys.count(key) > 1:
            raise CompareError(f"two cells share the folder name {key!r}; rename a plugin")
    return cells
