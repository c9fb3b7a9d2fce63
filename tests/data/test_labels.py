"""Velocity labels from camera poses, against analytic trajectories."""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
import pandas as pd
import pytest

from dadyn.data.labels import labels_from_pose_table, labels_from_poses

RATE = 50.0
FPS = 30.0
SIGMA_POS = 0.002
SIGMA_YAW = math.radians(0.5)
WINDOW = 0.5
MAX_GAP = 0.25
DURATION = 60.0
TARGET_V = 0.01
TARGET_WZ = 0.03


@dataclass(frozen=True)
class Camera:
    """Noisy 30 fps camera poses on a 50 Hz grid, and where its long dropouts fell."""

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    long_gaps: list[tuple[float, float]]


def camera_poses(
    time: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    *,
    seed: int,
    dropout: float = 0.10,
    burst: tuple[float, float] = (0.2, 1.0),
    outliers: float = 0.015,
) -> Camera:
    """Sample a trajectory like U-CAT's camera does.

    Frames at 30 fps go to the nearest 50 Hz row and carry that row's pose plus Gaussian noise
    (σ 2 mm per axis, σ 0.5° in yaw; yaw wrapped to (−π, π]). Dropout bursts of 0.2–1 s start
    as a Poisson process whose rate makes ``dropout`` of the time dark. ``outliers`` of the
    remaining frames are flips: a 3–10 cm position jump in a random direction and a yaw jump of
    0.3–π rad. ``long_gaps`` are the (last frame before, first frame after) times of every
    dropout longer than ``MAX_GAP``.
    """
    rng = np.random.default_rng(seed)
    n = time.size
    rows = np.unique(np.round(np.arange(0.0, time[-1], 1.0 / FPS) * RATE).astype(int))
    rows = rows[rows < n]
    keep = np.ones(rows.size, dtype=bool)
    start = 0.0
    mean_burst = sum(burst) / 2
    while start < time[-1]:
        start += rng.exponential(mean_burst * (1 - dropout) / dropout)
        length = rng.uniform(*burst)
        keep &= ~((time[rows] >= start) & (time[rows] < start + length))
        start += length
    rows = rows[keep]
    steps = np.diff(time[rows])
    long_gaps = [
        (float(time[rows[k]]), float(time[rows[k + 1]])) for k in np.flatnonzero(steps > MAX_GAP)
    ]
    px, py, pyaw = (np.full(n, np.nan) for _ in range(3))
    px[rows] = x[rows] + rng.normal(0.0, SIGMA_POS, rows.size)
    py[rows] = y[rows] + rng.normal(0.0, SIGMA_POS, rows.size)
    pyaw[rows] = yaw[rows] + rng.normal(0.0, SIGMA_YAW, rows.size)
    flips = rows[rng.random(rows.size) < outliers]
    direction = rng.uniform(0.0, 2 * np.pi, flips.size)
    jump = rng.uniform(0.03, 0.10, flips.size)
    px[flips] += jump * np.cos(direction)
    py[flips] += jump * np.sin(direction)
    pyaw[flips] += rng.choice([-1.0, 1.0], flips.size) * rng.uniform(0.3, np.pi, flips.size)
    pyaw[rows] = np.angle(np.exp(1j * pyaw[rows]))
    return Camera(px, py, pyaw, long_gaps)


def slope_noise_floor(sigma: float) -> float:
    """Standard deviation of a least-squares slope through noisy camera frames.

    The Savitzky–Golay derivative at a window's centre equals the least-squares slope over the
    window. Through N = FPS·WINDOW = 15 frames spaced 1/FPS with independent noise σ it has
    standard deviation σ·FPS·√(12 / (N(N² − 1))): 3.6 mm/s for σ_pos = 2 mm and 0.016 rad/s
    for σ_yaw = 0.5°. The labels cannot do better without a longer window; the tests allow
    1.5 times this floor (the loss from interpolating frames onto the 50 Hz grid, from the
    frames dropped as outliers and from the RMSE of a 60 s run scattering by ±10 %), which is
    still well below the targets of 0.01 m/s and 0.03 rad/s.
    """
    n = FPS * WINDOW
    return sigma * FPS * math.sqrt(12.0 / (n * (n * n - 1.0)))


V_TOL = 1.5 * slope_noise_floor(SIGMA_POS)
WZ_TOL = 1.5 * slope_noise_floor(SIGMA_YAW)


def grid() -> np.ndarray:
    return np.arange(int(DURATION * RATE)) / RATE


