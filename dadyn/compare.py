"""Compare aligners and encoders over seeds: a grid of experiments and what it shows.

A :class:`CompareGrid` names the aligners, encoders, number of seeds and ablations on top of
one base experiment config. Every combination is a *cell*: one :func:`run_experiment` and
:func:`write_run` into ``<out>/cells/<aligner>-<encoder>[-<variant>]-seed<k>/``. A cell whose
results are on disk under the same resolved config is skipped; a cell whose manifest holds
another config is rerun, never reused. Cells run in separate processes (spawned, one torch
thread each) when more than one worker is asked for.

From the cells' ``results.csv`` the comparison writes, into ``<out>``:

- ``compare.csv`` / ``compare.md`` / ``compare.json``: mean ± sample std (ddof = 1) over
  seeds of RMSE and MAE per component, for every model row of Table I and every
  aligner × encoder × variant; ``compare.json`` also names the best combination
  (:data:`CRITERION`) and lists the cells and divergences;
- ``compare.png`` / ``compare.svg``: the zero-shot row's RMSE per component, with std bars;
- ``divergence.csv``: each aligner's own divergence between the robots' *test* latents
  (``embeddings.npz``), measured on the ``none`` cell of the same encoder and seed and on the
  aligner's own cell. The measure is the aligner's loss built with the cell's params. For an
  aligner with trainable parameters (DANN, whose loss is its own discriminator's, meaningless
  on another encoder's latents) it is the balanced accuracy of a freshly trained
  logistic-regression domain classifier (standardised latents, 2-fold stratified
  cross-validation): 0.5 when the robots cannot be told apart.
"""

from __future__ import annotations

import io
import json
import math
import multiprocessing
import os
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import torch
from pydantic import ValidationError

from dadyn.atomic import atomic_write_bytes, atomic_write_text
from dadyn.config_file import apply_overrides, validation_message
from dadyn.data.dataset import TransferDataset
from dadyn.evaluate import COMPONENTS, METRIC_COLUMNS
from dadyn.experiment import MODELS, ExperimentConfig, load_dataset, resolve_config, run_experiment
from dadyn.progress import NullReporter, Reporter
from dadyn.registry import PluginConfigError, registry
from dadyn.report.run_folder import RESULT_FILES, write_run
from dadyn.report.tables import HEADERS

ABLATIONS: dict[str, tuple[str, str]] = {
    "dyn": ("no_dyn", "train.lambda_dyn=0"),
    "align": ("no_align", "train.lambda_align=0"),
}
"""``--ablations`` name → (variant name, override), applied to the first aligner × encoder."""

FULL = "full"
"""The variant of the cells that train as configured (no ablation)."""

ZERO_SHOT = "AE source head"
CRITERION = (
    f"lowest mean RMSE vx on the zero-shot row ({ZERO_SHOT}: the probe fitted on source labels "
    "only, scored on the target), over the full (non-ablated) combinations"
)
KEYS = ["aligner", "encoder", "variant"]
MAX_LATENTS = 1000
"""Test latents per robot in a divergence measurement (a seeded subsample when more)."""

CellStatus = Literal["skipped", "ran", "rerun", "failed"]


class CompareError(ValueError):
    """A comparison that cannot be planned (bad grid, overrides or plugin parameters)."""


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
    """

    base: Mapping[str, Any]
    aligners: tuple[str, ...]
    encoders: tuple[str, ...] = ("cnn",)
    seeds: int = 3
    ablations: tuple[str, ...] = ()
    aligner_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    encoder_params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)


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


@dataclass
class CompareResult:
    """What a comparison did and found."""

    out: Path
    cells: list[Cell]
    status: dict[str, CellStatus]
    errors: dict[str, str]
    table: pd.DataFrame
    divergence: pd.DataFrame
    best: dict[str, Any] | None
    files: list[Path]

    def count(self, status: CellStatus) -> int:
        """How many cells ended with ``status``."""
        return sum(1 for s in self.status.values() if s == status)


def _unique(names: Sequence[str], what: str) -> tuple[str, ...]:
    if not names:
        raise CompareError(f"no {what} to compare")
    for name in names:
        if list(names).count(name) > 1:
            raise CompareError(f"{what} name {name!r} twice")
    return tuple(names)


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
    """Every cell of the grid with its resolved config, in table order.

    Raises
    ------
    CompareError
        A bad grid, config or plugin parameter (located as ``aligner.params.sigma``).
    PluginError
        An unknown or broken plugin (the message lists the installed names).
    """
    aligners = _unique(grid.aligners, "aligner")
    encoders = _unique(grid.encoders, "encoder")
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
    for name in aligners:
        registry("aligners").load(name)
    for name in encoders:
        registry("encoders").load(name)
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


def cell_dir(out: Path, cell: Cell) -> Path:
    """Where a cell's run folder lies."""
    return out / "cells" / cell.key


