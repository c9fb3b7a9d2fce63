"""Run an experiment: fit each row of the table and score it on every target test recording."""

from __future__ import annotations

import dataclasses
import random
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

from dadyn.checkpoint import Checkpointer
from dadyn.data.dataset import RobotRecordings, TransferDataset, build_dataset
from dadyn.data.windows import WindowSet
from dadyn.errors import DadynError
from dadyn.evaluate import (
    average_over_recordings,
    evaluate_recordings,
    label_noise_floor,
    scored_recordings,
)
from dadyn.experiment.budget import apply_label_budget
from dadyn.experiment.calibration import calibrated, check_calibration
from dadyn.experiment.config import ExperimentConfig, resolve_config
from dadyn.experiment.context import ALIGNER, AUTOENCODER, Domain, RowContext
from dadyn.experiment.row_set import resolve_rows
from dadyn.experiment.rows import FittedRow, RowSpec
from dadyn.experiment.selection_inputs import selection_inputs
from dadyn.experiment.yaw_rate import anchored
from dadyn.progress import NullReporter, Reporter
from dadyn.registry import registry
from dadyn.robot import Robot
from dadyn.train import History, encode


def seed_everything(seed: int) -> None:
    """Seed Python, numpy and torch, and ask torch for deterministic kernels."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)


@dataclass
class Results:
    """What a run produced: ``table`` and ``per_recording`` hold one model per row spec, in
    the specs' order."""

    config: ExperimentConfig
    per_recording: pd.DataFrame
    table: pd.DataFrame
    histories: dict[str, History]
    predictions: dict[str, dict[str, np.ndarray]]
    weights: dict[str, dict[str, torch.Tensor]]
    diagnostics: dict[str, dict[str, float]] = field(default_factory=dict)
    """Row → its fit's diagnostics (``FittedRow.stats``, e.g. the linear probe's ``alpha``),
    for the rows that report any."""
    dataset_summary: dict[str, Any] = field(default_factory=dict)
    embeddings: dict[str, np.ndarray] = field(default_factory=dict)
    """Test windows of the sources (pooled, when several) and of the target, flattened
    (``inputs_source``, ``inputs_target``), their latents (``latents_source``,
    ``latents_target``, when the run trained the autoencoder), labels (``labels_*``), and the
    time stamps, labels and (where recorded) true velocity of the target predictions
    (``time/<recording>``, ``labels/<recording>``, ``true/<recording>``), for plots made
    without retraining."""
    selection_inputs: dict[str, np.ndarray] = field(default_factory=dict)
    """What label-free model selection reads (:func:`~dadyn.experiment.selection_inputs.
    selection_inputs`): each row's predictions on source validation and target training
    windows, with their inputs, latents and source labels; no score of the table uses it."""
    tracks: dict[str, pd.DataFrame] = field(default_factory=dict)
    """Each target test recording with camera poses → its ``time``, IMU ``yaw``, ``pose_*``
    (and the simulator's ``true_*``) per sample, for the report's dead reckoning."""
    label_noise: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    """``source``/``target`` → yardstick (``clean``, ``truth``) → the labels' RMSE and MAE
    against it on that robot's test recordings (:func:`~dadyn.evaluate.label_noise_floor`)."""
    scored: dict[str, int] = field(default_factory=dict)
    """Yardstick → how many target test recordings it scored."""
    row_specs: list[dict[str, Any]] = field(default_factory=list)
    """Each fitted row's spec: its class and fields (:func:`describe_spec`)."""
    stds: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    """Row → recording → its predictive std (W × 3: ``std_vx, std_vy, std_wz``, SI, after
    calibration), for the rows that give a variance."""
    sizes: dict[str, dict[str, float]] = field(default_factory=dict)
    """Row → its network's ``parameters`` and per-update latency ``update_ms`` (one window,
    this machine), for the rows that trained one: the manifest's ``estimators``."""


def _summary(data: TransferDataset) -> dict[str, Any]:
    out: dict[str, Any] = {"features": data.source.feature_names}
    for dom in data.domains:
        out[dom.robot] = {
            split: {"recordings": ws.recording_ids, "windows": len(ws)}
            for split, ws in dom.splits.items()
        }
    return out


def _subsample(sets: list[WindowSet], n: int, gen: torch.Generator) -> list[WindowSet]:
    """At most ``n`` windows of ``sets`` together, drawn from ``gen`` over all of them, each
    set keeping its chosen windows in order."""
    total = sum(len(ws) for ws in sets)
    if total <= n:
        return sets
    chosen = torch.randperm(total, generator=gen)[:n].sort().values
    out, first = [], 0
    for ws in sets:
        mine = chosen[(chosen >= first) & (chosen < first + len(ws))] - first
        out.append(ws.subset(mine))
        first += len(ws)
    return out


