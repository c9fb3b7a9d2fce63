"""The run report's dead reckoning: the tracks saved with the run, their errors, the figures."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.experiment import AE_JOINT_HEAD, AE_SOURCE_HEAD, SOURCE_ONLY, Results
from dadyn.export.dead_reckoning import dead_reckon, on_samples
from dadyn.report.render import dead_reckoning_table, render_report
from dadyn.report.saved import TRACKS_FILE, RunFolderError, SavedRun, load_run
from dadyn.report.tracks import TRUE_VELOCITY, label_free_rows, recording_tracks, run_tracks

CAMERA = (0, 2, 3)
"""Samples (modulo 5) with a camera pose: a 30 Hz camera at 50 Hz, never at a window end."""


def _straight_run(bias: float, *, n: int = 1001, stride: int = 5, first: int = 49) -> SavedRun:
    """A saved run of one recording along x at 0.2 m/s, heading 0, posed at :data:`CAMERA`,
    whose one row predicts ``bias`` × the speed at every ``stride``-th sample from ``first``."""
    t = np.arange(n) / 50.0
    posed = np.isin(np.arange(n) % 5, CAMERA)
    table = pd.DataFrame(
        {
            "time": t,
            "yaw": np.zeros(n),
            "pose_x": np.where(posed, 0.2 * t, np.nan),
            "pose_y": np.where(posed, 0.0, np.nan),
            "pose_yaw": np.where(posed, 0.0, np.nan),
        }
    )
    ends = np.arange(first, n, stride)
    pred = np.tile([0.2 * bias, 0.0, 0.0], (len(ends), 1))
    return SavedRun(
        path=Path("."),
        table=pd.DataFrame(),
        per_recording=pd.DataFrame(),
        histories={},
        predictions={SOURCE_ONLY: {"r": pred}},
        embeddings={"time/r": t[ends]},
        manifest={},
        tracks={"r": table},
    )


def test_a_speed_bias_of_ten_percent_is_ten_percent_of_the_distance_at_the_end() -> None:
    run = _straight_run(1.1)
    track = recording_tracks(run, "r").tracks[SOURCE_ONLY]
    # the first window end is sample 49; the first camera pose after it, sample 50
    start, end = 1.0, 20.0
    assert track.time[0] == start
    assert track.distance == pytest.approx(0.2 * (end - start), rel=1e-12)
    assert track.final_error_pct == pytest.approx(10.0, rel=1e-9)
    # the error, 0.02 m/s × (t − start), grows linearly from 0: over the posed samples its
    # mean is 10 % × their mean (t − start) / (end − start), about half the final one
    k = np.arange(50, 1001)
    posed = (k[np.isin(k % 5, CAMERA)] / 50.0 - start) / (end - start)
    assert track.mean_error_pct == pytest.approx(10.0 * posed.mean(), rel=1e-9)
    assert track.mean_error_pct == pytest.approx(5.0, abs=0.01)


def test_an_unbiased_speed_held_between_window_ends_follows_a_straight_line_exactly() -> None:
    track = recording_tracks(_straight_run(1.0), "r").tracks[SOURCE_ONLY]
    seen = np.isfinite(track.camera).all(axis=1)
    assert seen.sum() == 571
    np.testing.assert_allclose(track.estimate[seen], track.camera[seen], atol=1e-12)


def test_the_report_holds_each_prediction_until_the_next_window_end() -> None:
    time = np.arange(12) / 10.0
    at = time[[2, 7]]
    v = on_samples(time, at, np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]))
    assert np.isnan(v[:2]).all() and np.isnan(v[3:7]).all() and np.isnan(v[8:]).all()
    table = pd.DataFrame({"time": time, "yaw": 0.0, "pose_x": 0.0, "pose_y": 0.0, "pose_yaw": 0.0})
    x = dead_reckon(table, v).estimate[:, 0]
    # 1 m/s for the 5 steps of 0.1 s from sample 2 to 7, then 2 m/s to the end
    np.testing.assert_allclose(x, np.r_[np.arange(6) * 0.1, 0.5 + np.arange(1, 5) * 0.2])


def test_a_time_stamp_off_the_recording_is_refused() -> None:
    with pytest.raises(ValueError, match=r"time stamp 0\.25 s is not a sample of the recording"):
        on_samples(np.arange(5) / 10.0, np.array([0.2, 0.25]), np.zeros((2, 3)))
    with pytest.raises(ValueError, match="2 time stamps for 1 estimates"):
        on_samples(np.arange(5) / 10.0, np.array([0.2, 0.3]), np.zeros((1, 3)))


@pytest.mark.slow
def test_the_tracks_are_written_and_read_back(written_run: Path, toy_results: Results) -> None:
    saved = load_run(written_run).tracks
    assert toy_results.tracks and set(saved) == set(toy_results.tracks) == {"test-000", "test-001"}
    for rid, table in toy_results.tracks.items():
        assert list(saved[rid].columns) == list(table.columns)
        assert list(table.columns[:5]) == ["time", "yaw", "pose_x", "pose_y", "pose_yaw"]
        np.testing.assert_array_equal(saved[rid].to_numpy(), table.to_numpy())


@pytest.mark.slow
def test_the_true_velocity_integrated_follows_the_camera(written_run: Path) -> None:
    """The toy poses integrate the labels with the heading: the same velocity sampled at the
    run's window ends (every 5th sample, held) and the IMU heading (turned by a constant)
    must come back to the camera's track up to the hold's error."""
    for rec in run_tracks(load_run(written_run)):
        truth = rec.tracks[TRUE_VELOCITY]
        assert truth.distance > 1.0
        assert truth.final_error_pct < 1.0 and truth.mean_error_pct < 1.0
        models = [t for m, t in rec.tracks.items() if m != TRUE_VELOCITY]
        assert len(models) == 5
        assert max(t.mean_error_pct for t in models) > 5 * truth.mean_error_pct


@pytest.mark.slow
def test_the_report_draws_each_recording_and_tabulates_each_row(written_run: Path) -> None:
    run = load_run(written_run)
    assert label_free_rows(run) == [SOURCE_ONLY, AE_SOURCE_HEAD]
    md = (written_run / "report.md").read_text(encoding="utf-8")
    for rid in ("test-000", "test-001"):
        assert f"![Dead-reckoned trajectory, microcat test recording {rid}]" in md
        assert f"(plots/trajectory_{rid}.png)" in md
        assert (written_run / "plots" / f"trajectory_{rid}.svg").is_file()
    header, rows = dead_reckoning_table(run, run_tracks(run))
    assert header[2:] == [
        "test-000 final / mean %",
        "test-001 final / mean %",
        "mean final / mean %",
    ]
    labels = {r[0]: r[1] for r in rows}
    assert labels[SOURCE_ONLY] == labels[AE_SOURCE_HEAD] == "no"
    assert labels[AE_JOINT_HEAD] == "yes" and labels[TRUE_VELOCITY] == "—"
    tracks = {rec.recording: rec.tracks for rec in run_tracks(run)}
    row = next(r for r in rows if r[0] == AE_SOURCE_HEAD)
    t0, t1 = tracks["test-000"][AE_SOURCE_HEAD], tracks["test-001"][AE_SOURCE_HEAD]
    assert row[2] == f"{t0.final_error_pct:.1f} / {t0.mean_error_pct:.1f}"
    final = (t0.final_error_pct + t1.final_error_pct) / 2
    mean = (t0.mean_error_pct + t1.mean_error_pct) / 2
    assert row[4] == f"{final:.1f} / {mean:.1f}"
    section = md.split("### Dead reckoning\n", 1)[1].split("## Plots", 1)[0]
    assert f"| {AE_SOURCE_HEAD} | no | {row[2]} | {row[3]} | {row[4]} |" in section
    assert re.search(r"test-000 \d+\.\d m, test-001 \d+\.\d m", section)
    assert "<h3>Dead reckoning</h3>" in (written_run / "report.html").read_text(encoding="utf-8")


@pytest.mark.slow
def test_a_folder_without_tracks_still_renders_without_the_figure(run_copy: Path) -> None:
    (run_copy / TRACKS_FILE).unlink()
    render_report(run_copy)
    md = (run_copy / "report.md").read_text(encoding="utf-8")
    assert "Dead reckoning" not in md and "trajectory" not in md
    assert not list((run_copy / "plots").glob("trajectory_*"))
    assert (run_copy / "plots" / "errors.png").is_file()


@pytest.mark.slow
def test_a_tracks_file_without_the_heading_is_refused_with_the_key(run_copy: Path) -> None:
    with np.load(run_copy / TRACKS_FILE) as npz:
        kept = {k: npz[k] for k in npz.files if k != "yaw/test-001"}
    np.savez_compressed(run_copy / TRACKS_FILE, **kept)
    with pytest.raises(RunFolderError, match=r"tracks\.npz cannot be read: recording 'test-001' "
                       r"has no 'yaw'; write the run folder again"):  # fmt: skip
        load_run(run_copy)
