"""The run folder's figures, drawn with matplotlib's Agg backend from saved results.

Each figure has a function that computes what it draws (public, so tests can check the
numbers against an independent computation) and a ``plot_*`` function returning a
:class:`~matplotlib.figure.Figure` that no pyplot state refers to.
"""

from __future__ import annotations

import io
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch
from sklearn.decomposition import PCA
from sklearn.preprocessing import StandardScaler

from dadyn.evaluate import COMPONENTS
from dadyn.experiment import (
    AE_JOINT_HEAD,
    AE_SOURCE_HEAD,
    AUTOENCODER,
    JOINT_SUPERVISED,
    SOURCE_ONLY,
    TARGET_ONLY,
)
from dadyn.export.dead_reckoning import Track
from dadyn.stats import median_bandwidth, mmd2

UNITS: dict[str, str] = {"vx": "m/s", "vy": "m/s", "wz": "rad/s"}

MODEL_COLORS: dict[str, str] = {
    TARGET_ONLY: "tab:green",
    JOINT_SUPERVISED: "tab:purple",
    SOURCE_ONLY: "tab:red",
    AE_JOINT_HEAD: "tab:blue",
    AE_SOURCE_HEAD: "tab:orange",
}
"""A fixed colour per model of Table I, the same in every figure."""

_SPARE_COLORS = ("tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:gray")
SOURCE_COLOR = "tab:blue"
TARGET_COLOR = "tab:orange"


def model_color(model: str, models: Sequence[str] = ()) -> str:
    """The colour of ``model``; models outside Table I take spare colours in listed order."""
    if model in MODEL_COLORS:
        return MODEL_COLORS[model]
    others = [m for m in models if m not in MODEL_COLORS]
    k = others.index(model) if model in others else len(others)
    return _SPARE_COLORS[k % len(_SPARE_COLORS)]


def new_figure(width: float, height: float) -> Figure:
    """A figure on its own Agg canvas (no pyplot, no global backend switch)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def figure_bytes(fig: Figure, fmt: str, *, dpi: float = 110) -> bytes:
    """``fig`` rendered as ``fmt`` (``"png"`` or ``"svg"``), without time stamps."""
    metadata = {"Date": None} if fmt == "svg" else {"Software": None}
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, metadata=metadata)
    return buf.getvalue()


@dataclass(frozen=True)
class AlignmentPanel:
    """What one panel of the alignment figure draws.

    Attributes
    ----------
    label
        What the data are (``"input windows, standardised"``, ``"latents"``).
    index_source, index_target
        Rows of the saved arrays that are drawn (a seeded subsample when there are many).
    data_source, data_target
        The drawn data in full dimension (standardised inputs or raw latents): PCA and MMD
        are computed on them.
    source, target
        Their coordinates on the first two principal components (PCA fitted on both robots
        pooled).
    explained_variance_ratio
        Share of the pooled variance along PC1 and PC2.
    mmd2
        Biased MMD² between the robots' data, Gaussian kernel with σ by the median heuristic.
    sigma
        That σ.
    """

    label: str
    index_source: np.ndarray
    index_target: np.ndarray
    data_source: np.ndarray
    data_target: np.ndarray
    source: np.ndarray
    target: np.ndarray
    explained_variance_ratio: np.ndarray
    mmd2: float
    sigma: float


def subsample(n: int, max_points: int, *, seed: int = 0) -> np.ndarray:
    """Sorted row indices: all ``n`` rows, or ``max_points`` of them drawn without replacement."""
    if n <= max_points:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, size=max_points, replace=False))


def _pca_2d(x: np.ndarray) -> PCA:
    solver = "arpack" if min(x.shape) > 2 else "full"
    return PCA(n_components=2, svd_solver=solver, random_state=0).fit(x)


def domain_mmd(source: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Biased MMD² between two samples and the median-heuristic σ it used, in float64."""
    xs = torch.as_tensor(source, dtype=torch.float64)
    xt = torch.as_tensor(target, dtype=torch.float64)
    sigma = median_bandwidth(xs, xt)
    return float(mmd2(xs, xt, [sigma])), sigma