def _embeddings(
    encoder: torch.nn.Module | None, data: TransferDataset, *, max_windows: int, seed: int
) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    gen = torch.Generator().manual_seed(seed)
    for key, doms in (("source", data.sources), ("target", (data.target,))):
        sets = _subsample([dom.splits["test"] for dom in doms], max_windows, gen)
        out[f"inputs_{key}"] = np.concatenate([ws.x().flatten(1).numpy() for ws in sets])
        if encoder is not None:
            out[f"latents_{key}"] = np.concatenate([encode(encoder, ws) for ws in sets])
        out[f"labels_{key}"] = np.concatenate([ws.y().numpy() for ws in sets])
    for rid, ws in data.target.splits["test"].labelled().by_recording().items():
        out[f"time/{rid}"] = ws.t().numpy()
        out[f"labels/{rid}"] = ws.y().numpy()
        if "truth" in ws.references:
            out[f"true/{rid}"] = ws.reference("truth").numpy()
    return out


def robot_names(
    config: ExperimentConfig,
    sources: Sequence[Robot] | None = None,
    target: Robot | None = None,
) -> tuple[list[str], str]:
    """The display names of ``config``'s source robots and of its target
    (:func:`~dadyn.folder_robot.robot_label`; ``sources`` and ``target`` are the robots
    already resolved, if any). Where two would be alike, the config's names stand in; with
    several sources, a name still given twice gets a ``-2``, ``-3``, ... suffix."""
    from dadyn.folder_robot import resolve_robot, robot_label

    comps = [*config.sources, config.target]
    robots = [
        *(sources or [resolve_robot(c.name, c.params) for c in config.sources]),
        target or resolve_robot(config.target.name, config.target.params),
    ]
    names = [robot_label(c.name, r) for c, r in zip(comps, robots, strict=True)]
    if len(set(names)) < len(names):
        names = [c.name for c in comps]
    if len(comps) > 2:
        names = [
            name if names[:k].count(name) == 0 else f"{name}-{names[:k].count(name) + 1}"
            for k, name in enumerate(names)
        ]
    return names[:-1], names[-1]


def load_dataset(config: ExperimentConfig) -> TransferDataset:
    """The robots' recordings (simulated or read), split, scaled and windowed: the target's
    and each source's (``source``, then ``extra_sources``).

    A robot is a plugin name or a data-folder robot's path (:mod:`dadyn.folder_robot`), which
    is named by its descriptor (:func:`robot_names`). Robots whose fin or frequency columns
    differ from the target's are refused with the columns to map, and where.
    """
    from dadyn.folder_robot import check_feature_sets, resolve_robot
    from dadyn.robot import recordings_as

    srcs = [resolve_robot(c.name, c.params) for c in config.sources]
    tgt = resolve_robot(config.target.name, config.target.params)
    src_names, tgt_name = robot_names(config, srcs, tgt)
    src_recs = [recordings_as(src, "source") for src in srcs]
    tgt_recs = recordings_as(tgt, "target")
    for src, name, recs in zip(srcs, src_names, src_recs, strict=True):
        check_feature_sets(
            recs,
            tgt_recs,
            source_name=name,
            target_name=tgt_name,
            source_robot=src,
            target_robot=tgt,
        )
    scaler = registry("scalers").create(config.scaler.name, config.scaler.params)
    extras = [
        RobotRecordings(name, recs, src.descriptor())
        for src, name, recs in zip(srcs[1:], src_names[1:], src_recs[1:], strict=True)
    ]
    return build_dataset(
        src_recs[0],
        tgt_recs,
        window=config.window,
        scaler=scaler,
        source_name=src_names[0],
        target_name=tgt_name,
        descriptors=(srcs[0].descriptor(), tgt.descriptor()),
        extra_sources=extras,
    )


def label_scales(data: TransferDataset) -> dict[Domain, np.ndarray]:
    """The source's and the target's label divisors (ones for SI labels), from their
    scalings: heads learn labels divided by their robot's, predictions are multiplied back
    by the target's."""
    return {"source": data.source.scaling.label_scale, "target": data.target.scaling.label_scale}


def scaling_summary(config: ExperimentConfig, data: TransferDataset) -> dict[str, Any]:
    """The scaler and the robots' fitted scalings, as written to ``results.json``: the
    source's, the target's and (with several sources) each further source's, in order."""
    out = {
        "scaler": config.scaler.model_dump(mode="json"),
        "source": data.source.scaling.to_dict(),
        "target": data.target.scaling.to_dict(),
    }
    if data.extra_sources:
        out["extra_sources"] = [dom.scaling.to_dict() for dom in data.extra_sources]
    return out


