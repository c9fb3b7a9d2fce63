"""The conformance checks pass every registered plugin and catch deliberately broken ones."""

from __future__ import annotations

import random
import re

import numpy as np
import pytest
import torch
from pydantic import BaseModel, ConfigDict
from torch import nn

from dadyn import registry as reg
from dadyn.models.aligner import Aligner
from dadyn.models.cnn import CnnEncoder
from dadyn.models.encoder import Encoder
from dadyn.models.linear_probe import LinearProbe
from dadyn.plugin import PluginConfig
from dadyn.robot import Robot, RobotDescriptor
from dadyn.testing import check_aligner, check_encoder, check_probe, check_robot
from dadyn_aligners.mmd import MmdAligner
from dadyn_microcat import MICROCAT_DESCRIPTOR
from dadyn_ucat import UCAT_DESCRIPTOR


@pytest.mark.parametrize("name", reg.aligners.names())
def test_every_registered_aligner_conforms(name: str) -> None:
    check_aligner(reg.aligners.load(name))


@pytest.mark.parametrize("name", reg.encoders.names())
def test_every_registered_encoder_conforms(name: str) -> None:
    check_encoder(reg.encoders.load(name), n_features=5, window=16)


def test_the_built_ins_are_registered() -> None:
    assert {"mmd", "kl", "dann", "coral", "none"} <= set(reg.aligners.names())
    assert {"cnn", "gru", "lstm", "transformer"} <= set(reg.encoders.names())


@pytest.mark.parametrize("name", reg.aligners.names())
def test_every_registered_aligner_needs_latent_dim(name: str) -> None:
    cls = reg.aligners.load(name)
    with pytest.raises(ValueError, match=rf"the {name} aligner needs the encoder's latent size"):
        reg.aligners.create(name)
    assert cls.from_config(latent_dim=5).latent_dim == 5
    with pytest.raises(ValueError, match=rf"the {name} aligner needs latent_dim, .* got 0"):
        cls(latent_dim=0)


@pytest.mark.parametrize("name", reg.aligners.names())
def test_every_registered_aligner_checks_its_batches(name: str) -> None:
    aligner = reg.aligners.create(name, latent_dim=4)
    with pytest.raises(ValueError, match=re.escape(f"the {name} aligner needs two non-empty")):
        aligner(torch.zeros(6, 4), torch.zeros(6, 3))
    with pytest.raises(ValueError, match=re.escape("(n, 4) batches, got (6, 5) and (6, 5)")):
        aligner(torch.zeros(6, 5), torch.zeros(6, 5))
    with pytest.raises(ValueError, match=re.escape("got (0, 4) and (6, 4)")):
        aligner(torch.zeros(0, 4), torch.zeros(6, 4))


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

    def __init__(self, config: _Empty | None = None, *, latent_dim: int) -> None:
        super().__init__(latent_dim=latent_dim)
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


class TensorStats(MmdAligner):
    name = "tensorstats"

    def forward(self, z_source, z_target, *, progress=0.0):
        loss = super().forward(z_source, z_target)
        self.stats = {"loss": loss}
        return loss


class ScaledToZero(MmdAligner):
    name = "noscale"
    lr_scale = 0.0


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
        (TensorStats, r"TensorStats \('tensorstats'\): stats after forward at progress 0.0 must "
         r"map names to floats \(use .item\(\)\), got \{'loss': tensor"),
        (ScaledToZero, r"ScaledToZero \('noscale'\): lr_scale is 0.0, not a positive number"),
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


@pytest.mark.parametrize("name", reg.probes.names())
def test_every_registered_probe_conforms(name: str) -> None:
    check_probe(reg.probes.load(name))


@pytest.mark.parametrize("name", reg.robots.names())
def test_every_registered_robot_conforms(name: str) -> None:
    check_robot(reg.robots.load(name))


class Flat(LinearProbe):
    name = "flat"

    def predict(self, z):
        return super().predict(z)[:, 0]


