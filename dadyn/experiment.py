"""An experiment: two robots, an encoder, an aligner and a probe → the paper's Table I.

``ExperimentConfig`` names each component as ``{name, params}``; :func:`resolve_config`
validates every ``params`` against that plugin's ``Config`` (errors located as
``aligner.params.sigma``). :func:`run_experiment` trains the five models of Table I and scores
them on every target test recording.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pandas as pd
import torch
from pydantic import BaseModel, ConfigDict, Field

from dadyn.data.dataset import TransferDataset, build_dataset
from dadyn.data.windows import WindowConfig, WindowSet
from dadyn.evaluate import average_over_recordings, evaluate_recordings
from dadyn.folder_robot import validate_robot_params
from dadyn.models.autoencoder import Autoencoder
from dadyn.models.baseline import CnnRegressor
from dadyn.plugin import build_kwargs
from dadyn.progress import NullReporter, Reporter
from dadyn.registry import PluginConfigError, registry
from dadyn.train import (
    History,
    TrainConfig,
    encode,
    predict_regressor,
    train_autoencoder,
    train_regressor,
)

MODELS: tuple[str, ...] = (
    "target-only",
    "joint supervised",
    "source-only",
    "AE joint head",
    "AE source head",
)
"""The rows of the paper's Table I, in its order."""


class Component(BaseModel):
    """A plugin by name, with its parameters (validated against its ``Config``)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    name: str
    params: dict[str, Any] = Field(default_factory=dict)


class ExperimentConfig(BaseModel):
    """Everything that fixes a run (with the seed)."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    source: Component = Component(name="ucat")
    target: Component = Component(name="microcat")
    encoder: Component = Component(name="cnn")
    aligner: Component = Component(name="mmd")
    probe: Component = Component(name="linear")
    window: WindowConfig = WindowConfig()
    scaling: Literal["per-robot", "pooled"] = "per-robot"
    train: TrainConfig = TrainConfig()
    hidden: int = Field(default=128, gt=0, description="decoder and dynamics-head width")
    label_scale: Literal["si", "fin-tip"] = Field(
        default="si",
        description="labels the heads learn: 'si' (m/s, rad/s, as the paper) or 'fin-tip': "
        "each robot's velocities over its own fin-tip speed and 2πf "
        "(dadyn.data.label_scale), rescaled for the target from its commands alone",
    )
    seed: int = 0


_GROUPS = {
    "source": "robots",
    "target": "robots",
    "encoder": "encoders",
    "aligner": "aligners",
    "probe": "probes",
}


def resolve_config(config: ExperimentConfig) -> ExperimentConfig:
    """Validate each component's params against its plugin; fill in the plugins' defaults.

    Raises
    ------
    PluginConfigError
        Listing every bad parameter as ``<component>.params.<field>: <message>``.
    PluginError
        An unknown or broken plugin.
    """
    resolved: dict[str, Component] = {}
    errors: list[str] = []
    for key, group in _GROUPS.items():
        comp: Component = getattr(config, key)
        try:
            if group == "robots":
                cfg = validate_robot_params(comp.name, comp.params, loc=key)
            else:
                cfg = registry(group).validate_params(comp.name, comp.params, loc=key)
        except PluginConfigError as exc:
            errors += [ln.strip() for ln in str(exc).splitlines()[1:]]
            continue
        resolved[key] = Component(name=comp.name, params=cfg.model_dump(mode="json"))
    if errors:
        raise PluginConfigError("invalid experiment config:\n  " + "\n  ".join(errors))
    return config.model_copy(update=resolved)


