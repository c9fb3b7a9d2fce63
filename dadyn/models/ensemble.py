"""A DeepVL-style recurrent ensemble: M small GRUs, each with a mean and a log-variance head.

DeepVL (learned velocity for underwater robots) fuses its estimate in a filter, so it needs a
variance as well as a velocity: M independently initialised members, each a GRU stack
(3 layers × 40 units by default) with a Gaussian head, trained by MSE first and by the
Gaussian negative log-likelihood from ``nll_from`` of training on (the variance head learns
nothing useful before the means do), optionally on windows whose actuation columns are scaled
by a random gain 1 + N(0, σ²) (an actuator's gain is never known exactly). The row's variance
is the members' spread (what they disagree on) plus their mean predicted variance (the noise
each expects).

The members run as one module: every weight has a leading member axis and each step is one
batched matrix product, so eight members cost little more than one in a Python call.
"""

from __future__ import annotations

import math

import torch
from pydantic import Field
from torch import nn

from dadyn.models.encoder import Encoder
from dadyn.plugin import PluginConfig


class DeepVlConfig(PluginConfig):
    """Sizes and training options of the recurrent ensemble."""

    members: int = Field(default=8, gt=0, description="ensemble members M")
    hidden: int = Field(default=40, gt=0, description="GRU units per layer of each member")
    layers: int = Field(default=3, gt=0, description="stacked GRU layers of each member")
    nll_from: float = Field(
        default=0.5,
        ge=0,
        le=1,
        description="fraction of the training epochs after which the loss switches from the "
        "MSE of the members' means to their Gaussian NLL (1: MSE only)",
    )
    gain_sigma: float = Field(
        default=0.025,
        ge=0,
        description="std σ of the actuation gain augmentation: each training window's fin "
        "amplitude and frequency columns are scaled by 1 + N(0, σ²) (0: off)",
    )


class GroupedGru(nn.Module):
    """``members`` independent GRU stacks over one shared input, as batched matrix products.

    Member m computes exactly what ``torch.nn.GRU`` does with its weights (gates r, z, n in
    PyTorch's order); the top layer's last hidden state of every member is returned.
    """

    def __init__(self, members: int, n_in: int, hidden: int, layers: int) -> None:
        super().__init__()
        self.members, self.hidden, self.layers = members, hidden, layers
        bound = 1.0 / math.sqrt(hidden)

        def weight(*shape: int) -> nn.Parameter:
            return nn.Parameter(torch.empty(members, *shape).uniform_(-bound, bound))

        self.w_ih = nn.ParameterList(
            [weight(3 * hidden, n_in if k == 0 else hidden) for k in range(layers)]
        )
        self.w_hh = nn.ParameterList([weight(3 * hidden, hidden) for _ in range(layers)])
        self.b_ih = nn.ParameterList([weight(3 * hidden) for _ in range(layers)])
        self.b_hh = nn.ParameterList([weight(3 * hidden) for _ in range(layers)])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, F) → the members' last hidden states (M, B, H)."""
        b, t, _ = x.shape
        seq: torch.Tensor | None = None
        h = x.new_zeros(self.members, b, self.hidden)
        for k in range(self.layers):
            if seq is None:
                gi = torch.einsum("btf,mgf->mbtg", x, self.w_ih[k])
            else:
                gi = torch.einsum("mbtf,mgf->mbtg", seq, self.w_ih[k])
            inputs = (gi + self.b_ih[k][:, None, None, :]).unbind(dim=2)
            w_hh = self.w_hh[k].transpose(1, 2)
            b_hh = self.b_hh[k][:, None, :]
            h = x.new_zeros(self.members, b, self.hidden)
            outs = []
            for step in range(t):
                gh = torch.baddbmm(b_hh, h, w_hh)
                r_i, z_i, n_i = inputs[step].chunk(3, dim=-1)
                r_h, z_h, n_h = gh.chunk(3, dim=-1)
                r = torch.sigmoid(r_i + r_h)
                z = torch.sigmoid(z_i + z_h)
                n = torch.tanh(n_i + r * n_h)
                h = (1 - z) * n + z * h
                if k < self.layers - 1:
                    outs.append(h)
            if k < self.layers - 1:
                seq = torch.stack(outs, dim=2)
        return h


class DeepVlEncoder(Encoder):
    """The ensemble's recurrent part; as a plain encoder its latent is every member's last
    hidden state side by side (B, M·H). As a baseline encoder the rows put
    :class:`EnsembleRegressor`'s per-member Gaussian heads on it."""

    name = "deepvl"
    Config = DeepVlConfig

    def __init__(self, config: DeepVlConfig, *, n_features: int, window: int) -> None:
        super().__init__()
        self.check_sizes(n_features, window)
        self.config = config
        self.gru = GroupedGru(config.members, n_features, config.hidden, config.layers)

    @property
    def latent_dim(self) -> int:
        return self.config.members * self.config.hidden

    def member_states(self, x: torch.Tensor) -> torch.Tensor:
        """(B, T, F) → (M, B, H)."""
        return self.gru(x)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.member_states(x)
        return h.permute(1, 0, 2).reshape(x.shape[0], -1)