def circle(t: np.ndarray, speed: float = 0.3, radius: float = 1.0) -> tuple[np.ndarray, ...]:
    rate = speed / radius
    heading = 0.4 + rate * t
    return (
        2.0 + radius * np.sin(heading),
        -1.0 - radius * np.cos(heading),
        heading,
        np.full_like(t, speed),
        np.zeros_like(t),
        np.full_like(t, rate),
    )


def line(
    t: np.ndarray, speed: float = 0.3, heading: float = 2.2, drift: float = 0.0
) -> tuple[np.ndarray, ...]:
    """Straight line with the body turned ``drift`` rad to the right of the path."""
    course = heading + drift
    return (
        0.5 + speed * np.cos(course) * t,
        1.5 + speed * np.sin(course) * t,
        np.full_like(t, heading),
        np.full_like(t, speed * math.cos(drift)),
        np.full_like(t, speed * math.sin(drift)),
        np.zeros_like(t),
    )


def spin(t: np.ndarray, rate: float = -0.8) -> tuple[np.ndarray, ...]:
    return (
        np.full_like(t, 0.7),
        np.full_like(t, -0.3),
        1.0 + rate * t,
        np.zeros_like(t),
        np.zeros_like(t),
        np.full_like(t, rate),
    )


CASES: dict[str, Callable[[np.ndarray], tuple[np.ndarray, ...]]] = {
    "circle": circle,
    "line": line,
    "crab": partial(line, drift=math.pi / 2),
    "oblique": partial(line, speed=0.25, drift=-0.6),
    "spin": spin,
}


def rmse(estimate: pd.Series, truth: np.ndarray) -> float:
    ok = estimate.notna().to_numpy()
    return float(np.sqrt(np.mean((estimate.to_numpy()[ok] - truth[ok]) ** 2)))


def test_tolerances_are_below_the_targets() -> None:
    assert V_TOL < 0.6 * TARGET_V
    assert WZ_TOL < 0.8 * TARGET_WZ


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("seed", [11, 12])
def test_noisy_labels_reach_the_noise_floor(case: str, seed: int) -> None:
    """RMSE on non-NaN rows stays within 1.5× the slope noise floor (see slope_noise_floor)."""
    t = grid()
    x, y, yaw, vx, vy, wz = CASES[case](t)
    cam = camera_poses(t, x, y, yaw, seed=seed)
    labels = labels_from_poses(t, cam.x, cam.y, cam.yaw)
    assert list(labels.columns) == ["vx", "vy", "wz"]
    assert len(labels) == t.size
    assert rmse(labels["vx"], vx) < V_TOL
    assert rmse(labels["vy"], vy) < V_TOL
    assert rmse(labels["wz"], wz) < WZ_TOL


def test_without_noise_the_labels_are_exact_up_to_the_filter_bias() -> None:
    """A quadratic Savitzky–Golay slope over ±h errs by x‴·h²/10 to leading order.

    On the circle x‴ = v·ω² (0.027 m/s³), so the bound is 0.17 mm/s, allowed 1.5 times;
    the straight tracks and the spin are linear in time and must come out exact.
    """
    t = grid()
    half = WINDOW / 2
    speed, rate = 0.3, 0.3
    bias = 1.5 * speed * rate**2 * half**2 / 10
    for case, make in CASES.items():
        x, y, yaw, vx, vy, wz = make(t)
        labels = labels_from_poses(t, x, y, np.angle(np.exp(1j * yaw)))
        assert labels.notna().to_numpy().mean() > 0.98, case
        allowed = bias if case == "circle" else 1e-9
        for name, truth in (("vx", vx), ("vy", vy)):
            error = np.nanmax(np.abs(labels[name].to_numpy() - truth))
            assert error < allowed, (case, name)
        assert np.nanmax(np.abs(labels["wz"].to_numpy() - wz)) < 1e-9, case


def expected_defined(
    t: np.ndarray, frames: np.ndarray, long_gaps: list[tuple[float, float]]
) -> np.ndarray:
    """The documented NaN rule, from the frames' own first/last times and long gaps."""
    half = round(WINDOW * RATE) // 2 / RATE
    first, last = t[frames][0], t[frames][-1]
    ok = (t - half >= first - 1e-9) & (t + half <= last + 1e-9)
    for before, after in long_gaps:
        ok &= ~((t + half > before + 1e-9) & (t - half < after - 1e-9))
    return ok


