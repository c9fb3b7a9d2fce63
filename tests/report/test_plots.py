"""The numbers each figure draws, against independent computations on the saved data."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.distance import cdist, pdist
from sklearn.decomposition import PCA
from sklearn.preprocessing import StandardScaler

from dadyn.evaluate import COMPONENTS
from dadyn.experiment import AUTOENCODER, MODELS, SOURCE_ONLY, TARGET_ONLY
from dadyn.report.plots import (
    AlignmentPanel,
    alignment_panels,
    moving_average,
    plot_alignment,
    plot_errors,
    plot_predictions,
    plot_training_curves,
)
from dadyn.report.saved import SavedRun, load_run


@pytest.fixture(scope="module")
def run(saved_run) -> SavedRun:
    return load_run(saved_run)


def _same_up_to_sign(got: np.ndarray, want: np.ndarray) -> None:
    for j in range(want.shape[1]):
        sign = np.sign(got[:, j] @ want[:, j])
        np.testing.assert_allclose(sign * got[:, j], want[:, j], rtol=1e-6, atol=1e-8)


def _biased_mmd2(a: np.ndarray, b: np.ndarray, sigma: float) -> float:
    def k(x, y):
        return np.exp(-cdist(x, y, "sqeuclidean") / (2 * sigma**2))

    return float(k(a, a).mean() + k(b, b).mean() - 2 * k(a, b).mean())


@pytest.fixture(scope="module")
def panels(run: SavedRun) -> list[AlignmentPanel]:
    return alignment_panels(run.embeddings)


@pytest.mark.slow
def test_every_window_is_drawn_unless_there_are_too_many(run: SavedRun, panels) -> None:
    emb = run.embeddings
    n_src, n_tgt = len(emb["inputs_source"]), len(emb["inputs_target"])
    for panel in panels:
        assert np.array_equal(panel.index_source, np.arange(n_src))
        assert np.array_equal(panel.index_target, np.arange(n_tgt))
    few = alignment_panels(emb, max_points=40)
    for panel in few:
        assert len(panel.source) == len(panel.target) == 40
        assert np.all(np.diff(panel.index_source) > 0)
        assert np.all(np.diff(panel.index_target) > 0)
        assert panel.index_source[-1] < n_src and panel.index_target[-1] < n_tgt
    assert np.array_equal(few[0].index_source, few[1].index_source)


@pytest.mark.slow
def test_pca_and_mmd_match_an_independent_computation(run: SavedRun) -> None:
    emb = run.embeddings
    before, after = alignment_panels(emb, max_points=300)

    for panel, key, standardise in ((before, "inputs", True), (after, "latents", False)):
        raw = np.concatenate(
            [emb[f"{key}_source"][panel.index_source], emb[f"{key}_target"][panel.index_target]]
        ).astype(np.float64)
        data = StandardScaler().fit_transform(raw) if standardise else raw
        pca = PCA(n_components=2, svd_solver="full").fit(data)
        np.testing.assert_allclose(panel.explained_variance_ratio, pca.explained_variance_ratio_)
        _same_up_to_sign(np.concatenate([panel.source, panel.target]), pca.transform(data))

        n = len(panel.source)
        sigma = float(np.median(pdist(data)))
        assert panel.sigma == pytest.approx(sigma, rel=1e-6)
        want = _biased_mmd2(data[:n], data[n:], sigma)
        assert panel.mmd2 == pytest.approx(want, rel=1e-6, abs=1e-12)


@pytest.mark.slow
def test_alignment_figure_shows_the_panel_numbers(panels) -> None:
    fig = plot_alignment(panels, source_name="ucat", target_name="microcat")
    axes = fig.axes
    assert len(axes) == 2
    for ax, panel, what in zip(axes, panels, ("standardised", "latents"), strict=True):
        evr = panel.explained_variance_ratio
        assert f"({100 * evr[0]:.1f} % of variance)" in ax.get_xlabel()
        assert f"({100 * evr[1]:.1f} % of variance)" in ax.get_ylabel()
        assert f"MMD² = {panel.mmd2:.4g}" in ax.get_title()
        assert what in ax.get_title()
        src, tgt = (c.get_offsets() for c in ax.collections)
        np.testing.assert_allclose(src, panel.source)
        np.testing.assert_allclose(tgt, panel.target)
        assert [t.get_text() for t in ax.get_legend().get_texts()] == ["ucat", "microcat"]


def test_moving_average_is_a_centred_mean_over_seconds() -> None:
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.05, 0.15, 120))
    t[60:] += 5.0
    y = rng.normal(size=(120, 3))
    got = moving_average(t, y, 0.7)
    want = np.stack([y[np.abs(t - ti) < 0.35].mean(axis=0) for ti in t])
    np.testing.assert_allclose(got, want)
    assert moving_average(t, y[:, 0], 0.7).shape == (120,)
    with pytest.raises(ValueError, match="must be positive"):
        moving_average(t, y, 0.0)


@pytest.mark.slow
def test_prediction_figure_draws_truth_raw_and_smoothed(run: SavedRun, truth) -> None:
    rid = run.recordings[0]
    t = run.time(rid)
    preds = {m: recs[rid] for m, recs in run.predictions.items()}
    assert list(preds) == list(MODELS)
    np.testing.assert_array_equal(run.truth(rid), truth[rid])
    fig = plot_predictions(rid, t, run.truth(rid), preds, window_s=1.5)
    axes = fig.axes[:3]
    assert [ax.get_ylabel() for ax in axes] == ["vx [m/s]", "vy [m/s]", "wz [rad/s]"]
    for j, ax in enumerate(axes):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_array_equal(lines["labels"].get_ydata(), truth[rid][:, j])
        for model, p in preds.items():
            np.testing.assert_allclose(lines[model].get_xdata(), t)
            np.testing.assert_allclose(lines[model].get_ydata(), moving_average(t, p[:, j], 1.5))
            raw = [ln for ln in ax.get_lines() if ln.get_label().startswith("_")]
            assert any(np.array_equal(ln.get_ydata(), p[:, j]) for ln in raw)
        assert len(ax.get_lines()) == 1 + 2 * len(preds)
    assert "1.5 s centred moving average" in fig.texts[0].get_text()

    shifted = truth[rid] + 1.0
    both = plot_predictions(rid, t, run.truth(rid), preds, true_velocity=shifted)
    for j, ax in enumerate(both.axes[:3]):
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        np.testing.assert_array_equal(lines["truth"].get_ydata(), shifted[:, j])
    assert "predicted vs labels and truth" in both.texts[0].get_text()

    bare = plot_predictions(rid, t, None, preds)
    assert "labels not saved" in bare.texts[0].get_text()
    assert all(ln.get_label() not in ("labels", "truth") for ln in bare.axes[0].get_lines())


def test_training_curves_use_log_scale_only_where_positive() -> None:
    histories = {
        TARGET_ONLY: {"mse": [0.9, 0.5, 0.2]},
        SOURCE_ONLY: {"mse": [1.0, 0.6, 0.3]},
        AUTOENCODER: {
            "recon": [1.0, 0.8, 0.7],
            "dyn": [0.3, 0.2, 0.1],
            "align": [0.05, -0.01, 0.02],
            "total": [1.2, 0.9, 0.8],
            "aligner_sigma": [2.0, 2.5, 3.0],
        },
    }
    fig = plot_training_curves(histories)
    ae, base, diag = fig.axes
    assert ae.get_yscale() == "linear"
    assert base.get_yscale() == "log"
    assert diag.get_yscale() == "log"
    ae_lines = {ln.get_label(): ln.get_ydata().tolist() for ln in ae.get_lines()}
    assert ae_lines == {k: v for k, v in histories[AUTOENCODER].items() if k != "aligner_sigma"}
    assert {ln.get_label() for ln in base.get_lines()} == {TARGET_ONLY, SOURCE_ONLY}
    assert [ln.get_ydata().tolist() for ln in diag.get_lines()] == [[2.0, 2.5, 3.0]]


@pytest.mark.slow
def test_error_bars_are_the_table(run: SavedRun) -> None:
    fig = plot_errors(run.table)
    assert len(fig.axes) == len(COMPONENTS)
    n = len(run.table)
    for ax, comp in zip(fig.axes, COMPONENTS, strict=True):
        heights = [p.get_height() for p in ax.patches]
        np.testing.assert_allclose(heights[:n], run.table[f"rmse_{comp}"])
        np.testing.assert_allclose(heights[n : 2 * n], run.table[f"mae_{comp}"])
        assert [t.get_text() for t in ax.get_xticklabels()] == list(run.table["model"])


@pytest.mark.slow
def test_the_saved_table_is_the_run_table(run: SavedRun, toy_results) -> None:
    pd.testing.assert_frame_equal(run.table, toy_results.table, check_dtype=False)
    for model, recs in toy_results.predictions.items():
        for rid, arr in recs.items():
            np.testing.assert_array_equal(run.predictions[model][rid], arr)
    assert run.histories == {k: h.losses for k, h in toy_results.histories.items()}