MIN_TRAIN_WINDOWS = 16
"""Fewer training windows of a robot than this are refused: no model learns from them."""


class SmallBatchWarning(UserWarning):
    """A robot has fewer training windows than one batch: each epoch is one small step."""


def check_windows(config: ExperimentConfig, data: TransferDataset) -> None:
    """Refuse a window config that leaves a robot a handful of training windows
    (``-o window.stride=100000`` leaves 4), and warn when it leaves less than one batch:
    for every caller of :func:`run_experiment` (``run``, ``compare``, ``curve``, the API).

    Raises
    ------
    DadynError
        Fewer than :data:`MIN_TRAIN_WINDOWS` training windows of a robot, naming the keys.
    """
    batch = config.train.batch_size
    for domain in data.domains:
        n = len(domain.splits["train"])
        what = (
            f"window.stride={config.window.stride} with window.length={config.window.length} "
            f"leaves {n} training windows of {domain.robot}"
        )
        if n < MIN_TRAIN_WINDOWS:
            raise DadynError(
                f"{what}, fewer than {MIN_TRAIN_WINDOWS}; lower window.stride or "
                "window.length, or give more training data"
            )
        if n < batch:
            warnings.warn(
                f"{what}, fewer than one batch (train.batch_size={batch}): each epoch is one "
                "small step",
                SmallBatchWarning,
                stacklevel=2,
            )


def describe_spec(spec: RowSpec) -> dict[str, Any]:
    """A row spec as JSON-ready data: its class, the components it estimates, its fields."""
    cls = type(spec)
    return {
        "spec": f"{cls.__module__}:{cls.__qualname__}",
        "predicts": list(spec.predicts),
        **{k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(spec).items()},
    }


def _anchored(fitted: FittedRow, spec: RowSpec, ctx: RowContext) -> FittedRow:
    """``fitted`` with its wz taken as ``head.wz_from`` says (rows that learn nothing kept)."""
    if not spec.learns:
        return fitted
    wz_from = ctx.config.head.wz_from
    predict = anchored(fitted.predict, wz_from, ctx.domain, lambda ws: float(ctx.divisor(ws)[2]))
    std = fitted.predict_std
    if std is not None and wz_from == "gyro":
        base = std

        def std(ws: WindowSet) -> np.ndarray:
            out = np.array(base(ws), dtype=np.float32, copy=True)
            out[:, 2] = np.nan
            return out

    return dataclasses.replace(fitted, predict=predict, predict_std=std)


def _check_rows(rows: Sequence[RowSpec]) -> None:
    if not rows:
        raise ValueError("run_experiment needs at least one row spec")
    names = [r.name for r in rows]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise ValueError(f"row names must be unique; given twice: {', '.join(twice)}")


def _by_row(per_recording: pd.DataFrame, names: list[str]) -> pd.DataFrame:
    """Rows in spec order, each one's recordings sorted by id."""
    per_recording["model"] = pd.Categorical(per_recording["model"], categories=names)
    per_recording = per_recording.sort_values(["model", "recording"], kind="stable")
    per_recording["model"] = per_recording["model"].astype(str)
    return per_recording.reset_index(drop=True)


def _add_row(
    res: Results, name: str, fitted: FittedRow, test: WindowSet, scale: np.ndarray
) -> pd.DataFrame:
    """Record a fitted row's predictions (× the target's label ``scale``), history, weights
    and diagnostics in ``res``; return its metrics per test recording."""

    def predict(ws: WindowSet) -> np.ndarray:
        return fitted.predict(ws) * scale

    by_recording = test.labelled().by_recording()
    res.predictions[name] = {rid: predict(ws) for rid, ws in by_recording.items()}
    std = None
    if fitted.predict_std is not None:
        row_std = fitted.predict_std

        def std(ws: WindowSet) -> np.ndarray:
            return row_std(ws) * scale

        res.stds[name] = {rid: std(ws) for rid, ws in by_recording.items()}
    if fitted.history is not None:
        res.histories[name] = fitted.history
    if fitted.weights is not None:
        res.weights[name] = fitted.weights
    if fitted.stats:
        res.diagnostics[name] = fitted.stats
    if fitted.size:
        res.sizes[name] = fitted.size
    return evaluate_recordings(name, predict, test, std)


