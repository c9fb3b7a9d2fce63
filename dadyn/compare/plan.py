"""Planning a comparison: the grid, its cells and their resolved configs, before anything runs.

:func:`plan` validates the whole grid (names, seeds, ablations, swept config keys and their
values, the number of cells, plugin parameters, every cell's config) so that a bad comparison
is refused before the first cell trains. A swept key is any key of the experiment config
(``train.lambda_align``, ``aligner.params.sigma``, ``window.length``), set on each cell's config
through the one override path, :func:`dadyn.config_file.apply_overrides`, and validated as the
config is.
"""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from dadyn.config_file import ConfigFileError, apply_overrides, validation_message
from dadyn.errors import DadynError, validation_issues
from dadyn.execution.grid import cell_folder
from dadyn.experiment import ExperimentConfig, resolve_config
from dadyn.names import safe_name
from dadyn.registry import PluginConfigError, registry

ABLATIONS: dict[str, tuple[str, str]] = {
    "dyn": ("no_dyn", "train.lambda_dyn=0"),
    "align": ("no_align", "train.lambda_align=0"),
}
"""``--ablations`` name → (variant name, override), applied to the first aligner × encoder."""

FULL = "full"
"""The variant of the cells that train as configured (no ablation, no swept key)."""

MAX_CELLS = 500
"""The most cells a grid may plan unless ``max_cells`` says otherwise."""

PER_CELL_KEYS = ("aligner", "aligner.name", "encoder", "encoder.name", "seed")
"""Config keys a grid cannot sweep: each cell sets them (``aligners``, ``encoders``,
``seeds``); their parameters (``aligner.params.sigma``) can be swept."""

GridAxes = tuple[tuple[str, tuple[Any, ...]], ...]
"""Swept keys in order, each with its values (a value's text is parsed as an override's)."""


class CompareError(DadynError):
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
    grid
        Swept config keys, each with its values: every aligner × encoder × seed runs at every
        point of their product (and each ablation at every point).
    max_cells
        The most cells the grid may have.
    """

    base: Mapping[str, Any]
    aligners: tuple[str, ...]
    encoders: tuple[str, ...] = ("cnn",)
    seeds: int = 3
    ablations: tuple[str, ...] = ()
    aligner_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    encoder_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    reference: str | None = None
    grid: GridAxes = ()
    max_cells: int = MAX_CELLS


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


KEYS_OF_CELL = ("aligner", "encoder", "variant", "seed")
"""What names a cell in the tables: its combination and seed."""

_UNSAFE = re.compile(r"[^A-Za-z0-9._=,+-]")


@dataclass(frozen=True)
class Cell:
    """One experiment of the grid, with its resolved config.

    ``point`` holds the swept keys' values of the cell as (key, value text) pairs, in the
    grid's order; ``variant`` names the ablation and the point (:func:`variant_name`).
    """

    aligner: str
    encoder: str
    variant: str
    seed: int
    config: ExperimentConfig
    point: tuple[tuple[str, str], ...] = ()

    @property
    def key(self) -> str:
        """The cell's folder name under ``<out>/cells`` (characters other than letters,
        digits and ``._=,+-`` of a swept value become ``_``; a name that could still leave
        the folder, :func:`dadyn.names.safe_name`, is refused)."""
        mid = "" if self.variant == FULL else f"-{_UNSAFE.sub('_', self.variant)}"
        key = f"{self.aligner}-{self.encoder}{mid}-seed{self.seed}"
        return safe_name("compare cell name", key, "the grid's aligners, encoders and values")

    @property
    def ablated(self) -> bool:
        """Whether the cell is an ablation's."""
        return is_ablation(self.variant)

    def config_json(self) -> dict[str, Any]:
        """The resolved config as its manifest holds it (JSON types)."""
        return json.loads(json.dumps(self.config.model_dump(mode="json")))


def variant_name(ablation: str | None, point: Sequence[tuple[str, str]]) -> str:
    """A cell's variant: the ablation's variant name and each swept ``key=value``, joined by
    commas (``no_dyn,train.lambda_align=0.5``); :data:`FULL` for neither."""
    parts = ([] if ablation is None else [ablation]) + [f"{k}={v}" for k, v in point]
    return ",".join(parts) or FULL


