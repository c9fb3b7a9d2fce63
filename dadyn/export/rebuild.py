"""A run folder's row, rebuilt as one :class:`~dadyn.export.graph.RawWindowModel`.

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

import numpy as np
import torch
from sklearn.pipeline import Pipeline

from dadyn.data.dataset import TransferDataset
from dadyn.data.scaler import Scaling
from dadyn.experiment import (
    AUTOENCODER,
    ExperimentConfig,
    ProbeRow,
    RowContext,
    SupervisedRow,
    TrainedAutoencoder,
    build_autoencoder,
    build_regressor,
    label_scales,
    load_dataset,
    resolve_rows,
)
from dadyn.experiment.yaw_rate import GYRO_FEATURE
from dadyn.export.errors import ExportError
from dadyn.export.graph import (
    STD_COLUMNS,
    AffineHead,
    GaussianWindowModel,
    GyroYawRate,
    RawFeatures,
    RawWindowModel,
    input_columns,
    probe_head,
    regressor_head,
)
from dadyn.models.baseline import Regressor
from dadyn.models.ensemble import EnsembleRegressor
from dadyn.progress import NullReporter
from dadyn.registry import registry
from dadyn.train import History, LabelScaler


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
    missing = [f for f in ("manifest.json", "weights.pt") if not (run_dir / f).is_file()]
    if not run_dir.is_dir():
        raise ExportError(f"{run_dir}: no such run folder")
    if missing:
        raise ExportError(f"{run_dir} cannot be exported: {', '.join(missing)} missing")
    try:
        config = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))["config"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ExportError(f"{run_dir / 'manifest.json'} cannot be read: {exc!r}") from exc
    try:
        weights = torch.load(run_dir / "weights.pt", weights_only=True)
    except (OSError, RuntimeError, pickle.UnpicklingError) as exc:
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        raise ExportError(
            f"{run_dir / 'weights.pt'} cannot be read as torch weights: {first}"
        ) from exc
    return config, weights


def _spec(name: str, config: ExperimentConfig) -> ProbeRow | SupervisedRow:
    """The run's own row ``name`` (from the row sets its config names), when export has a
    graph form for its kind (a probe on the autoencoder, or a supervised network)."""
    rows = resolve_rows(config.rows)
    exportable = [r for r in rows if isinstance(r, ProbeRow | SupervisedRow)]
    for spec in exportable:
        if spec.name == name:
            return spec
    known = ", ".join(repr(r.name) for r in exportable)
    if any(r.name == name for r in rows):
        raise ExportError(
            f"row {name!r} ({type(next(r for r in rows if r.name == name)).__name__}) has no "
            f"on-board graph form; the run's rows that export can rebuild: {known}"
        )
    raise ExportError(f"no row {name!r} to export; the rows export can rebuild: {known}")


def _context(config: ExperimentConfig, data: TransferDataset) -> RowContext:
    return RowContext(config, data, NullReporter(), label_scales(data))


def _check_scalings(run_dir: Path, data: TransferDataset) -> None:
    """The scalings fitted again equal those the run saved (runs older than the scaler
    component saved none, and are taken as they are)."""
    path = run_dir / "results.json"
    try:
        saved = json.loads(path.read_text(encoding="utf-8"))["dataset"]["scaling"]
    except (OSError, ValueError, KeyError, TypeError):
        return
    for key, dom in (("source", data.source), ("target", data.target)):
        if not Scaling.from_dict(saved[key]).equals(dom.scaling):
            raise ExportError(
                f"{path}: the scaling of the {key} robot {dom.robot!r} saved by the run "
                "differs from the one fitted again from its recordings: its training recordings "
                "have changed since the run; run it again before exporting"
            )


def _load(module: torch.nn.Module, state: dict[str, torch.Tensor], row: str, key: str) -> None:
    try:
        module.load_state_dict(state)
    except RuntimeError as exc:
        missing, unexpected = (
            module.state_dict().keys() - state.keys(),
            state.keys() - module.state_dict(),
        )
        raise ExportError(
            f"row {row!r}: the {key!r} weights in weights.pt do not fit the model the run's "
            f"config builds (missing: {', '.join(sorted(missing)) or 'none'}; unexpected: "
            f"{', '.join(sorted(unexpected)) or 'none'}); was the run written by another "
            "dadyn version?"
        ) from exc


def _probe_row(
    spec: ProbeRow, ctx: RowContext, weights: dict[str, dict[str, torch.Tensor]]
) -> tuple[torch.nn.Module, AffineHead]:
    if AUTOENCODER not in weights:
        raise ExportError(f"row {spec.name!r}: weights.pt holds no {AUTOENCODER!r} weights")
    model, aligner = build_autoencoder(ctx.config, ctx.data)
    _load(model, weights[AUTOENCODER], spec.name, AUTOENCODER)
    model.eval()
    ctx.trained = TrainedAutoencoder(model=model, aligner=aligner, history=History())
    train = [ctx.latents(d, "train") for d in spec.trains_on]
    val = [ctx.latents(d, "val") for d in spec.trains_on]
    name = ctx.config.probe.name
    probe = registry("probes").create(name, ctx.config.probe.params)
    z, y = (np.concatenate([p[k] for p in train]) for k in (0, 1))
    z_val, y_val = (np.concatenate([p[k] for p in val]) for k in (0, 1))
    probe.fit(z, y, z_val, y_val)
    pipe = getattr(probe, "_model", None)
    if name != "linear" or not isinstance(pipe, Pipeline):
        raise ExportError(
            f"probe {name!r} cannot be exported: only the linear probe (StandardScaler + "
            "Ridge) has a graph form"
        )
    scaler, ridge = pipe[0], pipe[-1]
    head = probe_head(
        scaler.mean_, scaler.scale_, ridge.coef_, ridge.intercept_, ctx.label_scales["target"]
    )
    return model.encoder, head


def _supervised_row(
    spec: SupervisedRow, ctx: RowContext, weights: dict[str, dict[str, torch.Tensor]]
) -> tuple[Regressor | EnsembleRegressor, LabelScaler]:
    """The row's trained network (a regressor or the ensemble) and its label scaler."""
    if spec.name not in weights:
        raise ExportError(f"row {spec.name!r}: weights.pt holds no weights for it")
    model = build_regressor(ctx.config, ctx.data)
    _load(model, weights[spec.name], spec.name, spec.name)
    model.eval()
    sets = ctx.windows(spec.trains_on, "train")
    ys = [s.labelled().y() / ctx.divisor(s) for s in sets]
    return model, LabelScaler.fit(torch.cat(ys))


