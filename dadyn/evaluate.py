"""Metrics: RMSE and MAE of vx, vy and wz per target test recording, against every yardstick.

A yardstick is what a prediction is scored against: ``labels`` (the recordings' ``vx, vy, wz``,
camera-derived on the built-in robots: what the paper scores against), ``clean`` (the labels
a perfect camera would give, ``clean_*``) and ``truth`` (the true velocity, ``true_*``). The
label columns are ``rmse_vx``, ``mae_vx``, ...; the others carry the yardstick's prefix
(``rmse_clean_vx``, ``rmse_true_vx``). Every yardstick is scored on the same windows, the
labelled ones, so that their differences are the labels' part of an error.

A row that gives a predictive standard deviation is also scored on its intervals, against
every yardstick: the Gaussian NLL (``nll_vx``, ``nll_true_vx``, ...) and the empirical
coverage of its central 50, 90 and 95 % Gaussian intervals (``cover90_vx``, ...,
:func:`interval_columns`); a row without one leaves those columns NaN.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Literal, get_args

import numpy as np
import pandas as pd
from scipy.stats import norm
from sklearn.metrics import mean_absolute_error, root_mean_squared_error

from dadyn.data.windows import WindowSet
from dadyn.errors import DadynError

COMPONENTS: tuple[str, ...] = ("vx", "vy", "wz")

Yardstick = Literal["labels", "clean", "truth"]
YARDSTICKS: tuple[str, ...] = get_args(Yardstick)
"""The yardsticks, the paper's first."""

_PREFIX: dict[str, str] = {"labels": "", "clean": "clean_", "truth": "true_"}
"""A yardstick → its columns' prefix; ``clean`` and ``truth`` are also the keys of
:attr:`WindowSet.references` (:data:`~dadyn.data.schema.REFERENCE_COLUMNS`)."""


def check_yardstick(yardstick: str) -> str:
    """``yardstick`` if it is one; a one-line error naming the choices otherwise."""
    if yardstick not in _PREFIX:
        raise DadynError(
            f"unknown yardstick {yardstick!r}: score against one of {', '.join(YARDSTICKS)}"
        )
    return yardstick


def metric_name(metric: str, component: str, yardstick: str = "labels") -> str:
    """The column of one metric of one component against ``yardstick`` (``rmse_true_vx``)."""
    return f"{metric}_{_PREFIX[check_yardstick(yardstick)]}{component}"


def metric_columns(yardstick: str = "labels") -> list[str]:
    """The RMSE and MAE columns of one yardstick, per component."""
    prefix = _PREFIX[check_yardstick(yardstick)]
    return [f"{m}_{prefix}{c}" for c in COMPONENTS for m in ("rmse", "mae")]


METRIC_COLUMNS: list[str] = metric_columns("labels")
"""The columns scored against the labels."""
ALL_METRIC_COLUMNS: list[str] = [c for y in YARDSTICKS for c in metric_columns(y)]
"""Every yardstick's columns, the labels' first."""


INTERVAL_LEVELS: tuple[float, ...] = (0.5, 0.9, 0.95)
"""The central interval levels whose empirical coverage is scored."""


def _cover(level: float) -> str:
    return f"cover{round(level * 100):d}"


def interval_columns(yardstick: str = "labels") -> list[str]:
    """The NLL and interval-coverage columns of one yardstick, per component."""
    prefix = _PREFIX[check_yardstick(yardstick)]
    names = ["nll", *(_cover(p) for p in INTERVAL_LEVELS)]
    return [f"{m}_{prefix}{c}" for c in COMPONENTS for m in names]


ALL_INTERVAL_COLUMNS: list[str] = [c for y in YARDSTICKS for c in interval_columns(y)]
"""Every yardstick's interval columns, the labels' first."""


def present_interval_columns(frame: pd.DataFrame) -> list[str]:
    """The interval columns ``frame`` holds, in :data:`ALL_INTERVAL_COLUMNS` order."""
    return [c for c in ALL_INTERVAL_COLUMNS if c in frame.columns]


