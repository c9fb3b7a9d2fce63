"""What the rows of one run share: config, data, label scales and the trained autoencoder.

The autoencoder is trained the first time a row asks for it, and its latents of each robot's
splits are computed once, so a run without an autoencoder row trains none.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import torch

from dadyn.checkpoint import Checkpointer, StageCheckpoint
from dadyn.data.dataset import DomainData, TransferDataset
from dadyn.data.windows import WindowSet
from dadyn.experiment.config import ExperimentConfig
from dadyn.experiment.yaw_rate import residual_windows
from dadyn.models.aligner import Aligner
from dadyn.models.autoencoder import Autoencoder
from dadyn.progress import Reporter
from dadyn.registry import registry
from dadyn.train import History, encode, train_autoencoder

Domain = Literal["source", "target"]
"""A robot of the run, by its role."""

AUTOENCODER = "autoencoder"
"""The autoencoder's stage: its key in a run's histories and weights."""

ALIGNER = "aligner"
"""The aligner's key in a run's weights."""


def build_autoencoder(
    config: ExperimentConfig, data: TransferDataset
) -> tuple[Autoencoder, Aligner]:
    """The untrained autoencoder and aligner of ``config``, initialised under torch seed
    ``config.seed`` (encoder, then aligner, then decoders and dynamics head): one decoder per
    robot, by domain (source, target, then any further sources)."""
    torch.manual_seed(config.seed)
    encoder = registry("encoders").create(
        config.encoder.name,
        config.encoder.params,
        n_features=data.n_features,
        window=config.window.length,
    )
    aligner = registry("aligners").create(
        config.aligner.name, config.aligner.params, latent_dim=encoder.latent_dim
    )
    model = Autoencoder(
        encoder,
        n_domains=len(data.domains),
        window=config.window.length,
        n_features=data.n_features,
        action_dim=data.action_dim,
        hidden=config.hidden,
    )
    return model, aligner


@dataclass(frozen=True)
class TrainedAutoencoder:
    """The autoencoder and aligner after training, with the training history."""

    model: Autoencoder
    aligner: Aligner
    history: History


@dataclass
class RowContext:
    """The shared state a row is fitted from.

    Attributes
    ----------
    config
        The resolved experiment config.
    data
        The robots' windows.
    reporter
        Where training progress goes.
    label_scales
        The (3,) label divisors of the source and of the target (ones for SI labels): heads
        learn labels divided by their robot's, predictions are in those units.
    checkpoints
        Where each training stage saves its per-epoch checkpoint and resumes from it (None:
        no checkpoints).
    """

    config: ExperimentConfig
    data: TransferDataset
    reporter: Reporter
    label_scales: dict[Domain, np.ndarray]
    trained: TrainedAutoencoder | None = None
    checkpoints: Checkpointer | None = None
    cache: dict[object, object] = field(default_factory=dict, repr=False)
    """What rows share beyond the autoencoder, by a key of their choosing (e.g. a pre-trained
    baseline that several fine-tunes start from)."""
    _latents: dict[tuple[Domain, str], tuple[np.ndarray, np.ndarray]] = field(
        default_factory=dict, repr=False
    )

    def robots(self, domain: Domain) -> tuple[DomainData, ...]:
        """The robots of a role: every source robot (``source``, then ``extra_sources``), or
        the target."""
        return self.data.sources if domain == "source" else (self.data.target,)

    def windows(self, domains: Sequence[Domain], split: str) -> list[WindowSet]:
        """Each named role's windows of ``split`` as the rows train on them, in the order
        named, one set per robot (every source robot's for ``"source"``): with
        ``head.wz_from=gyro-residual`` their wz labels are the residual from the gyro
        (:func:`~dadyn.experiment.yaw_rate.residual_windows`)."""
        robots = [dom for d in domains for dom in self.robots(d)]
        sets = [dom.splits[split] for dom in robots]
        if self.config.head.wz_from != "gyro-residual":
            return sets
        return [residual_windows(dom, ws) for dom, ws in zip(robots, sets, strict=True)]

    def domain(self, windows: WindowSet) -> DomainData:
        """The robot ``windows`` come from."""
        return self.data.domains[windows.domain]

    def labelled(self, domain: Domain, split: str) -> int:
        """How many of ``domain``'s ``split`` windows have a label (under the run's budget),
        over all its robots."""
        return sum(len(ws.labelled()) for ws in self.windows([domain], split))

    def divisor(self, windows: WindowSet) -> torch.Tensor:
        """The label divisor of the robot ``windows`` come from."""
        return torch.from_numpy(self.domain(windows).scaling.label_scale)

    def checkpoint(self, stage: str) -> StageCheckpoint | None:
        """The checkpoint of training stage ``stage``, when the run keeps checkpoints."""
        return None if self.checkpoints is None else self.checkpoints.stage(stage)

    def autoencoder(self) -> TrainedAutoencoder:
        """The autoencoder trained on every robot's training windows (trained on first call)."""
        if self.trained is None:
            model, aligner = build_autoencoder(self.config, self.data)
            *srcs, tgt = self.windows(("source", "target"), "train")
            history = train_autoencoder(
                model,
                aligner,
                srcs[0] if len(srcs) == 1 else srcs,
                tgt,
                self.config.train,
                seed=self.config.seed,
                reporter=self.reporter,
                stage=AUTOENCODER,
                checkpoint=self.checkpoint(AUTOENCODER),
            )
            self.trained = TrainedAutoencoder(model=model, aligner=aligner, history=history)
        return self.trained

    def latents(self, domain: Domain, split: str) -> tuple[np.ndarray, np.ndarray]:
        """Frozen latents of ``domain``'s labelled ``split`` windows (every source robot's,
        in order, for ``"source"``), and their labels divided by each robot's label scale."""
        key = (domain, split)
        if key not in self._latents:
            encoder = self.autoencoder().model.encoder
            pairs = [(ws, ws.labelled()) for ws in self.windows([domain], split)]
            kept = [(ws, lab) for ws, lab in pairs if len(lab)] or pairs[:1]
            z = [encode(encoder, lab) for _, lab in kept]
            y = [(lab.y() / self.divisor(ws)).numpy() for ws, lab in kept]
            self._latents[key] = (
                (z[0], y[0]) if len(kept) == 1 else (np.concatenate(z), np.concatenate(y))
            )
        return self._latents[key]