def _calibration(run_dir: Path, row: str) -> np.ndarray:
    """The std factors the run's calibration gave ``row`` (``results.json`` diagnostics;
    ones when the run calibrated nothing)."""
    try:
        stats = json.loads((run_dir / "results.json").read_text(encoding="utf-8"))
        stats = stats["diagnostics"][row]
    except (OSError, ValueError, KeyError, TypeError):
        stats = {}
    return np.array([float(stats.get(f"calibration_{c}", 1.0)) for c in ("vx", "vy", "wz")])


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
    outputs: tuple[str, ...] = ("vx", "vy", "wz")
    out_scale = ctx.label_scales["target"]
    model: torch.nn.Module
    if isinstance(spec, ProbeRow):
        encoder, head = _probe_row(spec, ctx, weights)
        encoder_name = config.encoder.name
        model = RawWindowModel(features, encoder, head).eval()
    else:
        net, scaler = _supervised_row(spec, ctx, weights)
        encoder_name = config.baseline_encoder.name
        mean, std = scaler.mean.numpy(), scaler.std.numpy()
        if isinstance(net, EnsembleRegressor):
            factor = _calibration(run_dir, name)
            model = GaussianWindowModel(features, net, mean, std, out_scale, factor).eval()
            outputs += STD_COLUMNS
        else:
            head = regressor_head(net.out, mean, std, out_scale)
            model = RawWindowModel(features, net.encoder, head).eval()
    if config.head.wz_from != "model" and spec.learns:
        model = GyroYawRate(model, columns.index(GYRO_FEATURE), config.head.wz_from).eval()
    from dadyn.folder_robot import resolve_robot

    rate = resolve_robot(config.target.name, config.target.params).descriptor().sample_rate
    return RebuiltRow(
        model, name, config, config_json, data, columns, float(rate), encoder_name, outputs
    )