def seed_everything(seed: int) -> None:
    """Seed Python, numpy and torch, and ask torch for deterministic kernels."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    torch.use_deterministic_algorithms(True, warn_only=True)


@dataclass
class Results:
    """What a run produced."""

    config: ExperimentConfig
    per_recording: pd.DataFrame
    table: pd.DataFrame
    histories: dict[str, History]
    predictions: dict[str, dict[str, np.ndarray]]
    weights: dict[str, dict[str, torch.Tensor]]
    probe_alphas: dict[str, float]
    dataset_summary: dict[str, Any] = field(default_factory=dict)
    embeddings: dict[str, np.ndarray] = field(default_factory=dict)
    """Test windows of both robots, flattened (``inputs_source``, ``inputs_target``), their
    latents (``latents_source``, ``latents_target``), labels (``labels_*``), and the time
    stamps and labels of the target predictions (``time/<recording>``, ``labels/<recording>``),
    for plots made without retraining."""


def _summary(data: TransferDataset) -> dict[str, Any]:
    out: dict[str, Any] = {"features": data.source.feature_names}
    for dom in (data.source, data.target):
        out[dom.robot] = {
            split: {"recordings": ws.recording_ids, "windows": len(ws)}
            for split, ws in dom.splits.items()
        }
    return out


def _embeddings(
    encoder: torch.nn.Module, data: TransferDataset, *, max_windows: int, seed: int
) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    gen = torch.Generator().manual_seed(seed)
    for key, dom in (("source", data.source), ("target", data.target)):
        ws = dom.splits["test"]
        if len(ws) > max_windows:
            ws = ws.subset(torch.randperm(len(ws), generator=gen)[:max_windows].sort().values)
        out[f"inputs_{key}"] = ws.x().flatten(1).numpy()
        out[f"latents_{key}"] = encode(encoder, ws)
        out[f"labels_{key}"] = ws.y().numpy()
    for rid, ws in data.target.splits["test"].labelled().by_recording().items():
        out[f"time/{rid}"] = ws.t().numpy()
        out[f"labels/{rid}"] = ws.y().numpy()
    return out


def load_dataset(config: ExperimentConfig, cache_dir: Path | None = None) -> TransferDataset:
    """Both robots' recordings (simulated or read), split, scaled and windowed.

    A robot is a plugin name or a data-folder robot's path (:mod:`dadyn.folder_robot`), which
    is named by its descriptor. Robots whose fin or frequency columns differ are refused with
    the columns to map, and where.
    """
    from dadyn.folder_robot import check_feature_sets, resolve_robot, robot_label

    src = resolve_robot(config.source.name, config.source.params)
    tgt = resolve_robot(config.target.name, config.target.params)
    src_name = robot_label(config.source.name, src)
    tgt_name = robot_label(config.target.name, tgt)
    if src_name == tgt_name:
        src_name, tgt_name = config.source.name, config.target.name
    src_recs, tgt_recs = src.recordings(cache_dir), tgt.recordings(cache_dir)
    check_feature_sets(
        src_recs,
        tgt_recs,
        source_name=src_name,
        target_name=tgt_name,
        source_robot=src,
        target_robot=tgt,
    )
    return build_dataset(
        src_recs,
        tgt_recs,
        window=config.window,
        scaling=config.scaling,
        source_name=src_name,
        target_name=tgt_name,
        fin_lengths=(src.descriptor().mean_fin_length, tgt.descriptor().mean_fin_length),
    )


def label_scales(config: ExperimentConfig, data: TransferDataset) -> tuple[np.ndarray, np.ndarray]:
    """The (source, target) label divisors the heads train with (ones for SI labels)."""
    if config.label_scale == "si":
        return np.ones(3, np.float32), np.ones(3, np.float32)
    scales = (data.source.fin_tip_scale, data.target.fin_tip_scale)
    if scales[0] is None or scales[1] is None:
        raise ValueError(
            "label_scale='fin-tip' needs both robots' fin lengths: build the dataset with "
            "build_dataset(..., fin_lengths=(source, target))"
        )
    return scales[0], scales[1]


def run_experiment(
    config: ExperimentConfig,
    *,
    data: TransferDataset | None = None,
    cache_dir: Path | None = None,
    reporter: Reporter | None = None,
) -> Results:
    """Train the five models of Table I and score them on each target test recording."""
    reporter = reporter or NullReporter()
    config = resolve_config(config)
    seed_everything(config.seed)
    if data is None:
        data = load_dataset(config, cache_dir)
    src, tgt = data.source.splits, data.target.splits
    test = tgt["test"]
    train = config.train
    scale_src, scale_tgt = label_scales(config, data)
    divisor = {0: torch.from_numpy(scale_src), 1: torch.from_numpy(scale_tgt)}

    predictions: dict[str, dict[str, np.ndarray]] = {}
    weights: dict[str, dict[str, torch.Tensor]] = {}
    histories: dict[str, History] = {}
    scores: list[pd.DataFrame] = []

    def score(model: str, predict: Callable[[WindowSet], np.ndarray]) -> None:
        scores.append(evaluate_recordings(model, predict, test))
        predictions[model] = {
            rid: predict(ws) for rid, ws in test.labelled().by_recording().items()
        }

    baselines = {
        "target-only": [tgt["train"]],
        "joint supervised": [src["train"], tgt["train"]],
        "source-only": [src["train"]],
    }
    for k, (model_name, sets) in enumerate(baselines.items()):
        torch.manual_seed(config.seed + 1 + k)
        reg = CnnRegressor(n_features=data.n_features, window=config.window.length)
        histories[model_name], scaler = train_regressor(
            reg,
            sets,
            train,
            seed=config.seed + 1 + k,
            reporter=reporter,
            stage=model_name,
            label_scales=[divisor[ws.domain] for ws in sets],
        )
        score(model_name, lambda ws, m=reg, s=scaler: predict_regressor(m, s, ws) * scale_tgt)
        weights[model_name] = reg.state_dict()

    torch.manual_seed(config.seed)
    encoder = registry("encoders").create(
        config.encoder.name,
        config.encoder.params,
        n_features=data.n_features,
        window=config.window.length,
    )
    aligner_cls = registry("aligners").load(config.aligner.name)
    aligner = registry("aligners").create(
        config.aligner.name,
        config.aligner.params,
        **build_kwargs(aligner_cls, latent_dim=encoder.latent_dim),
    )
    ae = Autoencoder(
        encoder,
        n_domains=2,
        window=config.window.length,
        n_features=data.n_features,
        action_dim=data.action_dim,
        hidden=config.hidden,
    )
    histories["autoencoder"] = train_autoencoder(
        ae, aligner, src["train"], tgt["train"], train, seed=config.seed, reporter=reporter
    )
    weights["autoencoder"] = ae.state_dict()
    weights["aligner"] = aligner.state_dict()

    def latents(ws: WindowSet) -> tuple[np.ndarray, np.ndarray]:
        lab = ws.labelled()
        return encode(ae.encoder, lab), (lab.y() / divisor[ws.domain]).numpy()

    z_src, y_src = latents(src["train"])
    z_src_val, y_src_val = latents(src["val"])
    z_tgt, y_tgt = latents(tgt["train"])
    z_tgt_val, y_tgt_val = latents(tgt["val"])
    probes = registry("probes")
    joint = probes.create(config.probe.name, config.probe.params).fit(
        np.concatenate([z_src, z_tgt]),
        np.concatenate([y_src, y_tgt]),
        np.concatenate([z_src_val, z_tgt_val]),
        np.concatenate([y_src_val, y_tgt_val]),
    )
    source_head = probes.create(config.probe.name, config.probe.params).fit(
        z_src, y_src, z_src_val, y_src_val
    )
    score("AE joint head", lambda ws: joint.predict(encode(ae.encoder, ws)) * scale_tgt)
    score("AE source head", lambda ws: source_head.predict(encode(ae.encoder, ws)) * scale_tgt)

    per_recording = pd.concat(scores, ignore_index=True)
    per_recording["model"] = pd.Categorical(per_recording["model"], categories=list(MODELS))
    per_recording = per_recording.sort_values(["model", "recording"], kind="stable")
    per_recording["model"] = per_recording["model"].astype(str)
    return Results(
        config=config,
        per_recording=per_recording.reset_index(drop=True),
        table=average_over_recordings(per_recording),
        histories=histories,
        predictions=predictions,
        weights=weights,
        probe_alphas={
            "AE joint head": float(getattr(joint, "alpha", float("nan"))),
            "AE source head": float(getattr(source_head, "alpha", float("nan"))),
        },
        dataset_summary={
            **_summary(data),
            "label_scale": {
                "kind": config.label_scale,
                "source": scale_src.tolist(),
                "target": scale_tgt.tolist(),
            },
        },
        embeddings=_embeddings(ae.encoder, data, max_windows=2000, seed=config.seed),
    )