def alignment_panel(
    source: np.ndarray,
    target: np.ndarray,
    *,
    label: str,
    standardise: bool,
    index_source: np.ndarray | None = None,
    index_target: np.ndarray | None = None,
) -> AlignmentPanel:
    """PCA (fitted on both robots pooled) and MMD² of one representation of the test windows.

    Parameters
    ----------
    source, target
        One row per window (n × D and m × D).
    label
        What the rows are, for the title.
    standardise
        Scale each column to zero mean and unit variance over the pooled rows first.
    index_source, index_target
        The rows' indices into the saved arrays, kept for reference.
    """
    if source.ndim != 2 or target.ndim != 2 or source.shape[1] != target.shape[1]:
        raise ValueError(
            f"expected two (n, D) arrays of one D, got {source.shape} and {target.shape}"
        )
    if len(source) < 2 or len(target) < 2:
        raise ValueError("the alignment plot needs at least two windows per robot")
    pooled = np.concatenate([source, target]).astype(np.float64)
    if standardise:
        pooled = StandardScaler().fit_transform(pooled)
    n = len(source)
    pca = _pca_2d(pooled)
    coords = pca.transform(pooled)
    value, sigma = domain_mmd(pooled[:n], pooled[n:])
    return AlignmentPanel(
        label=label,
        index_source=np.arange(n) if index_source is None else index_source,
        index_target=np.arange(len(target)) if index_target is None else index_target,
        data_source=pooled[:n],
        data_target=pooled[n:],
        source=coords[:n],
        target=coords[n:],
        explained_variance_ratio=pca.explained_variance_ratio_.copy(),
        mmd2=value,
        sigma=sigma,
    )


def alignment_panels(
    embeddings: Mapping[str, np.ndarray], *, max_points: int = 1000, seed: int = 0
) -> list[AlignmentPanel]:
    """Before (standardised input windows) and after (latents) alignment, same windows; only
    the first when the run trained no autoencoder (no ``latents_*`` saved).

    At most ``max_points`` windows per robot are drawn (a seeded subsample), and PCA and MMD
    are computed on exactly those.
    """
    i_s = subsample(len(embeddings["inputs_source"]), max_points, seed=seed)
    i_t = subsample(len(embeddings["inputs_target"]), max_points, seed=seed + 1)
    panels = [
        ("inputs", "before alignment: input windows (standardised)", True),
        ("latents", "after alignment: encoder latents", False),
    ]
    return [
        alignment_panel(
            embeddings[f"{kind}_source"][i_s],
            embeddings[f"{kind}_target"][i_t],
            label=label,
            standardise=standardise,
            index_source=i_s,
            index_target=i_t,
        )
        for kind, label, standardise in panels
        if f"{kind}_source" in embeddings
    ]


def alignment_title(panel: AlignmentPanel) -> str:
    """The panel's title: what is drawn, and its MMD² with σ and sample sizes."""
    return (
        f"{panel.label}\nMMD² = {panel.mmd2:.4g} on the {panel.data_source.shape[1]}-D data\n"
        f"(σ = {panel.sigma:.3g} by the median heuristic; "
        f"{len(panel.source)} + {len(panel.target)} windows)"
    )


def plot_alignment(
    panels: Sequence[AlignmentPanel], *, source_name: str = "source", target_name: str = "target"
) -> Figure:
    """The robots' test windows on PCA's first two components, one panel per representation."""
    fig = new_figure(6.0 * len(panels), 5.4)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, p in zip(axes, panels, strict=True):
        kw = {"s": 7, "alpha": 0.45, "linewidths": 0, "rasterized": True}
        ax.scatter(p.source[:, 0], p.source[:, 1], color=SOURCE_COLOR, label=source_name, **kw)
        ax.scatter(p.target[:, 0], p.target[:, 1], color=TARGET_COLOR, label=target_name, **kw)
        evr = p.explained_variance_ratio
        ax.set_xlabel(f"PC1 ({100 * evr[0]:.1f} % of variance)")
        ax.set_ylabel(f"PC2 ({100 * evr[1]:.1f} % of variance)")
        ax.set_title(alignment_title(p), fontsize=9.5)
        ax.legend(loc="best", markerscale=2.5, framealpha=0.85)
        ax.grid(alpha=0.25)
    fig.suptitle("Test windows of both robots before and after alignment (PCA of both pooled)")
    return fig