def is_ablation(variant: str) -> bool:
    """Whether ``variant`` (:func:`variant_name`) is an ablation's: its first part is no
    ``key=value`` and not :data:`FULL`."""
    first = variant.split(",")[0]
    return "=" not in first and first != FULL


def cell_dir(out: Path, cell: Cell) -> Path:
    """Where a cell's run folder lies in the comparison folder ``out``
    (:func:`dadyn.execution.grid.cell_folder`)."""
    return cell_folder(out, cell.key).path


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


def value_text(value: Any) -> str:
    """A swept value as override text: a string as it is, anything else as JSON (which the
    override parser reads back)."""
    return value if isinstance(value, str) else json.dumps(value)


def _one_line(exc: ValidationError, key: str | None = None) -> str:
    """The config's issues in one line; with ``key``, only those at, above or below it."""
    issues = validation_issues(exc, "invalid experiment config", ExperimentConfig)
    if key is not None:
        issues = [
            i
            for i in issues
            if i.where == key or key.startswith(f"{i.where}.") or i.where.startswith(f"{key}.")
        ]
    return "; ".join(f"{i.where}: {i.message}" for i in issues)


def _check_axis(base: Mapping[str, Any], key: str, values: Sequence[Any]) -> tuple[str, ...]:
    """The axis's value texts, each validated on the base config alone (problems of the base
    itself are left to the cells' configs)."""
    if not key or any(not part for part in key.split(".")):
        raise CompareError(f"grid key {key!r} is not a dotted config key (train.lambda_align)")
    if key in PER_CELL_KEYS:
        flag = "--seeds" if key == "seed" else f"--{key.split('.')[0]}s"
        raise CompareError(f"grid key {key!r}: compare sets it per cell; use {flag}")
    texts = tuple(value_text(v).strip() for v in values)
    if not texts:
        raise CompareError(f"grid key {key!r} has no value (a grid of no cells): give {key}=V1,...")
    if not all(texts):
        raise CompareError(f"grid key {key!r} has an empty value in {', '.join(texts)!r}")
    parsed = []
    plain = json.loads(json.dumps(dict(base), default=str))
    for text in texts:
        try:
            ExperimentConfig.model_validate(apply_overrides(plain, [f"{key}={text}"]))
        except ConfigFileError as exc:
            raise CompareError(f"grid {key}={text}: {exc}") from exc
        except ValidationError as exc:
            if problems := _one_line(exc, key):
                raise CompareError(f"grid {key}={text}: {problems}") from exc
        value = apply_overrides({}, [f"v={text}"])["v"]
        if value in parsed:
            raise CompareError(f"grid key {key!r} has the value {text!r} twice")
        parsed.append(value)
    return texts


def grid_points(grid: CompareGrid) -> list[tuple[tuple[str, str], ...]]:
    """Every point of the swept keys' product, as (key, value text) pairs in grid order (one
    empty point without a grid), each value validated on the base config.

    Raises
    ------
    CompareError
        A key given twice or set per cell, an empty or repeated value, or a value the config
        refuses (an unknown key, a wrong type), in one line.
    """
    keys = [key for key, _ in grid.grid]
    for key in keys:
        if keys.count(key) > 1:
            raise CompareError(f"grid key {key!r} is given twice")
    axes = [[(key, t) for t in _check_axis(grid.base, key, values)] for key, values in grid.grid]
    return [tuple(p) for p in itertools.product(*axes)]


def _check_size(grid: CompareGrid, n_combos: int, n_points: int) -> None:
    if isinstance(grid.max_cells, bool) or not isinstance(grid.max_cells, int):
        raise CompareError(f"max_cells must be a whole number, got {grid.max_cells!r}")
    if grid.max_cells < 1:
        raise CompareError(f"--max-cells must be at least 1, got {grid.max_cells}")
    n = (n_combos + len(grid.ablations)) * n_points * grid.seeds
    if n == 0:
        raise CompareError("the grid has no cell to run")
    if n > grid.max_cells:
        raise CompareError(
            f"the grid has {n} cells, more than --max-cells {grid.max_cells}; sweep fewer "
            "values or raise --max-cells"
        )
    swept = {key for key, _ in grid.grid}
    for name in grid.ablations:
        key = ABLATIONS[name][1].partition("=")[0]
        if key in swept:
            raise CompareError(f"ablation {name!r} sets {key}, which the grid sweeps; drop one")