class Returns(LinearProbe):
    name = "returns"

    def fit(self, z, y, z_val, y_val):
        super().fit(z, y, z_val, y_val)
        return None


class Listy(LinearProbe):
    name = "listy"

    def predict(self, z):
        return super().predict(z).tolist()


class Mean(LinearProbe):
    name = "mean"

    def predict(self, z):
        return np.tile(self._mean, (len(z), 1))

    def fit(self, z, y, z_val, y_val):
        self._mean = y.mean(axis=0)
        return self


class ArrayStats(LinearProbe):
    name = "arraystats"

    def fit(self, z, y, z_val, y_val):
        super().fit(z, y, z_val, y_val)
        self.stats = {"alpha": np.array([self.alpha])}
        return self


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (Flat, r"Flat \('flat'\): predict on \(200, 6\) latents returned shape \(200,\), "
         r"expected \(200, 3\) \(N, 3\)"),
        (Returns, r"Returns \('returns'\): fit returned NoneType None, not the probe \(self\)"),
        (Listy, r"Listy \('listy'\): predict on \(200, 6\) latents returned a list, not an "
         r"ndarray"),
        (Mean, r"Mean \('mean'\): explains R² = -?0.0\d* of labels linear in the latents"),
        (ArrayStats, r"ArrayStats \('arraystats'\): stats after fit must map names to floats"),
    ],
)  # fmt: skip
def test_broken_probes_fail(cls: type, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_probe(cls)


def test_a_probe_that_skips_the_base_constructor_fails() -> None:
    class NoStats(LinearProbe):
        name = "nostats"

        def __init__(self, config=None) -> None:
            self.config = config

    with pytest.raises(
        AssertionError,
        match=r"NoStats \('nostats'\): has no stats: its constructor must call super",
    ):
        check_probe(NoStats)


def test_a_probe_without_the_interface_fails() -> None:
    class Plain:
        name = "plain"
        Config = _Empty

        @classmethod
        def from_config(cls, config=None):
            return cls()

    with pytest.raises(
        AssertionError,
        match=r"Plain \('plain'\): breaks the plugin contract: does not derive from "
        r"dadyn.models.probe.Probe",
    ):
        check_probe(Plain)


class _RobotConfig(PluginConfig):
    pass


class _Robot(Robot):
    name = "stub"
    Config = _RobotConfig

    def __init__(self, config: _RobotConfig | None = None) -> None:
        self.config = config

    def descriptor(self) -> RobotDescriptor:
        return UCAT_DESCRIPTOR

    def recordings(self):
        raise AssertionError("check_robot must not load recordings")


class DictDescriptor(_Robot):
    name = "dictdesc"

    def descriptor(self):
        return UCAT_DESCRIPTOR.model_dump()


class Fickle(_Robot):
    name = "fickle"

    def __init__(self, config: _RobotConfig | None = None) -> None:
        super().__init__(config)
        self.calls = 0

    def descriptor(self) -> RobotDescriptor:
        self.calls += 1
        return UCAT_DESCRIPTOR if self.calls == 1 else MICROCAT_DESCRIPTOR


class Failing(_Robot):
    name = "failing"

    def descriptor(self) -> RobotDescriptor:
        raise FileNotFoundError("robot.toml")


class NotCallable(_Robot):
    name = "notcallable"
    recordings = ()  # type: ignore[assignment]


def test_a_good_robot_passes_without_loading_recordings() -> None:
    check_robot(_Robot)


@pytest.mark.parametrize(
    ("cls", "message"),
    [
        (DictDescriptor, r"DictDescriptor \('dictdesc'\): descriptor\(\) returned a dict, not a "
         r"dadyn.robot.RobotDescriptor"),
        (Fickle, r"Fickle \('fickle'\): descriptor\(\) returned a different descriptor"),
        (Failing, r"Failing \('failing'\): descriptor\(\) failed: FileNotFoundError: robot.toml"),
        (NotCallable, r"NotCallable \('notcallable'\): recordings is not callable"),
    ],
)  # fmt: skip
def test_broken_robots_fail(cls: type, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        check_robot(cls)
