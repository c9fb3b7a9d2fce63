"""On-board figures: one streaming ``Estimator.update`` and the exported file's size.

The model is the zero-shot row's shape at the paper's sizes: the default CNN encoder
(Conv1d 32 × 5, max-pool 2, dense 64, latent 16) on 50-sample windows of the 18 canonical
columns, then a linear head; its weights are untrained (the time does not depend on them).
One update is a full window already buffered, plus one sample: the gap rule, the ring buffer
and one inference of one window. Run with
``pytest benchmarks/test_export_speed.py --benchmark-enable -s``; the figures are printed
and stored in the benchmark's ``extra_info``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from dadyn.data.dataset import TransferDataset
from dadyn.experiment import ExperimentConfig, build_autoencoder
from dadyn.export import Estimator
from dadyn.export.graph import RawFeatures, RawWindowModel, input_columns, probe_head
from dadyn.export.rebuild import RebuiltRow
from dadyn.export.writer import write_export

SIZE_LIMIT = 1_000_000
"""The issue's bound on an exported model [bytes]."""


def _row(data: TransferDataset) -> RebuiltRow:
    config = ExperimentConfig()
    encoder = build_autoencoder(config, data)[0].encoder.eval()
    names = data.target.feature_names
    columns = input_columns(names)
    scaling = data.target.scaling
    rng = np.random.default_rng(0)
    d = encoder.latent_dim
    head = probe_head(np.zeros(d), np.ones(d), rng.normal(size=(3, d)), np.zeros(3), np.ones(3))
    features = RawFeatures(columns, names, scaling.offset, scaling.scale)
    model = RawWindowModel(features, torch.nn.Sequential(encoder, head))
    cfg = config.model_dump(mode="json")
    return RebuiltRow(model.eval(), "bench", config, cfg, data, columns, 50.0, "cnn")


@pytest.fixture(scope="module")
def exports(bench_data: TransferDataset, tmp_path_factory: pytest.TempPathFactory) -> dict:
    root = tmp_path_factory.mktemp("export-speed")
    row = _row(bench_data)
    return {
        fmt: write_export(row, fmt, root / f"bench.{suffix}")
        for fmt, suffix in (("onnx", "onnx"), ("torchscript", "pt"))
    }


def _warm(est: Estimator) -> np.ndarray:
    rng = np.random.default_rng(1)
    rows = rng.normal(size=(est.window_length, len(est.columns)))
    for r in rows:
        est.update(r)
    return rows[-1]


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_one_streaming_update(benchmark: Any, exports: dict[str, Path], fmt: str) -> None:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        est = Estimator.load(exports[fmt], threads=1)
        row = _warm(est)
        assert est.update(row) is not None
        benchmark.pedantic(est.update, args=(row,), rounds=2000, iterations=1, warmup_rounds=200)
    finally:
        torch.set_num_threads(threads)
    stats = benchmark.stats.stats if benchmark.stats is not None else None
    if stats is not None:
        median_us = stats.median * 1e6
        benchmark.extra_info.update(median_us=median_us, format=fmt)
        print(f"\n{fmt}: one update, median {median_us:.1f} µs, min {stats.min * 1e6:.1f} µs")


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_exported_file_size(exports: dict[str, Path], fmt: str) -> None:
    size = exports[fmt].stat().st_size
    print(f"\n{fmt}: {size / 1024:.0f} KiB")
    assert size <= SIZE_LIMIT