def moving_average(t: np.ndarray, y: np.ndarray, window_s: float) -> np.ndarray:
    """Centred rolling mean of ``y`` over ``window_s`` seconds of ``t``.

    The window is in time, not in samples: across a gap in ``t`` it holds fewer samples.
    ``y`` is (N,) or (N, k); ``t`` must be increasing.
    """
    if window_s <= 0:
        raise ValueError(f"the moving-average window must be positive, got {window_s} s")
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or len(t) != len(y):
        raise ValueError(f"expected {len(y)} time stamps, got an array of shape {t.shape}")
    if np.any(np.diff(t) < 0):
        raise ValueError("time stamps must be increasing")
    index = pd.to_timedelta(t - (t[0] if len(t) else 0.0), unit="s")
    frame = pd.DataFrame(np.asarray(y, dtype=np.float64).reshape(len(t), -1), index=index)
    out = frame.rolling(pd.Timedelta(seconds=window_s), center=True, min_periods=1).mean()
    return out.to_numpy().reshape(np.shape(y))


def plot_predictions(
    recording: str,
    t: np.ndarray | None,
    truth: np.ndarray | None,
    predictions: Mapping[str, np.ndarray],
    *,
    window_s: float = 2.0,
    robot: str = "target",
    true_velocity: np.ndarray | None = None,
) -> Figure:
    """Predicted vx, vy and wz against the labels (``truth``, black) and, where recorded, the
    true velocity (grey, dashed) over time on one recording, three axes.

    Each model's raw prediction is drawn thin and translucent, its ``window_s`` centred
    moving average on top. Without time stamps the x-axis is the window index (and no
    smoothing); without labels only the predictions are drawn.
    """
    arrays = [*predictions.values(), *([] if truth is None else [truth])]
    n = len(arrays[0]) if arrays else 0
    timed = t is not None
    x = np.asarray(t, dtype=np.float64) if timed else np.arange(n, dtype=np.float64)
    fig = new_figure(11.0, 8.0)
    axes = fig.subplots(len(COMPONENTS), 1, sharex=True)
    models = list(predictions)
    for j, (ax, comp) in enumerate(zip(axes, COMPONENTS, strict=True)):
        if truth is not None:
            ax.plot(x, truth[:, j], color="black", lw=1.3, label="labels", zorder=3)
        if true_velocity is not None:
            ax.plot(x, true_velocity[:, j], color="0.45", lw=1.0, ls="--", label="truth", zorder=4)
        for model in models:
            y = predictions[model][:, j]
            color = model_color(model, models)
            ax.plot(x, y, color=color, lw=0.6, alpha=0.3, rasterized=True)
            smooth = moving_average(x, y, window_s) if timed else y
            ax.plot(x, smooth, color=color, lw=1.5, label=model)
        ax.set_ylabel(f"{comp} [{UNITS[comp]}]")
        ax.grid(alpha=0.25)
    axes[-1].set_xlabel("time [s]" if timed else "test window")
    axes[0].legend(ncol=3, fontsize=8.5, loc="upper right", framealpha=0.85)
    how = f"thin: raw, thick: {window_s:g} s centred moving average" if timed else "raw"
    note = "" if truth is not None else "; labels not saved in this run folder"
    against = "labels and truth" if true_velocity is not None else "labels"
    fig.suptitle(f"{robot}, test recording {recording}: predicted vs {against} ({how}{note})")
    return fig


