"""The conformance checks pass every registered plugin and catch deliberately broken ones."""

from __future__ import annotations

import random

import pytest
import torch
from pydantic import BaseModel, ConfigDict
from torch import nn

from dadyn import registry as reg
from dadyn.models.aligner import Aligner
from dadyn.models.cnn import CnnEncoder
from dadyn.models.encoder import Encoder
from dadyn.models.mmd import MmdAligner
from dadyn.plugin import PluginConfig
from dadyn.testing import accepts_kwarg, build_kwargs, check_aligner, check_encoder


@pytest.mark.parametrize("name", reg.aligners.names())
def test_every_registered_aligner_conforms(name: str) -> None:
    check_aligner(reg.aligners.load(name))


@pytest.mark.parametrize("name", reg.encoders.names())
def test_every_registered_encoder_conforms(name: str) -> None:
    check_encoder(reg.encoders.load(name), n_features=5, window=16)


def test_the_built_ins_are_registered() -> None:
    assert {"mmd", "kl", "dann", "coral", "none"} <= set(reg.aligners.names())
    assert {"cnn", "gru", "lstm", "transformer"} <= set(reg.encoders.names())


def test_latent_dim_is_passed_where_accepted() -> None:
    assert accepts_kwarg(reg.aligners.load("dann"), "latent_dim")
    assert accepts_kwarg(MmdAligner, "latent_dim")

    class Plain(MmdAligner):
        def __init__(self, config=None) -> None:
            super().__init__(config)

    assert not accepts_kwarg(Plain, "latent_dim")
    assert build_kwargs(Plain, latent_dim=4) == {}
    assert build_kwargs(reg.aligners.load("kl"), latent_dim=4) == {"latent_dim": 4}

    class OwnFromConfig(MmdAligner):
        @classmethod
        def from_config(cls, config=None, *, latent_dim: int = 0):
            return cls(config)

    assert build_kwargs(OwnFromConfig, latent_dim=4, window=3) == {"latent_dim": 4}


class _Empty(PluginConfig):
    pass


class NoGradMmd(MmdAligner):
    """The peer-library mistake: the MMD computed under no_grad."""

    name = "nograd"

    def forward(self, z_source, z_target, *, progress=0.0):
        with torch.no_grad():
            return super().forward(z_source, z_target)


class SoftmaxDann(Aligner):
    """The other one: a one-unit softmax domain classifier, whose output is always 1."""

    name = "softmax"
    Config = _Empty

    def __init__(self, config: _Empty | None = None, *, latent_dim: int = 8) -> None:
        super().__init__()
        self.head = nn.Linear(latent_dim, 1)

    def forward(self, z_source, z_target, *, progress=0.0):
        p = torch.softmax(self.head(torch.cat([z_source, z_target])), dim=1)[:, 0]
        y = torch.cat([torch.ones(len(z_source)), torch.zeros(len(z_target))])
        return nn.functional.binary_cross_entropy(p.clamp(1e-6, 1 - 1e-6), y)


class PerDimension(MmdAligner):
    name = "perdim"

    def forward(self, z_source, z_target, *, progress=0.0):
        return (z_source.mean(0) - z_target.mean(0)) ** 2


class Offset(MmdAligner):
    name = "offset"

    def forward(self, z_source, z_target, *, progress=0.0):
        return super().forward(z_source, z_target) + 0.5


class MeanOnly(MmdAligner):
    """Grows with a shift of the mean, but the unseeded noise makes it non-reproducible."""

    name = "noisy"

    def forward(self, z_source, z_target, *, progress=0.0):
        return super().forward(z_source, z_target) * (1 + 1e-3 * random.random())


class LeakyConfig(BaseModel):
    model_config = ConfigDict(frozen=False, extra="allow")


class Unfrozen(MmdAligner):
    name = "unfrozen"
    Config = LeakyConfig  # type: ignore[assignment]


class NotAnAligner(nn.Module):
    name = "module"
    Config = _Empty

    @classmethod
    def from_config(cls, config=None, **kwargs):
        return cls()


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (NoGradMmd, r"NoGradMmd \('nograd'\): sends no gradient to z_source or z_target: its "
         r"loss is not attached to the graph \(computed under no_grad, or detached\?\)"),
        (SoftmaxDann, r"SoftmaxDann \('softmax'\): does not grow with a shift"),
        (PerDimension, r"PerDimension \('perdim'\): forward at progress 0.0 returned shape \(8,\), "
         r"not a scalar"),
        (Offset, r"Offset \('offset'\): is not ≈ 0 on two samples of one distribution"),
        (MeanOnly, r"MeanOnly \('noisy'\): is not deterministic under a seed: one batch gave"),
        (Unfrozen, r"Unfrozen \('unfrozen'\): breaks the plugin contract: LeakyConfig is not "
         r"frozen .*; LeakyConfig does not forbid extra keys"),
        (NotAnAligner, r"NotAnAligner \('module'\): breaks the plugin contract: does not derive "
         r"from dadyn.models.aligner.Aligner"),
    ],
)  # fmt: skip
def test_broken_aligners_fail(cls: type, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_aligner(cls)


class WrongShape(CnnEncoder):
    name = "wrongshape"

    def forward(self, x):
        return super().forward(x).unsqueeze(1)


class BatchCentred(CnnEncoder):
    name = "centred"

    def forward(self, x):
        z = super().forward(x)
        return z - z.mean(dim=0)


class Unused(CnnEncoder):
    name = "unused"

    def __init__(self, config, *, n_features: int, window: int) -> None:
        super().__init__(config, n_features=n_features, window=window)
        self.spare = nn.Linear(3, 3)


class Detached(CnnEncoder):
    name = "detached"

    def forward(self, x):
        return super().forward(x.detach())


class BadLatentDim(CnnEncoder):
    name = "baddim"

    @property
    def latent_dim(self) -> int:
        return 0


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (WrongShape, r"WrongShape \('wrongshape'\): maps \(8, 20, 6\) \(B, T, F\) to "
         r"\(8, 1, 16\), expected \(8, 16\) \(B, D\)"),
        (BatchCentred, r"encodes a window differently depending on the rest of its batch"),
        (Unused, r"Unused \('unused'\): parameters that get no gradient: spare.weight, spare.bias"),
        (Detached, r"Detached \('detached'\): sends no gradient to its input windows"),
        (BadLatentDim, r"latent_dim is 0, not a positive int"),
    ],
)  # fmt: skip
def test_broken_encoders_fail(cls: type, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_encoder(cls)


def test_encoder_build_failure_is_reported() -> None:
    with pytest.raises(
        AssertionError,
        match=r"from_config\(config, n_features=…, window=…\) "
        r"failed: ValueError: window 1 is shorter than the pooling factor 2",
    ):
        check_encoder(CnnEncoder, window=1)


def test_a_config_that_does_not_round_trip_fails() -> None:
    class Lossy(PluginConfig):
        values: tuple[float, ...] = (1.0,)

        def model_dump(self, **kwargs):
            return {"values": [v + 1 for v in self.values]}

    class LossyAligner(MmdAligner):
        name = "lossy"
        Config = Lossy  # type: ignore[assignment]

    with pytest.raises(AssertionError, match=r"Lossy does not round-trip through model_dump"):
        check_aligner(LossyAligner)


def test_interface_is_checked_for_encoders_too() -> None:
    class Plain(Encoder):
        name = "plain"
        Config = _Empty

    with pytest.raises(
        AssertionError, match="leaves abstract methods unimplemented: forward, latent_dim"
    ):
        check_encoder(Plain)