def is_finished(out: Path, cell: Cell) -> bool:
    """Whether the cell's run folder holds every result file, written under its config."""
    folder = cell_dir(out, cell)
    if not all((folder / f).is_file() for f in RESULT_FILES):
        return False
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return isinstance(manifest, dict) and manifest.get("config") == cell.config_json()


_WORKER_DATA: dict[str, TransferDataset] = {}
"""A worker process's datasets, loaded once per data config for all the cells it runs."""


def _data_key(config: ExperimentConfig) -> str:
    dump = config.model_dump(mode="json")
    return json.dumps({k: dump[k] for k in ("source", "target", "window", "scaling")})


def _run_cell(
    config_json: dict[str, Any],
    folder: str,
    cache_dir: str | None,
    datasets: dict[str, TransferDataset] | None = None,
) -> float:
    """Run one cell into ``folder`` (overwriting it); returns its wall time in seconds."""
    config = ExperimentConfig.model_validate(config_json)
    datasets = _WORKER_DATA if datasets is None else datasets
    cache = Path(cache_dir) if cache_dir else None
    key = _data_key(config)
    if key not in datasets:
        datasets[key] = load_dataset(config, cache)
    started = time.perf_counter()
    results = run_experiment(config, data=datasets[key], cache_dir=cache)
    wall = time.perf_counter() - started
    write_run(results, Path(folder), force=True, wall_time=wall)
    return wall


def _load_datasets(cells: Sequence[Cell], cache_dir: Path | None) -> dict[str, TransferDataset]:
    """Each data config's dataset, loaded once before any cell runs: a bad data folder fails
    here, once, and a simulated dataset is cached before worker processes look for it."""
    datasets: dict[str, TransferDataset] = {}
    for cell in cells:
        key = _data_key(cell.config)
        if key not in datasets:
            try:
                datasets[key] = load_dataset(cell.config, cache_dir)
            except Exception as exc:
                raise CompareError(
                    f"cannot load the robots' recordings: {type(exc).__name__}: {exc}"
                ) from exc
    return datasets


def _init_worker(threads: int) -> None:
    torch.set_num_threads(threads)


def _zero_shot_rmse(out: Path, cell: Cell) -> dict[str, float]:
    table = pd.read_csv(cell_dir(out, cell) / "results.csv")
    row = table[table["model"] == ZERO_SHOT]
    return {"AE source head RMSE vx": float(row["rmse_vx"].iloc[0])} if len(row) else {}