def _renamed(data: dict[str, Any], key: str, text: str) -> None:
    """A swept component name (``scaler.name``) starts from that plugin's own parameters."""
    parts = key.split(".")
    comp = data.get(parts[0])
    if (
        len(parts) == 2
        and parts[1] == "name"
        and isinstance(comp, dict)
        and "params" in comp
        and apply_overrides({}, [f"v={text}"])["v"] != comp.get("name")
    ):
        comp["params"] = {}


def _component(
    base: Mapping[str, Any], key: str, name: str, params: Mapping[str, Mapping[str, Any]]
) -> dict[str, Any]:
    """A cell's ``aligner`` or ``encoder``: plugin ``name`` with the base config's parameters
    when the base names the same plugin (a preset's or a config file's), then the grid's
    ``aligners.<name>.<param>`` / ``encoders.<name>.<param>`` on top; another plugin starts
    from its own defaults."""
    comp = base.get(key)
    same = isinstance(comp, Mapping) and comp.get("name") == name
    start = dict(comp.get("params") or {}) if same else {}
    return {"name": name, "params": {**start, **params.get(name, {})}}


def _cell_config(
    grid: CompareGrid,
    aligner: str,
    encoder: str,
    seed: int,
    overrides: Sequence[str],
    point: Sequence[tuple[str, str]] = (),
) -> ExperimentConfig:
    data = json.loads(json.dumps(dict(grid.base), default=str))
    data["aligner"] = _component(data, "aligner", aligner, grid.aligner_params)
    data["encoder"] = _component(data, "encoder", encoder, grid.encoder_params)
    data["seed"] = seed
    for key, text in point:
        _renamed(data, key, text)
    data = apply_overrides(data, [f"{k}={t}" for k, t in point] + list(overrides))
    where = "" if not point else f"grid point {variant_name(None, point)}: "
    try:
        config = ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        if point:
            raise CompareError(where + _one_line(exc)) from exc
        raise CompareError(validation_message(exc, "invalid experiment config")) from exc
    try:
        return resolve_config(config)
    except PluginConfigError as exc:
        message = f"aligner {aligner!r} with encoder {encoder!r}: {exc}"
        if point:
            message = where + " ".join(line.strip() for line in message.splitlines())
        raise CompareError(message) from exc


def plan(grid: CompareGrid) -> list[Cell]:
    """Every cell of the grid with its resolved config, in table order: each aligner ×
    encoder × grid point × seed as configured, then each ablation of the first aligner ×
    encoder at each grid point.

    Raises
    ------
    CompareError
        A bad grid (no cell or more than ``max_cells``), config, swept value or plugin
        parameter (located as ``aligner.params.sigma``).
    PluginError
        An unknown or broken plugin (the message lists the installed names).
    """
    aligners = _unique(grid.aligners, "aligner")
    encoders = _unique(grid.encoders, "encoder")
    _check_grid(grid, aligners, encoders)
    points = grid_points(grid)
    _check_size(grid, len(aligners) * len(encoders), len(points))
    cells: list[Cell] = []
    for a, e, point in itertools.product(aligners, encoders, points):
        variant = variant_name(None, point)
        for seed in range(grid.seeds):
            cfg = _cell_config(grid, a, e, seed, [], point)
            cells.append(Cell(a, e, variant, seed, cfg, point))
    for name, point in itertools.product(grid.ablations, points):
        ablation, override = ABLATIONS[name]
        a, e = aligners[0], encoders[0]
        for seed in range(grid.seeds):
            cfg = _cell_config(grid, a, e, seed, [override], point)
            cells.append(Cell(a, e, variant_name(ablation, point), seed, cfg, point))
    keys = [c.key for c in cells]
    for key in keys:
        if keys.count(key) > 1:
            raise CompareError(f"two cells share the folder name {key!r}; rename a plugin")
    return cells