def test_the_fraction_of_labels_matches_the_dropouts() -> None:
    t = grid()
    x, y, yaw, *_ = circle(t)
    cam = camera_poses(t, x, y, yaw, seed=5)
    frames = np.flatnonzero(np.isfinite(cam.x))
    assert cam.long_gaps
    labels = labels_from_poses(t, cam.x, cam.y, cam.yaw)
    defined = labels["vx"].notna().to_numpy()
    predicted = expected_defined(t, frames, cam.long_gaps)
    assert 0.6 < defined.mean() < 0.95
    assert abs(defined.mean() - predicted.mean()) < 0.01
    assert not (defined & ~predicted).any()
    assert np.array_equal(defined, labels["wz"].notna().to_numpy())


def clean_line_frames(t: np.ndarray) -> tuple[np.ndarray, ...]:
    x, y, yaw, vx, *_ = line(t)
    rows = np.unique(np.round(np.arange(0.0, t[-1], 1.0 / FPS) * RATE).astype(int))
    frame = np.zeros(t.size, dtype=bool)
    frame[rows] = True
    return x, y, yaw, vx, frame


def test_a_long_gap_stays_nan_with_half_a_window_either_side() -> None:
    t = np.arange(500) / RATE
    x, y, yaw, vx, frame = clean_line_frames(t)
    frame &= ~((t > 3.0) & (t < 3.6))
    x, y, yaw = (np.where(frame, a, np.nan) for a in (x, y, yaw))
    before = t[frame][t[frame] <= 3.0][-1]
    after = t[frame][t[frame] >= 3.6][0]
    labels = labels_from_poses(t, x, y, yaw)
    half = 12 / RATE
    nan = labels["vx"].isna().to_numpy()
    inside = (t > before - half + 1e-9) & (t < after + half - 1e-9)
    edges = (t < t[frame][0] + half - 1e-9) | (t > t[frame][-1] - half + 1e-9)
    assert np.array_equal(nan, inside | edges)
    assert np.nanmax(np.abs(labels["vx"].to_numpy() - vx)) < 1e-9


def test_a_short_gap_is_bridged() -> None:
    t = np.arange(500) / RATE
    x, y, yaw, vx, frame = clean_line_frames(t)
    frame &= ~((t > 3.0) & (t < 3.2))
    before = t[frame][t[frame] <= 3.0][-1]
    after = t[frame][t[frame] >= 3.2][0]
    assert 0.2 < after - before <= MAX_GAP
    x, y, yaw = (np.where(frame, a, np.nan) for a in (x, y, yaw))
    labels = labels_from_poses(t, x, y, yaw)
    middle = (t > 1.0) & (t < 5.0)
    assert labels.loc[middle, "vx"].notna().all()
    assert np.nanmax(np.abs(labels["vx"].to_numpy() - vx)) < 1e-9
    narrow = labels_from_poses(t, x, y, yaw, max_gap=0.2)
    assert narrow.loc[(t > 3.0) & (t < 3.2), "vx"].isna().all()


def test_isolated_flips_do_not_reach_the_labels() -> None:
    t = np.arange(500) / RATE
    x, y, yaw, wx, vy, wz = circle(t)
    frame = np.zeros(t.size, dtype=bool)
    frame[np.unique(np.round(np.arange(0.0, t[-1], 1.0 / FPS) * RATE).astype(int))] = True
    x, y, yaw = (np.where(frame, a, np.nan) for a in (x, y, yaw))
    yaw = np.angle(np.exp(1j * yaw))
    rows = np.flatnonzero(frame)
    x[rows[40]] += 0.5
    y[rows[120]] -= 0.08
    yaw[rows[200]] = np.angle(np.exp(1j * (yaw[rows[200]] + math.pi)))
    x[rows[rows.size - 30]] += 0.05
    labels = labels_from_poses(t, x, y, yaw)
    assert labels["vx"].notna().mean() > 0.9
    assert np.nanmax(np.abs(labels["vx"].to_numpy() - wx)) < 1e-3
    assert np.nanmax(np.abs(labels["vy"].to_numpy() - vy)) < 1e-3
    assert np.nanmax(np.abs(labels["wz"].to_numpy() - wz)) < 1e-6


def test_series_index_is_kept() -> None:
    t = np.arange(200) / RATE
    x, y, yaw, *_ = line(t)
    index = pd.RangeIndex(1000, 1200)
    labels = labels_from_poses(pd.Series(t, index=index), x, y, yaw)
    assert labels.index.equals(index)


def test_length_mismatch() -> None:
    t = np.arange(100) / RATE
    with pytest.raises(
        ValueError,
        match=re.escape(
            "time, pose_x, pose_y and pose_yaw must have the same length, got 100, 100, 99 and 100"
        ),
    ):
        labels_from_poses(t, t, t[:-1], t)