def _checkpointer(directory: Path, config: ExperimentConfig, data: TransferDataset) -> Checkpointer:
    """The run's checkpoints in ``directory``, for its config and data (recordings, window
    counts and fitted scalings: checkpoints of changed data are not resumed)."""
    fingerprint = {
        "config": config.model_dump(mode="json"),
        "data": _summary(data),
        "scaling": scaling_summary(config, data),
    }
    return Checkpointer.open(Path(directory), fingerprint)


def _summarise(
    res: Results,
    ctx: RowContext,
    fitted: Sequence[RowSpec],
    fits: dict[str, FittedRow],
    budget: dict[str, Any],
) -> None:
    """Fill in ``res``'s table, summaries, embeddings, selection inputs, tracks, label-noise
    floor and row specs, once every row is fitted and scored."""
    config, data = ctx.config, ctx.data
    res.table = average_over_recordings(res.per_recording)
    res.dataset_summary = {
        **_summary(data),
        "scaling": scaling_summary(config, data),
        **budget,
    }
    encoder = ctx.trained.model.encoder if ctx.trained is not None else None
    res.embeddings = _embeddings(encoder, data, max_windows=2000, seed=config.seed)
    res.selection_inputs = selection_inputs(ctx, fits, ctx.label_scales)
    res.tracks = dict(data.target.tracks)
    res.label_noise = {
        "source": label_noise_floor(data.source.splits["test"]),
        "target": label_noise_floor(data.target.splits["test"]),
    }
    res.scored = scored_recordings(res.per_recording)
    res.row_specs = [describe_spec(spec) for spec in fitted]


def run_experiment(
    config: ExperimentConfig,
    *,
    data: TransferDataset | None = None,
    reporter: Reporter | None = None,
    rows: Sequence[RowSpec] | None = None,
    checkpoint_dir: Path | None = None,
) -> Results:
    """Fit each of ``rows`` (by default the list ``config.rows`` names: the paper's Table I)
    in turn and score it on each target test recording.

    ``config`` may already be resolved (:func:`resolve_config` is idempotent); the robots are
    resolved only by :func:`load_dataset`, and only when ``data`` is not given. The target's
    labels are cut to ``config.target_labels`` first (:func:`apply_label_budget`); a row that
    cannot be fitted under that budget (:meth:`RowSpec.missing`, e.g. target-only with no
    target minutes) is left out of the table, with its reason in
    ``dataset_summary["skipped_rows"]``.

    With ``checkpoint_dir`` every training stage saves a checkpoint there after each epoch
    (:mod:`dadyn.checkpoint`), and a run of the same config on the same data resumes from
    them, ending with the same numbers as an uninterrupted run; checkpoints of another config
    or other data there are removed first. The caller removes them once the results are
    written (:func:`~dadyn.report.run_folder.write_run` does).
    """
    rows = resolve_rows(config.rows) if rows is None else rows
    _check_rows(rows)
    config = resolve_config(config)
    seed_everything(config.seed)
    if data is None:
        data = load_dataset(config)
    elif data.scaler != config.scaler.name:
        raise ValueError(
            f"the dataset was scaled by {data.scaler!r} but the config names scaler "
            f"{config.scaler.name!r}: build it with load_dataset(config)"
        )
    check_windows(config, data)
    check_calibration(config, data)
    data, budget = apply_label_budget(config, data)
    test = data.target.splits["test"]
    scales = label_scales(data)
    ctx = RowContext(
        config=config,
        data=data,
        reporter=reporter or NullReporter(),
        label_scales=scales,
        checkpoints=None if checkpoint_dir is None else _checkpointer(checkpoint_dir, config, data),
    )
    res = Results(config, pd.DataFrame(), pd.DataFrame(), {}, {}, {})
    skipped = {spec.name: why for spec in rows if (why := spec.missing(ctx)) is not None}
    fitted = [spec for spec in rows if spec.name not in skipped]
    if not fitted:
        raise DadynError(
            "no row can be fitted under the label budget: "
            + "; ".join(f"{name}: {why}" for name, why in skipped.items())
        )
    fits: dict[str, FittedRow] = {}
    scores = []
    for spec in fitted:
        fits[spec.name] = calibrated(_anchored(spec.fit(ctx), spec, ctx), ctx)
        scores.append(_add_row(res, spec.name, fits[spec.name], test, scales["target"]))
    if ctx.trained is not None:
        res.histories[AUTOENCODER] = ctx.trained.history
        res.weights[AUTOENCODER] = ctx.trained.model.state_dict()
        res.weights[ALIGNER] = ctx.trained.aligner.state_dict()
    res.per_recording = _by_row(pd.concat(scores, ignore_index=True), [r.name for r in fitted])
    _summarise(res, ctx, fitted, fits, {"label_budget": budget, "skipped_rows": skipped})
    return res