class GroupedLinear(nn.Module):
    """One linear layer per member: (M, B, H) → (M, B, O)."""

    def __init__(self, members: int, n_in: int, n_out: int) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(n_in)
        self.weight = nn.Parameter(torch.empty(members, n_in, n_out).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(members, 1, n_out).uniform_(-bound, bound))

    def forward(self, h: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, h, self.weight)


class EnsembleRegressor(nn.Module):
    """(vx, vy, wz) and their variance from a :class:`DeepVlEncoder` (standardised labels).

    ``forward`` gives the members' mean prediction, so every loop that scores a regressor by
    its output (validation, early stopping, prediction) reads it as one;
    :meth:`variance` gives the predictive variance; :meth:`training_loss` is what
    :func:`dadyn.train.train_regressor` minimises instead of the MSE.

    Parameters
    ----------
    gain_columns
        Feature indices of the actuation magnitudes the gain augmentation scales.
    gain_shift
        (robots, len(gain_columns)): each robot's ``offset / scale`` at those columns, so that
        the gain multiplies the SI command, not its standardised value.
    """

    gives_variance = True

    def __init__(
        self,
        encoder: DeepVlEncoder,
        *,
        n_outputs: int = 3,
        gain_columns: torch.Tensor | None = None,
        gain_shift: torch.Tensor | None = None,
    ) -> None:
        super().__init__()
        cfg = encoder.config
        self.encoder = encoder
        self.n_outputs = n_outputs
        self.out = GroupedLinear(cfg.members, cfg.hidden, 2 * n_outputs)
        cols = torch.zeros(0, dtype=torch.long) if gain_columns is None else gain_columns
        shift = torch.zeros(2, len(cols)) if gain_shift is None else gain_shift
        self.register_buffer("gain_columns", cols.long(), persistent=False)
        self.register_buffer("gain_shift", shift.float(), persistent=False)
        self.nll = nn.GaussianNLLLoss(full=True, eps=1e-6, reduction="none")

    def members_out(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Each member's mean and variance, (M, B, 3) each."""
        out = self.out(self.encoder.member_states(x))
        mean, log_var = out.split(self.n_outputs, dim=-1)
        return mean, torch.exp(log_var.clamp(-20.0, 20.0))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        mean, _ = self.members_out(x)
        return mean.mean(dim=0)

    def mean_and_variance(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The ensemble's mean and predictive variance (B, 3): the members' spread (their
        population variance) plus their mean variance."""
        mean, var = self.members_out(x)
        return mean.mean(dim=0), mean.var(dim=0, unbiased=False) + var.mean(dim=0)

    def variance(self, x: torch.Tensor) -> torch.Tensor:
        """The predictive variance (B, 3), in standardised label units squared."""
        return self.mean_and_variance(x)[1]

    def augment(
        self,
        x: torch.Tensor,
        domain: torch.Tensor | None,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """``x`` with each window's actuation columns scaled by its own 1 + N(0, σ²) gain
        (in SI: ``g·x + (g − 1)·offset/scale`` of the standardised value)."""
        sigma = self.encoder.config.gain_sigma
        if sigma == 0 or len(self.gain_columns) == 0:
            return x
        b = x.shape[0]
        noise = torch.randn(b, 1, len(self.gain_columns), generator=generator)
        gain = 1 + sigma * noise.to(x.device)
        shift = self.gain_shift[
            domain if domain is not None else torch.zeros(b, dtype=torch.long, device=x.device)
        ]
        x = x.clone()
        cols = self.gain_columns
        x[:, :, cols] = gain * x[:, :, cols] + (gain - 1) * shift[:, None, :]
        return x

    def training_loss(
        self,
        x: torch.Tensor,
        goal: torch.Tensor,
        *,
        progress: float,
        weight: torch.Tensor | None = None,
        domain: torch.Tensor | None = None,
        generator: torch.Generator | None = None,
    ) -> torch.Tensor:
        """The members' mean MSE before ``nll_from`` of training, their mean Gaussian NLL
        after, on augmented windows (gains drawn from ``generator``); ``weight`` counts each
        window that many times."""
        mean, var = self.members_out(self.augment(x, domain, generator))
        target = goal.expand_as(mean)
        if progress < self.encoder.config.nll_from:
            per = (mean - target) ** 2
        else:
            per = self.nll(mean, target, var)
        per_window = per.mean(dim=(0, 2))
        if weight is None:
            return per_window.mean()
        return (per_window * weight).sum() / weight.sum()