def test_all_nan_poses() -> None:
    t = np.arange(100) / RATE
    nan = np.full(100, np.nan)
    with pytest.raises(
        ValueError,
        match=re.escape("no camera frames: pose_x, pose_y and pose_yaw are never all finite"),
    ):
        labels_from_poses(t, nan, nan, nan)
    with pytest.raises(ValueError, match=re.escape("no camera frames")):
        labels_from_poses(t, t, t, nan)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"median_window": 6}, "median_window must be an odd number of frames ≥ 1, got 6"),
        ({"median_window": 0}, "median_window must be an odd number of frames ≥ 1, got 0"),
        ({"smoothing_window": 0.0}, "smoothing_window must be positive, got 0.0"),
        ({"max_gap": -1.0}, "max_gap must be positive, got -1.0"),
        ({"outlier_threshold": float("nan")}, "outlier_threshold must be positive, got nan"),
    ],
)
def test_invalid_parameters(kwargs: dict[str, float], message: str) -> None:
    t = np.arange(100) / RATE
    with pytest.raises(ValueError, match=re.escape(message)):
        labels_from_poses(t, t, t, t, **kwargs)  # type: ignore[arg-type]


def test_bad_time() -> None:
    t = np.arange(100) / RATE
    back = t.copy()
    back[10] = back[9]
    with pytest.raises(
        ValueError,
        match=re.escape(
            f"time must increase strictly (row 10: {float(t[9])!r} after {float(t[9])!r})"
        ),
    ):
        labels_from_poses(back, t, t, t)
    holes = t.copy()
    holes[4] = np.nan
    with pytest.raises(ValueError, match=re.escape("time must be finite (row 4 is nan)")):
        labels_from_poses(holes, t, t, t)
    with pytest.raises(ValueError, match=re.escape("labels need at least 2 samples, got 1")):
        labels_from_poses(t[:1], t[:1], t[:1], t[:1])
    with pytest.raises(
        ValueError,
        match=re.escape(
            "time, pose_x, pose_y and pose_yaw must be 1-D, got shapes (100,), (100, 1), "
            "(100,), (100,)"
        ),
    ):
        labels_from_poses(t, t[:, None], t, t)


def test_few_frames_give_nan_labels_not_an_error() -> None:
    t = np.arange(100) / RATE
    x = np.full(100, np.nan)
    x[10:15] = 0.0
    labels = labels_from_poses(t, x, x, x)
    assert labels.isna().all().all()


def pose_table() -> pd.DataFrame:
    t = np.arange(400) / RATE
    x, y, yaw, *_ = circle(t)
    cam = camera_poses(t, x, y, yaw, seed=3)
    return pd.DataFrame(
        {"time": t, "pressure": 1e5, "pose_x": cam.x, "pose_y": cam.y, "pose_yaw": cam.yaw}
    )


def test_labels_from_pose_table_adds_labels_and_leaves_the_input_alone() -> None:
    table = pose_table()
    before = table.copy()
    result = labels_from_pose_table(table)
    pd.testing.assert_frame_equal(table, before)
    assert list(result.columns) == [*table.columns, "vx", "vy", "wz"]
    pd.testing.assert_frame_equal(result[table.columns], table)
    direct = labels_from_poses(table["time"], table["pose_x"], table["pose_y"], table["pose_yaw"])
    pd.testing.assert_frame_equal(result[["vx", "vy", "wz"]], direct)


def test_labels_from_pose_table_fills_all_nan_label_columns() -> None:
    table = pose_table()
    table["vx"] = np.nan
    assert labels_from_pose_table(table)["vx"].notna().any()


def test_labels_from_pose_table_refuses_to_replace_labels() -> None:
    table = pose_table()
    table["vx"] = np.nan
    table.loc[:9, "vx"] = 0.1
    table["wz"] = 0.2
    with pytest.raises(
        ValueError,
        match=re.escape(
            "the table already has labels (vx: 10 values, wz: 400 values); "
            "pass overwrite=True to replace them"
        ),
    ):
        labels_from_pose_table(table)
    replaced = labels_from_pose_table(table, overwrite=True)
    assert (replaced["wz"].dropna() != 0.2).all()


def test_labels_from_pose_table_needs_poses() -> None:
    table = pose_table().drop(columns=["pose_x", "pose_yaw"])
    with pytest.raises(
        ValueError,
        match=re.escape(
            "labels need columns time, pose_x, pose_y and pose_yaw; "
            "the table lacks 'pose_x', 'pose_yaw'"
        ),
    ):
        labels_from_pose_table(table)
