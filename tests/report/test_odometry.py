"""The run report's fused odometry: the fused rows, the NEES table, dead_reckoning.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.experiment import SOURCE_ONLY
from dadyn.odometry import OdometryConfig
from dadyn.report.odometry import (
    FUSED,
    fused_table_rows,
    nees_table,
    write_dead_reckoning,
)
from dadyn.report.render import dead_reckoning_table
from dadyn.report.saved import SavedRun
from dadyn.report.tracks import GYRO_ONLY, TRUE_VELOCITY, FusedTrackWarning, recording_tracks

CAMERA = (0, 2, 3)


def _run(bias: float, n: int = 1001) -> SavedRun:
    """One recording along x at 0.2 m/s, heading 0, with the filter's inputs and the true
    velocity; its one row predicts ``bias`` × the speed at every 5th sample from 49."""
    t = np.arange(n) / 50.0
    posed = np.isin(np.arange(n) % 5, CAMERA)
    table = pd.DataFrame(
        {
            "time": t,
            "yaw": np.zeros(n),
            "pose_x": np.where(posed, 0.2 * t, np.nan),
            "pose_y": np.where(posed, 0.0, np.nan),
            "pose_yaw": np.where(posed, 0.0, np.nan),
            "true_vx": np.full(n, 0.2),
            "true_vy": np.zeros(n),
            "true_wz": np.zeros(n),
            "gyro_z": np.zeros(n),
            "pressure": np.full(n, 101_325.0 + 4903.325),
        }
    )
    ends = np.arange(49, n, 5)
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


def test_a_speed_bias_fused_ends_where_the_integration_does() -> None:
    rec = recording_tracks(_run(1.1), "r", OdometryConfig())
    assert set(rec.fused) == {SOURCE_ONLY, TRUE_VELOCITY, GYRO_ONLY}
    fused, integrated = rec.fused[SOURCE_ONLY].track, rec.tracks[SOURCE_ONLY]
    # a constant 10 % speed error, no heading error: the filter cannot tell, both end 10 % off
    assert fused.final_error_pct == pytest.approx(integrated.final_error_pct, abs=0.05)
    assert fused.final_error_pct == pytest.approx(10.0, abs=0.1)
    assert rec.fused[TRUE_VELOCITY].track.final_error_pct < 0.01
    # the gyro alone holds the start: its error is the distance from the start
    assert rec.fused[GYRO_ONLY].track.final_error_pct == pytest.approx(100.0, rel=1e-3)
    assert 0 <= rec.fused[SOURCE_ONLY].nees_in_band <= 1


def test_without_the_filters_inputs_there_is_no_fused_track() -> None:
    run = _run(1.0)
    run.tracks["r"] = run.tracks["r"].drop(columns=["gyro_z"])
    rec = recording_tracks(run, "r", OdometryConfig())
    assert rec.fused == {} and SOURCE_ONLY in rec.tracks


def test_the_table_gains_a_fused_row_beside_each_integration() -> None:
    run = _run(1.1)
    tracks = [recording_tracks(run, "r", OdometryConfig(), [SOURCE_ONLY])]
    _, rows = dead_reckoning_table(run, tracks)
    names = [r[0] for r in rows]
    assert names == [
        SOURCE_ONLY,
        TRUE_VELOCITY,
        SOURCE_ONLY + FUSED,
        TRUE_VELOCITY + FUSED,
        GYRO_ONLY + FUSED,
    ]
    fused = tracks[0].fused[SOURCE_ONLY].track
    row = rows[names.index(SOURCE_ONLY + FUSED)]
    assert row[2] == f"{fused.final_error_pct:.1f} / {fused.mean_error_pct:.1f}"
    assert fused_table_rows(tracks, {})[0][0] == SOURCE_ONLY + FUSED
    n_header, n_rows = nees_table(tracks)
    assert n_header == ["Fused track", "r NEES in band %"]
    assert n_rows[0] == [
        SOURCE_ONLY + FUSED,
        f"{100 * tracks[0].fused[SOURCE_ONLY].nees_in_band:.0f}",
    ]


def test_dead_reckoning_json(tmp_path: Path) -> None:
    run = _run(1.1)
    tracks = [recording_tracks(run, "r", OdometryConfig(), [SOURCE_ONLY])]
    path = write_dead_reckoning(tmp_path, tracks, [SOURCE_ONLY], OdometryConfig())
    assert path == tmp_path / "dead_reckoning.json"
    got = json.loads(path.read_text())
    rec = tracks[0]
    entry = got["rows"][SOURCE_ONLY]["recordings"]["r"]
    assert entry["integrated"]["final_pct"] == round(rec.tracks[SOURCE_ONLY].final_error_pct, 4)
    assert entry["fused"]["mean_pct"] == round(rec.fused[SOURCE_ONLY].track.mean_error_pct, 4)
    assert entry["fused"]["nees_in_band"] == round(rec.fused[SOURCE_ONLY].nees_in_band, 4)
    assert got["rows"][SOURCE_ONLY]["label_free"] is True
    assert got["rows"][GYRO_ONLY]["label_free"] is None
    assert set(got["summary"][SOURCE_ONLY]) == {"integrated", "fused"}
    assert set(got["summary"][GYRO_ONLY]) == {"fused"}
    assert got["summary"][SOURCE_ONLY]["fused"]["final_pct"] == entry["fused"]["final_pct"]
    assert got["filter"]["velocity_std"] == OdometryConfig().velocity_std


def test_a_rows_saved_std_is_its_variance_in_the_filter() -> None:
    run = _run(1.1)
    plain = recording_tracks(run, "r", OdometryConfig(), [SOURCE_ONLY]).fused[SOURCE_ONLY]
    n_ends = len(run.predictions[SOURCE_ONLY]["r"])
    run.stds = {SOURCE_ONLY: {"r": np.full((n_ends, 3), 1e-3)}}
    sure = recording_tracks(run, "r", OdometryConfig(), [SOURCE_ONLY]).fused[SOURCE_ONLY]
    var = lambda res: res.fused.covariance[-1, 0, 0]  # noqa: E731
    # a 1 mm/s std instead of the fixed 30 mm/s: the same track, a smaller covariance
    assert var(sure) < var(plain)
    assert sure.track.final_error_pct == pytest.approx(plain.track.final_error_pct, abs=0.05)
    run.stds = {SOURCE_ONLY: {"r": np.zeros((n_ends, 3))}}
    with pytest.warns(FusedTrackWarning, match=r"r \(source-only\): column 'vx_var', row 49"):
        refused = recording_tracks(run, "r", OdometryConfig(), [SOURCE_ONLY])
    assert SOURCE_ONLY not in refused.fused and SOURCE_ONLY in refused.tracks
