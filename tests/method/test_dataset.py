"""The dataset builder: splits by recording, training-only scaling, windows as views."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch

from dadyn.data.dataset import build_dataset
from dadyn.data.features import feature_names, features
from dadyn.data.windows import WindowConfig


def test_no_test_window_in_training(toy_data) -> None:
    for dom in (toy_data.source, toy_data.target):
        ids = {s: set(ws.recording_ids) for s, ws in dom.splits.items()}
        assert ids["train"].isdisjoint(ids["test"])
        assert ids["train"].isdisjoint(ids["val"])
        assert ids["val"].isdisjoint(ids["test"])
        train, test = dom.splits["train"], dom.splits["test"]
        assert train.samples.data_ptr() != test.samples.data_ptr()


def test_windows_stay_inside_their_recording(toy_data, toy_recordings) -> None:
    ws = toy_data.source.splits["train"]
    bounds = np.cumsum([0] + [len(r.table) for r in toy_recordings[0] if r.meta.split == "train"])
    span = ws.config.length + ws.config.horizon
    for start, rec in zip(ws.starts.tolist(), ws.recording.tolist(), strict=True):
        assert bounds[rec] <= start and start + span <= bounds[rec + 1]


def test_scaling_is_fitted_on_training_recordings_only(toy_recordings) -> None:
    src, tgt = toy_recordings
    data = build_dataset(src, tgt)
    train = np.concatenate([features(r.table) for r in tgt if r.meta.split == "train"])
    assert np.allclose(data.target.scaling.offset, train.mean(axis=0), rtol=1e-9)
    assert np.allclose(data.target.scaling.scale, train.std(axis=0), rtol=1e-6)
    shifted = [r for r in tgt]
    for r in shifted:
        if r.meta.split == "test":
            r.table["acc_x"] += 100.0
    again = build_dataset(src, shifted)
    assert np.array_equal(again.target.scaling.offset, data.target.scaling.offset)
    for r in shifted:
        if r.meta.split == "test":
            r.table["acc_x"] -= 100.0


def test_per_robot_and_pooled_scaling_differ(toy_recordings) -> None:
    src, tgt = toy_recordings
    per = build_dataset(src, tgt)
    pooled = build_dataset(src, tgt, scaler="pooled")
    assert pooled.source.scaling is pooled.target.scaling
    assert not np.allclose(per.source.scaling.offset, per.target.scaling.offset)
    both = np.concatenate([features(r.table) for r in src + tgt if r.meta.split == "train"])
    assert np.allclose(pooled.source.scaling.offset, both.mean(axis=0), rtol=1e-9)


def test_windows_are_views(toy_data) -> None:
    ws = toy_data.source.splits["train"]
    view = ws.view()
    assert view.data_ptr() == ws.samples.data_ptr()
    assert view.shape[1:] == (ws.config.length, ws.n_features)
    start = int(ws.starts[7])
    assert torch.equal(view[start], ws.x(torch.tensor([7]))[0])


def test_window_contents(toy_data) -> None:
    ws = toy_data.target.splits["val"]
    cfg = ws.config
    i = torch.tensor([3])
    s = int(ws.starts[3])
    assert torch.equal(ws.x(i)[0], ws.samples[s : s + cfg.length])
    assert torch.equal(ws.x_next(i)[0], ws.samples[s + cfg.horizon : s + cfg.horizon + cfg.length])
    want_a = ws.actions[s + cfg.length : s + cfg.length + cfg.horizon].mean(dim=0)
    assert torch.allclose(ws.action(i)[0], want_a)
    assert torch.equal(ws.y(i)[0], ws.targets[s + cfg.length - 1])


def test_feature_layout() -> None:
    names = feature_names(4)
    assert "yaw" not in names
    assert names[-1] == "fin_freq"
    assert "sin(fin1_offset)" in names and "cos(fin4_offset)" in names
    assert len(names) == 9 + 4 * 3 + 1


def test_missing_split_is_an_error(toy_recordings) -> None:
    src, tgt = toy_recordings
    no_val = [r for r in tgt if r.meta.split != "val"]
    with pytest.raises(ValueError, match=re.escape("robot 'mc' has no val recording(s)")):
        build_dataset(src, no_val, target_name="mc")


def test_short_recording_is_an_error(toy_recordings) -> None:
    src, tgt = toy_recordings
    with pytest.raises(ValueError, match="fewer than one window plus horizon"):
        build_dataset(src, tgt, window=WindowConfig(length=1000, horizon=600))


def test_different_fin_layouts_are_an_error(toy_recordings) -> None:
    src, tgt = toy_recordings
    three = []
    for r in tgt:
        t = r.table.drop(columns=["fin4_amp", "fin4_offset"])
        three.append(type(r)(meta=r.meta, table=t))
    with pytest.raises(ValueError) as err:
        build_dataset(src, three, source_name="ucat", target_name="tri")
    assert str(err.value) == (
        "robots 'ucat' and 'tri' have different feature sets: only ucat: "
        "['cos(fin4_offset)', 'fin4_amp', 'sin(fin4_offset)']; only tri: []. "
        "Map them onto one fin layout first."
    )


def test_window_times_are_the_label_sample_times(toy_data, toy_recordings) -> None:
    ws = toy_data.target.splits["test"]
    first = next(r for r in toy_recordings[1] if r.meta.split == "test")
    t = ws.t(torch.arange(3)).numpy()
    want = first.table["time"].to_numpy()[ws.starts[:3].numpy() + ws.config.length - 1]
    assert np.array_equal(t, want)