def check_std(std: np.ndarray, what: str) -> np.ndarray:
    """``std`` if every value it gives is finite and positive (a component left NaN
    everywhere is one the row gives no variance for); else a one-line error naming ``what``.

    Raises
    ------
    DadynError
        Some standard deviation is zero, negative, infinite, or NaN beside finite values.
    """
    std = np.asarray(std, dtype=np.float64)
    for j, c in enumerate(COMPONENTS):
        col = std[:, j]
        if np.isnan(col).all():
            continue
        bad = ~(np.isfinite(col) & (col > 0))
        if bad.any():
            raise DadynError(
                f"{what}: std_{c} has {int(bad.sum())} of {len(col)} values that are not finite "
                f"and positive (first {col[bad][0]!r}); a variance must be finite and positive"
            )
    return std


def component_intervals(
    y_true: np.ndarray, y_pred: np.ndarray, std: np.ndarray | None, prefix: str = ""
) -> dict[str, float]:
    """Gaussian NLL (mean per window, nats) and the fraction of windows inside each central
    interval ``y_pred ± z_{(1+p)/2} std`` per component, over the rows where the reference is
    known; all NaN without ``std`` or where ``std`` is NaN."""
    out: dict[str, float] = {}
    for j, c in enumerate(COMPONENTS):
        ok = np.isfinite(y_true[:, j])
        names = [f"nll_{prefix}{c}", *(f"{_cover(p)}_{prefix}{c}" for p in INTERVAL_LEVELS)]
        if std is None or not ok.any() or np.isnan(std[:, j]).all():
            out |= dict.fromkeys(names, float("nan"))
            continue
        err = y_true[ok, j].astype(np.float64) - y_pred[ok, j]
        sd = std[ok, j].astype(np.float64)
        out[names[0]] = float(-norm.logpdf(err, scale=sd).mean())
        for name, p in zip(names[1:], INTERVAL_LEVELS, strict=True):
            out[name] = float(np.mean(np.abs(err) <= norm.ppf(0.5 + p / 2) * sd))
    return out


def present_metric_columns(frame: pd.DataFrame) -> list[str]:
    """The metric columns ``frame`` holds, in :data:`ALL_METRIC_COLUMNS` order."""
    return [c for c in ALL_METRIC_COLUMNS if c in frame.columns]


def yardsticks_of(frame: pd.DataFrame, suffix: str = "") -> list[str]:
    """The yardsticks ``frame`` was scored against (all of a yardstick's columns present, each
    ending in ``suffix``, e.g. ``_mean`` in a comparison's table)."""
    have = set(frame.columns)
    return [y for y in YARDSTICKS if {c + suffix for c in metric_columns(y)} <= have]


def require_yardstick(scored: Sequence[str], yardstick: str, *, what: str = "the results") -> str:
    """``yardstick`` if it is among the ``scored`` ones; else a one-line error naming the
    columns the target's test recordings lack and the yardsticks there are.

    Raises
    ------
    DadynError
        ``yardstick`` is unknown or was not scored.
    """
    if check_yardstick(yardstick) in scored:
        return yardstick
    cols = ", ".join(f"{_PREFIX[yardstick]}{c}" for c in COMPONENTS)
    raise DadynError(
        f"{what} hold no score against the {yardstick}: the target's test recordings have no "
        f"{cols} columns; score against " + " or ".join(repr(y) for y in scored)
    )


