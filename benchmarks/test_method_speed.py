"""Method benchmarks: MMD, one AE step, epoch throughput against a plain PyTorch loop.

Run: ``.venv/bin/pytest benchmarks/test_method_speed.py --benchmark-enable``. The throughput
test prints windows/s of dadyn's loop and of a plain ``Dataset``/``DataLoader`` loop over the
same model, losses (:func:`dadyn.train.autoencoder_losses`) and aligner (``torch.optim.Adam``
with its defaults), measured side by side, and asserts nothing about their ratio (numbers are
reported, not enforced by a timed test).
"""

from __future__ import annotations

import math
import statistics
import time

import torch
from torch.utils.data import DataLoader, Dataset

from dadyn.data.batches import PairedBatches
from dadyn.experiment import ExperimentConfig, build_autoencoder
from dadyn.models.autoencoder import Autoencoder
from dadyn.train import TrainConfig, autoencoder_losses, make_adam, train_autoencoder
from dadyn_aligners.mmd import MmdAligner

ROUNDS = 7
LOSSES = TrainConfig()
"""The paper's loss weights, z_{t+1} without gradient: the trainer's default."""


def _model(data) -> Autoencoder:
    return build_autoencoder(ExperimentConfig(), data)[0]


def test_mmd_forward_backward(benchmark) -> None:
    g = torch.Generator().manual_seed(0)
    x = torch.randn(128, 16, generator=g, requires_grad=True)
    y = torch.randn(128, 16, generator=g) + 0.5
    aligner = MmdAligner(latent_dim=16)

    def step() -> None:
        x.grad = None
        aligner(x, y).backward()

    benchmark(step)


def test_ae_training_step(benchmark, bench_data) -> None:
    model = _model(bench_data)
    src, tgt = bench_data.source.splits["train"], bench_data.target.splits["train"]
    cfg = TrainConfig(epochs=1)
    sub_s, sub_t = src.subset(torch.arange(128)), tgt.subset(torch.arange(128))
    benchmark(
        lambda: train_autoencoder(model, MmdAligner(latent_dim=16), sub_s, sub_t, cfg, seed=0)
    )


class _PlainWindows(Dataset):
    """What a plain PyTorch user writes: one window per __getitem__, default collate."""

    def __init__(self, ws) -> None:
        self.ws = ws

    def __len__(self) -> int:
        return len(self.ws)

    def __getitem__(self, i: int):
        idx = torch.tensor([i])
        return self.ws.x(idx)[0], self.ws.x_next(idx)[0], self.ws.action(idx)[0]


def plain_epoch(model: Autoencoder, aligner: MmdAligner, src, tgt, batch_size: int) -> int:
    """One epoch of the same losses with two DataLoaders; returns the windows seen."""
    opt = torch.optim.Adam(model.parameters(), lr=1e-3)
    gen = torch.Generator().manual_seed(0)
    ls = DataLoader(_PlainWindows(src), batch_size=batch_size // 2, shuffle=True, generator=gen)
    lt = DataLoader(_PlainWindows(tgt), batch_size=batch_size // 2, shuffle=True, generator=gen)
    seen = 0
    for (xs, ns, a_s), (xt, nt, a_t) in zip(ls, lt, strict=False):
        x, xn, a = torch.cat([xs, xt]), torch.cat([ns, nt]), torch.cat([a_s, a_t])
        loss = autoencoder_losses(model, aligner, x, xn, a, len(xs), LOSSES).total
        opt.zero_grad()
        loss.backward()
        opt.step()
        seen += len(x)
    return seen


def pregathered_batches(src, tgt, batch_size: int) -> list[tuple[torch.Tensor, ...]]:
    """One epoch of dadyn's mixed batches, gathered before any timing starts."""
    gen = torch.Generator().manual_seed(0)
    half = batch_size // 2
    ps, pt = torch.randperm(len(src), generator=gen), torch.randperm(len(tgt), generator=gen)
    paired = PairedBatches([src, tgt])
    steps = min(len(src), len(tgt)) // half
    return [
        paired.gather([ps[k * half : (k + 1) * half], pt[k * half : (k + 1) * half]])
        for k in range(steps)
    ]


def model_only_epoch(model: Autoencoder, aligner: MmdAligner, batches) -> int:
    """dadyn's step (fused Adam, z_{t+1} without gradient) over pre-gathered batches: the cost
    of the model itself, a floor for any loop over it."""
    opt = make_adam([{"params": model.parameters()}], 1e-3)
    seen = 0
    for x, xn, a in batches:
        loss = autoencoder_losses(model, aligner, x, xn, a, len(x) // 2, LOSSES).total
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        seen += len(x)
    return seen


def test_epoch_throughput_against_plain_loop(bench_data, capsys) -> None:
    """dadyn's trainer, the plain loop and the model alone each train a fresh model for one
    epoch, in turn: one warm-up round each (one-off allocator and oneDNN set-up), then
    ``ROUNDS`` timed rounds; the medians are reported, so a burst of load on the machine does
    not decide the ratio. Each loop counts the windows it trained on (dadyn's last batch is
    topped up to full size from the cycled permutation)."""
    src, tgt = bench_data.source.splits["train"], bench_data.target.splits["train"]
    n = min(len(src), len(tgt))
    src, tgt = src.subset(torch.arange(n)), tgt.subset(torch.arange(n))
    cfg = TrainConfig(epochs=1)

    half = cfg.batch_size // 2
    per_epoch = 2 * half * math.ceil(n / half)

    def ours() -> int:
        train_autoencoder(_model(bench_data), MmdAligner(latent_dim=16), src, tgt, cfg, seed=0)
        return per_epoch

    def plain() -> int:
        return plain_epoch(_model(bench_data), MmdAligner(latent_dim=16), src, tgt, cfg.batch_size)

    batches = pregathered_batches(src, tgt, cfg.batch_size)

    def model_only() -> int:
        return model_only_epoch(_model(bench_data), MmdAligner(latent_dim=16), batches)

    rates: dict[str, list[float]] = {"dadyn": [], "plain": [], "model only": []}
    loops = (("dadyn", ours), ("plain", plain), ("model only", model_only))
    for round_ in range(ROUNDS + 1):
        for name, loop in loops:
            t0 = time.perf_counter()
            seen = loop()
            if round_:
                rates[name].append(seen / (time.perf_counter() - t0))
    med = {name: statistics.median(r) for name, r in rates.items()}
    mine, theirs, floor = med["dadyn"], med["plain"], med["model only"]
    rounds = "".join(
        f"\n  per round, {name}: {', '.join(f'{r:,.0f}' for r in rates[name])}" for name in rates
    )
    with capsys.disabled():
        print(
            f"\nAE epoch throughput (median of {ROUNDS} rounds, {per_epoch} windows per "
            f"dadyn epoch, "
            f"{torch.get_num_threads()} torch threads): dadyn {mine:,.0f} windows/s, plain "
            f"DataLoader loop {theirs:,.0f} windows/s, ratio {mine / theirs:.2f}x; the model "
            f"alone on pre-gathered batches {floor:,.0f} windows/s, so no loop over this model "
            f"beats the plain one by more than about {floor / theirs:.2f}x here{rounds}"
        )
    assert mine > 0 and theirs > 0 and floor > 0