def plot_trajectories(
    camera: np.ndarray,
    tracks: Mapping[str, Track],
    *,
    title: str,
    colors: Mapping[str, str] | None = None,
    dashed: Collection[str] = (),
) -> Figure:
    """Dead-reckoned tracks against the camera's ((N, 2) x, y [m], NaN where no pose; drawn
    as dots, so that its outliers stay single points), each labelled with its final and mean
    position error as % of the distance travelled.

    A track's colour is ``colors[name]`` where given, else its model colour; the tracks named
    in ``dashed`` (the fused ones) are dashed; the start (the first track's first point) is a
    black dot.
    """
    fig = new_figure(6.5, 5.5)
    ax = fig.add_subplot()
    ax.plot(camera[:, 0], camera[:, 1], ".", color="black", ms=1.5, label="camera", zorder=3)
    names = list(tracks)
    for name, track in tracks.items():
        color = (colors or {}).get(name) or model_color(name, names)
        ax.plot(
            track.estimate[:, 0],
            track.estimate[:, 1],
            color=color,
            lw=1.2,
            ls="--" if name in dashed else "-",
            label=f"{name}: final {track.final_error_pct:.1f} %, mean {track.mean_error_pct:.1f} %",
        )
    if tracks:
        ax.plot(*next(iter(tracks.values())).estimate[0], "ko", ms=4)
    ax.set(xlabel="x [m]", ylabel="y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.25)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7.5, framealpha=0.85)
    return fig


def _loss_axis(ax: Axes, series: Mapping[str, Sequence[float]], colors: Mapping[str, str]) -> None:
    values = np.concatenate([np.asarray(v, dtype=np.float64) for v in series.values()])
    for name, v in series.items():
        epochs = np.arange(1, len(v) + 1)
        marker = "o" if len(v) < 20 else None
        ax.plot(epochs, v, marker=marker, ms=3, lw=1.4, color=colors.get(name), label=name)
    finite = values[np.isfinite(values)]
    if finite.size and np.all(finite > 0):
        ax.set_yscale("log")
    ax.set_xlabel("epoch")
    ax.grid(alpha=0.25, which="both")
    ax.legend(fontsize=8.5)


_DIAGNOSTIC_LABELS = {"aligner_sigma": "σ (kernel bandwidth)"}


def plot_training_curves(histories: Mapping[str, Mapping[str, Sequence[float]]]) -> Figure:
    """Per-epoch loss terms: the autoencoder's, the baselines' MSE, the aligner's diagnostics.

    An axis is log-scaled when every value on it is positive.
    """
    ae_terms = {k: v for k, v in histories.get(AUTOENCODER, {}).items() if v}
    ae_losses = {k: v for k, v in ae_terms.items() if not k.startswith("aligner_")}
    diagnostics = {
        _DIAGNOSTIC_LABELS.get(k, k.removeprefix("aligner_")): v
        for k, v in ae_terms.items()
        if k not in ae_losses
    }
    baselines: dict[str, Sequence[float]] = {}
    for model, terms in histories.items():
        if model == AUTOENCODER:
            continue
        for term, v in terms.items():
            if v:
                baselines[model if len(terms) == 1 else f"{model}: {term}"] = v
    panels = [
        (title, series, colors)
        for title, series, colors in (
            ("autoencoder loss terms", ae_losses, {"total": "black"}),
            ("supervised baselines (MSE)", baselines, MODEL_COLORS),
            ("aligner diagnostics", diagnostics, {}),
        )
        if series
    ]
    fig = new_figure(5.0 * max(len(panels), 1), 4.2)
    if not panels:
        fig.text(0.5, 0.5, "no training history saved", ha="center", va="center")
        return fig
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    for ax, (title, series, colors) in zip(axes, panels, strict=True):
        _loss_axis(ax, series, colors)
        ax.set_title(title)
    fig.suptitle("Training curves (per-epoch mean over batches)")
    return fig


def error_bars(table: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Component → a frame indexed by model with its ``rmse`` and ``mae`` columns."""
    return {
        c: pd.DataFrame(
            {"rmse": table[f"rmse_{c}"].to_numpy(), "mae": table[f"mae_{c}"].to_numpy()},
            index=table["model"].astype(str).to_numpy(),
        )
        for c in COMPONENTS
    }


def plot_errors(table: pd.DataFrame) -> Figure:
    """RMSE (solid) and MAE (hatched) of vx, vy and wz per model, one axis per component."""
    bars = error_bars(table)
    models = list(table["model"].astype(str))
    fig = new_figure(13.0, 4.6)
    axes = fig.subplots(1, len(COMPONENTS))
    x = np.arange(len(models))
    width = 0.38
    for ax, (comp, frame) in zip(axes, bars.items(), strict=True):
        colors = [model_color(m, models) for m in models]
        ax.bar(x - width / 2, frame["rmse"], width, color=colors, edgecolor="black", lw=0.6)
        ax.bar(
            x + width / 2,
            frame["mae"],
            width,
            color=colors,
            alpha=0.45,
            hatch="///",
            edgecolor="black",
            lw=0.6,
        )
        ax.set_xticks(x, models, rotation=30, ha="right", fontsize=8.5)
        ax.set_ylabel(f"error [{UNITS[comp]}]")
        ax.set_title(comp)
        ax.grid(alpha=0.25, axis="y")
    axes[-1].legend(
        handles=[
            Patch(facecolor="lightgray", edgecolor="black", label="RMSE"),
            Patch(facecolor="lightgray", edgecolor="black", hatch="///", label="MAE"),
        ],
        loc="upper right",
    )
    fig.suptitle("Error per component on the target's test recordings (mean over recordings)")
    return fig