def component_metrics(y_true: np.ndarray, y_pred: np.ndarray, prefix: str = "") -> dict[str, float]:
    """RMSE and MAE of each component over the rows where the reference is known.

    A component the prediction leaves NaN everywhere (a row that gives only wz) scores NaN;
    one known nowhere in ``y_true`` scores NaN too.
    """
    if y_true.shape != y_pred.shape or y_true.ndim != 2 or y_true.shape[1] != len(COMPONENTS):
        raise ValueError(f"expected two (N, 3) arrays, got {y_true.shape} and {y_pred.shape}")
    out: dict[str, float] = {}
    for j, c in enumerate(COMPONENTS):
        ok = np.isfinite(y_true[:, j])
        pred = y_pred[ok, j]
        if not ok.any() or np.isnan(y_pred[:, j]).all():
            rmse = mae = float("nan")
        elif not np.isfinite(pred).all():
            raise ValueError(f"{c}: {int((~np.isfinite(pred)).sum())} predictions are not finite")
        else:
            rmse = float(root_mean_squared_error(y_true[ok, j], pred))
            mae = float(mean_absolute_error(y_true[ok, j], pred))
        out[f"rmse_{prefix}{c}"], out[f"mae_{prefix}{c}"] = rmse, mae
    return {k: out[k] for k in (f"{m}_{prefix}{c}" for c in COMPONENTS for m in ("rmse", "mae"))}


def _references(test: WindowSet) -> list[str]:
    return [y for y in YARDSTICKS if y != "labels" and y in test.references]


def evaluate_recordings(
    model: str,
    predict: Callable[[WindowSet], np.ndarray],
    test: WindowSet,
    predict_std: Callable[[WindowSet], np.ndarray] | None = None,
) -> pd.DataFrame:
    """One row of metrics per test recording for ``model`` (labelled windows only), against
    the labels and against every other yardstick the test set carries (NaN on a recording
    that lacks it); with ``predict_std`` its interval columns too (:func:`check_std`)."""
    rows = []
    others = _references(test)
    for rid, windows in test.labelled().by_recording().items():
        y = windows.y().numpy()
        pred = predict(windows)
        std = None if predict_std is None else check_std(predict_std(windows), model)
        row: dict[str, object] = {"model": model, "recording": rid}
        row |= component_metrics(y, pred)
        for name in others:
            row |= component_metrics(windows.reference(name).numpy(), pred, _PREFIX[name])
        if std is not None:
            row |= component_intervals(y, pred, std)
            for name in others:
                ref = windows.reference(name).numpy()
                row |= component_intervals(ref, pred, std, _PREFIX[name])
        rows.append(row)
    if not rows:
        raise ValueError(f"{model}: the test recordings hold no labelled window")
    return pd.DataFrame(rows)


def scored_recordings(per_recording: pd.DataFrame) -> dict[str, int]:
    """Per yardstick, how many of the first model's test recordings it scored (a yardstick
    counts on a recording where any component has a score)."""
    first = per_recording[per_recording["model"] == per_recording["model"].iloc[0]]
    return {
        y: int(first[[f"rmse_{_PREFIX[y]}{c}" for c in COMPONENTS]].notna().any(axis=1).sum())
        for y in yardsticks_of(per_recording)
    }


def average_over_recordings(
    per_recording: pd.DataFrame, columns: Sequence[str] | None = None
) -> pd.DataFrame:
    """The mean of each metric over recordings, per model, in first-seen model order; a
    recording without a yardstick's score is left out of that yardstick's mean."""
    if columns is None:
        columns = present_metric_columns(per_recording) + present_interval_columns(per_recording)
    columns = list(columns)
    order = list(dict.fromkeys(per_recording["model"]))
    mean = per_recording.groupby("model", sort=False)[columns].mean()
    return mean.loc[order].reset_index()


def label_noise_floor(test: WindowSet) -> dict[str, dict[str, float]]:
    """How far the labels are from every other yardstick the windows carry: the RMSE and MAE
    of labels against it per component on the labelled windows, averaged over recordings as
    the table is (keys ``rmse_vx``, ...). No estimate scored against that yardstick can be
    told apart from one this close to the labels."""
    out: dict[str, dict[str, float]] = {}
    for name in _references(test):
        per = [
            component_metrics(ws.reference(name).numpy(), ws.y().numpy())
            for ws in test.labelled().by_recording().values()
        ]
        out[name] = (
            {k: float(np.nanmean([p[k] for p in per])) for k in METRIC_COLUMNS} if per else {}
        )
    return out
