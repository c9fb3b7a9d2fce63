"""Resampling: linear for sensors, hold for commands, frames on their nearest row; counted."""

from __future__ import annotations

import numpy as np
import pytest

from dadyn.importers.resample import hold, linear, make_grid, place_frames
from dadyn.sim.sensors import camera_rows


def _total(c) -> int:
    return c.exact + c.interpolated + c.filled + c.nan


def test_linear_interpolates_and_counts() -> None:
    t = np.arange(11) * 0.1
    v = 2.0 * t + 1.0
    v[4:6] = np.nan
    grid = make_grid(0.0, 1.0, 20.0)
    out, counts, gaps = linear(t, v, grid, max_gap=0.5, rate=20.0, anti_alias=False)
    np.testing.assert_allclose(out, 2.0 * grid + 1.0, atol=1e-12)
    assert (counts.exact, counts.filled, counts.nan, counts.dropped) == (9, 5, 0, 0)
    assert counts.interpolated == 7 and _total(counts) == grid.size
    assert gaps == []


def test_linear_reports_gaps_and_leaves_label_gaps_nan() -> None:
    t = np.r_[np.arange(5) * 0.1, 1.0 + np.arange(5) * 0.1]
    v = np.ones(t.size)
    grid = make_grid(0.0, 1.4, 10.0)
    out, counts, gaps = linear(t, v, grid, max_gap=0.25, rate=10.0, anti_alias=False)
    assert [(g.a, g.b, round(g.seconds, 6)) for g in gaps] == [(4, 5, 0.6)]
    assert np.isfinite(out).all() and counts.filled == 5
    labels, lcounts, _ = linear(
        t, v, grid, max_gap=0.25, rate=10.0, anti_alias=False, nan_over_gaps=True
    )
    assert np.flatnonzero(np.isnan(labels)).tolist() == [5, 6, 7, 8, 9]
    assert lcounts.nan == 5 and _total(lcounts) == grid.size


def test_downsampling_low_passes_instead_of_aliasing() -> None:
    t = np.arange(4000) / 200.0
    slow, fast = np.sin(2 * np.pi * 0.5 * t), 0.5 * np.sin(2 * np.pi * 45.0 * t)
    grid = make_grid(0.0, t[-1], 50.0)
    out, counts, _ = linear(t, slow + fast, grid, max_gap=1.0, rate=50.0)
    inner = slice(50, -50)
    np.testing.assert_allclose(out[inner], np.sin(2 * np.pi * 0.5 * grid)[inner], atol=2e-3)
    raw, _, _ = linear(t, slow + fast, grid, max_gap=1.0, rate=50.0, anti_alias=False)
    assert np.abs(raw - np.sin(2 * np.pi * 0.5 * grid))[inner].max() > 0.3
    assert counts.exact == grid.size


def test_hold_keeps_the_latest_command() -> None:
    t = np.array([0.0, 0.35, 0.5, 0.7, 1.2])
    v = np.array([1.0, 2.0, np.nan, 3.0, 4.0])
    grid = make_grid(0.1, 1.0, 10.0)
    out, counts = hold(t, v, grid)
    np.testing.assert_array_equal(out, [1, 1, 1, 2, 2, 2, 3, 3, 3, 3])
    assert (counts.exact, counts.filled, counts.nan) == (1, 2, 0)
    assert counts.interpolated == 7
    assert counts.dropped == 1


def test_frames_land_on_the_nearest_row_like_the_simulator() -> None:
    rate, camera = 50.0, 30.0
    grid = make_grid(0.0, 2.0, rate)
    rows = camera_rows(grid.size, rate, camera)
    t = np.arange(rows.size) / camera
    frames = np.column_stack([t, 2 * t, 3 * t])
    out, counts, incomplete = place_frames(t, frames, grid, rate)
    assert np.flatnonzero(np.isfinite(out[:, 0])).tolist() == rows.tolist()
    np.testing.assert_array_equal(out[rows], frames)
    assert (counts.exact, counts.nan, counts.dropped, incomplete) == (
        rows.size,
        grid.size - rows.size,
        0,
        0,
    )


def test_frames_never_bridge_gaps_and_collisions_keep_the_nearest() -> None:
    grid = make_grid(0.0, 1.0, 10.0)
    t = np.array([0.0, 0.01, 0.29, 0.6, 0.62, 5.0])
    frames = np.column_stack([np.arange(6.0), np.arange(6.0), np.arange(6.0)])
    frames[3, 2] = np.nan
    out, counts, incomplete = place_frames(t, frames, grid, 10.0)
    assert np.flatnonzero(np.isfinite(out[:, 0])).tolist() == [0, 3, 6]
    assert out[[0, 3, 6], 0].tolist() == [0.0, 2.0, 4.0]
    assert incomplete == 1
    assert counts.dropped == 3 and counts.exact == 3


@pytest.mark.parametrize(("start", "end", "n"), [(0.0, 1.0, 51), (0.3, 0.3, 1), (0.0, 0.999, 50)])
def test_grid(start: float, end: float, n: int) -> None:
    grid = make_grid(start, end, 50.0)
    assert grid.size == n and grid[0] == start