def run_compare(
    grid: CompareGrid,
    out: Path,
    *,
    workers: int | None = None,
    cache_dir: Path | None = None,
    reporter: Reporter | None = None,
) -> CompareResult:
    """Run the grid's unfinished cells, then write the table, plot and divergences.

    Parameters
    ----------
    grid
        What to compare; planned (and every cell's config validated) before anything runs.
    out
        The comparison folder; cells go to ``out/cells``.
    workers
        Processes running cells at once (default: one per CPU core, at most one per cell);
        1 runs them in this process.
    cache_dir
        The simulated-data cache.
    reporter
        Receives a ``cells`` stage (one unit per cell run) and a ``divergence`` stage.

    Returns
    -------
    CompareResult
        Per-cell status (skipped, ran, rerun or failed, with the error), the table, the
        divergences, the best combination and the files written.
    """
    reporter = reporter or NullReporter()
    cells = plan(grid)
    if workers is not None and workers < 1:
        raise CompareError(f"workers must be at least 1, got {workers}")
    out.mkdir(parents=True, exist_ok=True)
    status: dict[str, CellStatus] = {}
    todo: list[Cell] = []
    for cell in cells:
        if is_finished(out, cell):
            status[cell.key] = "skipped"
        else:
            todo.append(cell)
            status[cell.key] = "rerun" if (cell_dir(out, cell) / "results.json").exists() else "ran"
    n_workers = min(len(todo), workers or os.cpu_count() or 1)
    errors: dict[str, str] = {}
    cache = str(cache_dir) if cache_dir is not None else None
    datasets = _load_datasets(todo, cache_dir)
    reporter.start("cells", len(todo))

    def done(cell: Cell, exc: BaseException | None) -> None:
        if exc is not None:
            status[cell.key] = "failed"
            errors[cell.key] = f"{type(exc).__name__}: {exc}"
            reporter.advance("cells", {"failed": float(len(errors))})
        else:
            reporter.advance("cells", _zero_shot_rmse(out, cell))

    if n_workers <= 1:
        for cell in todo:
            try:
                _run_cell(cell.config_json(), str(cell_dir(out, cell)), cache, datasets)
            except Exception as exc:
                done(cell, exc)
            else:
                done(cell, None)
    else:
        with ProcessPoolExecutor(
            max_workers=n_workers,
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_init_worker,
            initargs=(1,),
        ) as pool:
            futures: dict[Future[float], Cell] = {
                pool.submit(_run_cell, c.config_json(), str(cell_dir(out, c)), cache): c
                for c in todo
            }
            for future in as_completed(futures):
                done(futures[future], future.exception())
    reporter.end("cells")

    finished = [c for c in cells if status[c.key] != "failed" and is_finished(out, c)]
    table = summary_table(out, finished)
    best = best_combination(table)
    divergence = divergence_table(out, finished, reporter=reporter)
    files = write_outputs(out, cells, status, table, best, divergence)
    return CompareResult(out, cells, status, errors, table, divergence, best, files)


