"""A run folder's row, rebuilt as one :class:`~dadyn.export.graph.RawWindowModel`.

The row's spec gives its graph form (:meth:`~dadyn.experiment.RowSpec.graph`); this module
reads the run, checks its scalings, and puts the raw features in front of it.

A run folder keeps the trained networks (``weights.pt``), the resolved config
(``manifest.json``) and both robots' fitted scalings (``results.json``), but not a probe's
ridge coefficients or a baseline's label standardisation. Those are fitted again here from the
same recordings with the same code paths (:func:`dadyn.experiment.load_dataset`, the row's own
fit), which are deterministic, so the rebuilt model predicts what the run predicted
(``predictions.npz``; the export tests check it). The scalings fitted again must equal the
saved ones bit for bit, or the recordings have changed since the run and the export stops.
"""

from __future__ import annotations

import json
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from dadyn.data.dataset import TransferDataset
from dadyn.data.scaler import Scaling
from dadyn.experiment import (
    ExperimentConfig,
    RowContext,
    RowSpec,
    label_scales,
    load_dataset,
    resolve_rows,
)
from dadyn.experiment.yaw_rate import GYRO_FEATURE
from dadyn.export.errors import ExportError
from dadyn.export.graph import GyroYawRate, RawFeatures, RawWindowModel, input_columns
from dadyn.progress import NullReporter
from dadyn.run_folder import RunFolder


@dataclass
class RebuiltRow:
    """A row of a run as one raw-input model, with what its metadata needs."""

    model: torch.nn.Module
    name: str
    config: ExperimentConfig
    config_json: dict[str, Any]
    data: TransferDataset
    columns: list[str]
    sample_rate: float
    encoder_name: str
    output_columns: tuple[str, ...] = ("vx", "vy", "wz")
    """What the model outputs: the velocity, then its std for a row that gives a variance."""


def _read_run(run_dir: Path) -> tuple[dict[str, Any], dict[str, dict[str, torch.Tensor]]]:
    folder = RunFolder(run_dir)
    missing = folder.missing((folder.MANIFEST, folder.WEIGHTS))
    if not run_dir.is_dir():
        raise ExportError(f"{run_dir}: no such run folder")
    if missing:
        raise ExportError(f"{run_dir} cannot be exported: {', '.join(missing)} missing")
    try:
        config = json.loads(folder.manifest.read_text(encoding="utf-8"))["config"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ExportError(f"{folder.manifest} cannot be read: {exc!r}") from exc
    try:
        weights = torch.load(folder.weights, weights_only=True)
    except (OSError, RuntimeError, pickle.UnpicklingError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ExportError(f"{folder.weights} cannot be read as torch weights: {first}") from exc
    return config, weights


def _spec(name: str, config: ExperimentConfig) -> RowSpec:
    """The run's own row ``name`` (from the row sets its config names), when it has an
    on-board graph form (:attr:`~dadyn.experiment.RowSpec.has_graph`)."""
    rows = resolve_rows(config.rows)
    exportable = [r for r in rows if r.has_graph]
    known = ", ".join(repr(r.name) for r in exportable)
    for spec in rows:
        if spec.name == name and spec.has_graph:
            return spec
        if spec.name == name:
            raise ExportError(
                f"row {name!r} ({type(spec).__name__}) has no on-board graph form; the run's "
                f"rows that export can rebuild: {known}"
            )
    raise ExportError(f"no row {name!r} to export; the rows export can rebuild: {known}")


def _context(config: ExperimentConfig, data: TransferDataset) -> RowContext:
    return RowContext(config, data, NullReporter(), label_scales(data))


def _check_scalings(run_dir: Path, data: TransferDataset) -> None:
    """The scalings fitted again equal those the run saved (runs older than the scaler
    component saved none, and are taken as they are)."""
    path = RunFolder(run_dir).results_json
    try:
        saved = json.loads(path.read_text(encoding="utf-8"))["dataset"]["scaling"]
    except (OSError, ValueError, KeyError, TypeError):
        return
    robots = [("source", data.source, saved["source"]), ("target", data.target, saved["target"])]
    extras = zip(data.extra_sources, saved.get("extra_sources", []), strict=False)
    robots += [("source", dom, fitted) for dom, fitted in extras]
    for key, dom, fitted in robots:
        if not Scaling.from_dict(fitted).equals(dom.scaling):
            raise ExportError(
                f"{path}: the scaling of the {key} robot {dom.robot!r} saved by the run "
                "differs from the one fitted again from its recordings: its training recordings "
                "have changed since the run; run it again before exporting"
            )


def _diagnostics(run_dir: Path, row: str) -> dict[str, float]:
    """The row's diagnostics in ``results.json`` (its calibration factors, …); none for an
    older run that saved none."""
    try:
        stats = json.loads(RunFolder(run_dir).results_json.read_text(encoding="utf-8"))
        return {k: float(v) for k, v in stats["diagnostics"][row].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return {}


def rebuild_row(run_dir: Path | str, name: str) -> RebuiltRow:
    """The row ``name`` of the run in ``run_dir`` as a raw-samples-to-SI-velocity model.

    Raises
    ------
    ExportError
        No such row, no weights for it, or a probe without a graph form.
    """
    run_dir = Path(run_dir)
    config_json, weights = _read_run(run_dir)
    config = ExperimentConfig.model_validate(config_json)
    spec = _spec(name, config)
    data = load_dataset(config)
    _check_scalings(run_dir, data)
    ctx = _context(config, data)
    names = data.target.feature_names
    columns = input_columns(names)
    scaling = data.target.scaling
    features = RawFeatures(columns, names, scaling.offset, scaling.scale)
    graph = spec.graph(ctx, weights, _diagnostics(run_dir, name))
    model: torch.nn.Module = RawWindowModel(features, graph.model).eval()
    if config.head.wz_from != "model" and spec.learns:
        model = GyroYawRate(model, columns.index(GYRO_FEATURE), config.head.wz_from).eval()
    from dadyn.folder_robot import resolve_robot

    rate = resolve_robot(config.target.name, config.target.params).descriptor().sample_rate
    return RebuiltRow(
        model, name, config, config_json, data, columns, float(rate), graph.encoder, graph.outputs
    )
