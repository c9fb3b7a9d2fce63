"""A row's on-board form: one module from standardised target windows to SI velocity.

Export (:mod:`dadyn.export.rebuild`) asks each row spec for it (:meth:`RowSpec.graph
<dadyn.experiment.RowSpec.graph>`) with the run's saved weights, and puts the raw-feature
scaling in front and the gyro's yaw rate behind. What a run folder does not keep (a probe's
ridge coefficients, a network's label scaler) is fitted again here with the row's own code
paths on the same windows, which are deterministic, so the graph predicts what the run
predicted.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import torch
from sklearn.pipeline import Pipeline
from torch import nn

from dadyn.errors import ExportError
from dadyn.experiment.context import (
    AUTOENCODER,
    Domain,
    RowContext,
    TrainedAutoencoder,
    build_autoencoder,
)
from dadyn.models.baseline import Regressor
from dadyn.models.si_heads import (
    STD_COLUMNS,
    VELOCITY_COLUMNS,
    GaussianHead,
    label_head,
    probe_head,
    regressor_head,
)
from dadyn.registry import registry
from dadyn.train import History, LabelScaler

Weights = Mapping[str, Mapping[str, torch.Tensor]]
"""A run's ``weights.pt``: key (a row's name, ``autoencoder``, ``aligner``) → state dict."""


@dataclass
class RowGraph:
    """A row as one module: (B, T, F) standardised target windows → (B, len(outputs)).

    Attributes
    ----------
    model
        The module, in eval mode; its outputs are in SI units.
    encoder
        The encoder plugin it is built on (the export's metadata names it).
    outputs
        ``vx, vy, wz``, then ``std_vx, std_vy, std_wz`` for a row that gives a variance.
    """

    model: nn.Module
    encoder: str
    outputs: tuple[str, ...] = VELOCITY_COLUMNS


def load_weights(module: nn.Module, weights: Weights, row: str, key: str) -> None:
    """Load ``weights[key]`` into ``module``, or say which keys do not fit."""
    if key not in weights:
        raise ExportError(f"row {row!r}: weights.pt holds no {key!r} weights")
    state = weights[key]
    try:
        module.load_state_dict(state)
    except RuntimeError as exc:
        missing = module.state_dict().keys() - state.keys()
        unexpected = state.keys() - module.state_dict().keys()
        raise ExportError(
            f"row {row!r}: the {key!r} weights in weights.pt do not fit the model the run's "
            f"config builds (missing: {', '.join(sorted(missing)) or 'none'}; unexpected: "
            f"{', '.join(sorted(unexpected)) or 'none'}); was the run written by another "
            "dadyn version?"
        ) from exc
    module.eval()


def label_scaler(ctx: RowContext, trains_on: Sequence[Domain]) -> LabelScaler:
    """The label scaler a network trained on ``trains_on`` fitted (as training fits it: on
    their labelled training windows, each divided by its robot's label scale)."""
    sets = ctx.windows(tuple(trains_on), "train")
    return LabelScaler.fit(torch.cat([s.labelled().y() / ctx.divisor(s) for s in sets]))


def calibration_factor(stats: Mapping[str, float]) -> np.ndarray:
    """The per-component std factors the run's calibration gave a row (ones without)."""
    return np.array([float(stats.get(f"calibration_{c}", 1.0)) for c in VELOCITY_COLUMNS])


def network_graph(
    net: nn.Module,
    scaler: LabelScaler,
    ctx: RowContext,
    stats: Mapping[str, float],
    *,
    gives_variance: bool,
) -> RowGraph:
    """A trained network of the baselines' kind (a regressor, the ensemble, or an adapter on
    either) with its label scaler undone and the target's label scale applied."""
    mean, std = scaler.mean.numpy(), scaler.std.numpy()
    out = ctx.label_scales["target"]
    encoder = ctx.config.baseline_encoder.name
    if gives_variance:
        head = GaussianHead(net, mean, std, out, calibration_factor(stats))
        return RowGraph(head.eval(), encoder, VELOCITY_COLUMNS + STD_COLUMNS)
    if isinstance(net, Regressor):
        model = nn.Sequential(net.encoder, regressor_head(net.out, mean, std, out))
    else:
        model = nn.Sequential(net, label_head(mean, std, out))
    return RowGraph(model.eval(), encoder)


def probe_graph(
    name: str, trains_on: Sequence[Domain], ctx: RowContext, weights: Weights
) -> RowGraph:
    """The autoencoder's encoder with a linear probe fitted again on ``trains_on``'s
    latents, folded into one affine map."""
    model, aligner = build_autoencoder(ctx.config, ctx.data)
    load_weights(model, weights, name, AUTOENCODER)
    ctx.trained = TrainedAutoencoder(model=model, aligner=aligner, history=History())
    train = [ctx.latents(d, "train") for d in trains_on]
    val = [ctx.latents(d, "val") for d in trains_on]
    probe_name = ctx.config.probe.name
    probe = registry("probes").create(probe_name, ctx.config.probe.params)
    z, y = (np.concatenate([p[k] for p in train]) for k in (0, 1))
    z_val, y_val = (np.concatenate([p[k] for p in val]) for k in (0, 1))
    probe.fit(z, y, z_val, y_val)
    pipe = getattr(probe, "_model", None)
    if probe_name != "linear" or not isinstance(pipe, Pipeline):
        raise ExportError(
            f"probe {probe_name!r} cannot be exported: only the linear probe (StandardScaler + "
            "Ridge) has a graph form"
        )
    scaler, ridge = pipe[0], pipe[-1]
    head = probe_head(
        scaler.mean_, scaler.scale_, ridge.coef_, ridge.intercept_, ctx.label_scales["target"]
    )
    return RowGraph(nn.Sequential(model.encoder, head).eval(), ctx.config.encoder.name)