def cell_results(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Every finished cell's Table I (``results.csv``), one row per cell × model."""
    frames = []
    for cell in cells:
        frame = pd.read_csv(cell_dir(out, cell) / "results.csv")
        frame.insert(0, "seed", cell.seed)
        for i, key in enumerate(KEYS):
            frame.insert(i, key, getattr(cell, key))
        frames.append(frame)
    if not frames:
        return pd.DataFrame(columns=[*KEYS, "seed", "model", *METRIC_COLUMNS])
    return pd.concat(frames, ignore_index=True)


def summary_table(out: Path, cells: Sequence[Cell]) -> pd.DataFrame:
    """Mean and sample std (ddof = 1; NaN for one seed) over seeds of every metric, per
    aligner × encoder × variant × model, in grid and Table I order."""
    long = cell_results(out, cells)
    columns = [*KEYS, "model", "n_seeds"] + [
        f"{m}_{s}" for m in METRIC_COLUMNS for s in ("mean", "std")
    ]
    if long.empty:
        return pd.DataFrame(columns=columns)
    long["model"] = pd.Categorical(long["model"], categories=list(MODELS))
    groups = long.groupby([*KEYS, "model"], sort=False, observed=True)
    stats = groups[METRIC_COLUMNS].agg(["mean", "std"])
    stats.columns = [f"{m}_{s}" for m, s in stats.columns]
    stats["n_seeds"] = groups.size()
    table = stats.reset_index()
    order = {k: i for i, k in enumerate(dict.fromkeys(map(tuple, long[KEYS].to_numpy())))}
    table["_combo"] = [order[tuple(r)] for r in table[KEYS].to_numpy()]
    table["_model"] = table["model"].cat.codes
    table = table.sort_values(["_combo", "_model"], kind="stable")
    table["model"] = table["model"].astype(str)
    return table[columns].reset_index(drop=True)


def best_combination(table: pd.DataFrame) -> dict[str, Any] | None:
    """The full combination with the lowest mean zero-shot RMSE vx (:data:`CRITERION`);
    the first in grid order on a tie. None when no full cell finished."""
    rows = table[(table["model"] == ZERO_SHOT) & (table["variant"] == FULL)]
    if rows.empty:
        return None
    row = rows.loc[rows["rmse_vx_mean"].idxmin()]
    std = float(row["rmse_vx_std"])
    return {
        "aligner": str(row["aligner"]),
        "encoder": str(row["encoder"]),
        "rmse_vx_mean": float(row["rmse_vx_mean"]),
        "rmse_vx_std": None if math.isnan(std) else std,
        "n_seeds": int(row["n_seeds"]),
        "criterion": CRITERION,
    }


def best_line(best: dict[str, Any] | None) -> str:
    """One sentence naming the best combination and the criterion."""
    if best is None:
        return "no finished combination to rank"
    spread = "" if best["rmse_vx_std"] is None else f" ± {best['rmse_vx_std']:.4f}"
    return (
        f"best on the zero-shot row ({ZERO_SHOT}, lowest mean RMSE vx over "
        f"{best['n_seeds']} seed(s), ablations excluded): aligner {best['aligner']}, "
        f"encoder {best['encoder']}, RMSE vx {best['rmse_vx_mean']:.4f}{spread} m/s"
    )


def _latents(out: Path, cell: Cell) -> tuple[np.ndarray, np.ndarray]:
    with np.load(cell_dir(out, cell) / "embeddings.npz") as npz:
        zs, zt = npz["latents_source"], npz["latents_target"]
    rng = np.random.default_rng(cell.seed)
    if len(zs) > MAX_LATENTS:
        zs = zs[np.sort(rng.choice(len(zs), MAX_LATENTS, replace=False))]
    if len(zt) > MAX_LATENTS:
        zt = zt[np.sort(rng.choice(len(zt), MAX_LATENTS, replace=False))]
    return zs.astype(np.float64), zt.astype(np.float64)


def aligner_measure(
    cell: Cell, latent_dim: int
) -> tuple[str, Callable[[np.ndarray, np.ndarray], float]]:
    """The cell's aligner's own divergence between two latent sets (:meth:`Aligner.measure`),
    as (its name, a function of two latent arrays)."""
    aligner = registry("aligners").create(
        cell.config.aligner.name, cell.config.aligner.params, latent_dim=latent_dim
    )

    def measure(zs: np.ndarray, zt: np.ndarray) -> float:
        return aligner.measure(zs, zt, seed=cell.seed)

    return aligner.measure_name(), measure


def divergence_table(
    out: Path, cells: Sequence[Cell], *, reporter: Reporter | None = None
) -> pd.DataFrame:
    """For every full cell of an aligner that aligns, its own divergence on the test latents
    of the ``none`` cell (same encoder and seed) and on its own; empty without ``none``."""
    reporter = reporter or NullReporter()
    columns = ["aligner", "encoder", "seed", "measure", "none", "aligned", "reduced"]
    index = {(c.aligner, c.encoder, c.seed): c for c in cells if c.variant == FULL}
    pairs = []
    for c in cells:
        ref = index.get(("none", c.encoder, c.seed))
        aligns = registry("aligners").load(c.aligner).aligns  # type: ignore[attr-defined]
        if c.variant == FULL and ref is not None and c is not ref and aligns:
            pairs.append((c, ref))
    reporter.start("divergence", len(pairs))
    rows = []
    for cell, ref in pairs:
        zs, zt = _latents(out, cell)
        rs, rt = _latents(out, ref)
        measure_name, measure = aligner_measure(cell, zs.shape[1])
        before, after = measure(rs, rt), measure(zs, zt)
        rows.append(
            {
                "aligner": cell.aligner,
                "encoder": cell.encoder,
                "seed": cell.seed,
                "measure": measure_name,
                "none": before,
                "aligned": after,
                "reduced": bool(after < before),
            }
        )
        reporter.advance("divergence", {"none": before, cell.aligner: after})
    reporter.end("divergence")
    return pd.DataFrame(rows, columns=columns)


def _fmt(mean: float, std: float, digits: int = 4) -> str:
    if math.isnan(std):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def markdown_report(
    table: pd.DataFrame, best: dict[str, Any] | None, divergence: pd.DataFrame, n_seeds: int
) -> str:
    """``compare.md``: the table as mean ± std, the best combination, the divergences."""
    head = (
        "| aligner | encoder | variant | model | "
        + " | ".join(HEADERS[c] for c in METRIC_COLUMNS)
        + " |"
    )
    lines = [
        "# Aligner × encoder comparison",
        "",
        f"Mean ± sample std (ddof = 1) over {n_seeds} seed(s) of RMSE and MAE on the target's "
        "test recordings (m/s for vx, vy; rad/s for wz). Variants: full (as configured), "
        "no_dyn (λ_dyn = 0), no_align (λ_align = 0).",
        "",
        best_line(best) + ".",
        "",
        head,
        "|---|---|---|---|" + "---:|" * len(METRIC_COLUMNS),
    ]
    for _, r in table.iterrows():
        cells = [_fmt(r[f"{m}_mean"], r[f"{m}_std"]) for m in METRIC_COLUMNS]
        lines.append(
            f"| {r['aligner']} | {r['encoder']} | {r['variant']} | {r['model']} | "
            + " | ".join(cells)
            + " |"
        )
    lines += ["", "## Divergence between the robots' test latents", ""]
    if divergence.empty:
        lines.append("(needs the `none` aligner in the grid)")
    else:
        lines += [
            "Each aligner's own measure on the `none` cell's latents and on its own "
            "(mean ± std over seeds; lower is more aligned).",
            "",
            "| aligner | encoder | measure | none | aligned | reduced in |",
            "|---|---|---|---:|---:|---:|",
        ]
        for (a, e, m), g in divergence.groupby(["aligner", "encoder", "measure"], sort=False):
            lines.append(
                f"| {a} | {e} | {m} | {_fmt(g['none'].mean(), g['none'].std())} | "
                f"{_fmt(g['aligned'].mean(), g['aligned'].std())} | "
                f"{int(g['reduced'].sum())} of {len(g)} seeds |"
            )
    return "\n".join(lines) + "\n"


def plot(table: pd.DataFrame) -> dict[str, bytes]:
    """The zero-shot row's RMSE of vx, vy and wz per combination, mean with std bars, as
    PNG and SVG bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    rows = table[table["model"] == ZERO_SHOT]
    labels = [
        f"{r['aligner']}/{r['encoder']}" + ("" if r["variant"] == FULL else f"\n{r['variant']}")
        for _, r in rows.iterrows()
    ]
    width = len(COMPONENTS) * max(2.5, 0.5 * len(rows) + 1.0)
    fig = Figure(figsize=(width, 4.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(COMPONENTS), squeeze=False)[0]
    x = np.arange(len(rows))
    for ax, comp, colour in zip(axes, COMPONENTS, ("C0", "C1", "C2"), strict=True):
        mean = rows[f"rmse_{comp}_mean"].to_numpy(dtype=float)
        std = np.nan_to_num(rows[f"rmse_{comp}_std"].to_numpy(dtype=float))
        ax.bar(x, mean, yerr=std, capsize=3, color=colour)
        ax.set_xticks(x, labels, rotation=45, ha="right", fontsize=8)
        unit = "rad/s" if comp == "wz" else "m/s"
        ax.set_title(f"RMSE {comp}")
        ax.set_ylabel(unit)
    fig.suptitle(f"{ZERO_SHOT} (zero-shot on the target), mean ± std over seeds")
    out: dict[str, bytes] = {}
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        fig.savefig(buf, format=fmt, dpi=120)
        out[fmt] = buf.getvalue()
    return out


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, np.generic):
        return _json_safe(value.item())
    return value


def write_outputs(
    out: Path,
    cells: Sequence[Cell],
    status: Mapping[str, CellStatus],
    table: pd.DataFrame,
    best: dict[str, Any] | None,
    divergence: pd.DataFrame,
) -> list[Path]:
    """Write compare.{csv,md,json}, compare.{png,svg} and divergence.csv (replacing them)."""
    n_seeds = len({c.seed for c in cells})
    payload = {
        "criterion": CRITERION,
        "best": best,
        "best_line": best_line(best),
        "std": "sample standard deviation over seeds (ddof = 1); null for one seed",
        "rows": [{k: _json_safe(v) for k, v in r.items()} for r in table.to_dict("records")],
        "cells": [
            {
                "key": c.key,
                "aligner": c.aligner,
                "encoder": c.encoder,
                "variant": c.variant,
                "seed": c.seed,
                "status": status[c.key],
                "folder": str(Path("cells") / c.key),
            }
            for c in cells
        ],
        "divergence": [
            {k: _json_safe(v) for k, v in r.items()} for r in divergence.to_dict("records")
        ],
    }
    written = {
        "compare.csv": table.to_csv(index=False),
        "compare.md": markdown_report(table, best, divergence, n_seeds),
        "compare.json": json.dumps(payload, indent=2) + "\n",
        "divergence.csv": divergence.to_csv(index=False),
    }
    files = []
    for name, text in written.items():
        atomic_write_text(out / name, text, force=True)
        files.append(out / name)
    if not table.empty:
        for fmt, data in plot(table).items():
            atomic_write_bytes(out / f"compare.{fmt}", data, force=True)
            files.append(out / f"compare.{fmt}")
    return files
