"""CSV and Parquet logs → canonical recordings: units, resampling, labels, provenance, report."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from dadyn.data.io import read_recording
from dadyn.importers import ImportReport, import_log
from tests.importers.factory import LAB_MAPPING, TRUTH, G, lab_log, pressure, specific_force


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_lab_log_becomes_canonical(lab: Path, fmt: str) -> None:
    result = import_log(fmt, lab / f"lab.{fmt}", lab / "map.toml", lab / "out")  # type: ignore[arg-type]
    rec = read_recording(result.path)
    table = rec.table
    t = table["time"].to_numpy()
    assert len(table) == 1000
    np.testing.assert_allclose(t, np.arange(1000) / 50.0, atol=1e-9)
    inner = slice(20, -20)
    np.testing.assert_allclose(table["roll"][inner], TRUTH.roll(t)[inner], atol=1e-4)
    np.testing.assert_allclose(table["yaw"][inner], TRUTH.yaw(t)[inner], atol=1e-4)
    np.testing.assert_allclose(table["gyro_x"][inner], TRUTH.gyro(t)[inner, 0], atol=1e-3)
    np.testing.assert_allclose(
        table[["acc_x", "acc_y", "acc_z"]].to_numpy()[inner], TRUTH.acc(t)[inner], atol=1e-3
    )
    np.testing.assert_allclose(table["pressure"][inner], pressure(t)[inner], rtol=1e-7)
    fins = TRUTH.fins(t)
    for i in range(4):
        np.testing.assert_allclose(table[f"fin{i + 1}_amp"], fins[:, 2 * i], atol=1e-12)
        np.testing.assert_allclose(table[f"fin{i + 1}_offset"], fins[:, 2 * i + 1], atol=1e-12)
    assert (table["fin_freq"] == 1.5).all()

    rows = np.flatnonzero(np.isfinite(table["pose_x"].to_numpy()))
    frame_time = table["pose_x"].to_numpy()[rows] / 0.1
    np.testing.assert_allclose(frame_time, 0.03 * np.arange(667), atol=1e-9)
    assert np.abs(frame_time - t[rows]).max() <= 0.01 + 1e-9
    labelled = np.isfinite(table["vx"].to_numpy())
    assert labelled.mean() > 0.95
    vx = np.cos(0.02 * t) * 0.1 + np.sin(0.02 * t) * 0.05
    error = table["vx"].to_numpy()[labelled] - vx[labelled]
    assert np.abs(error).max() < 5e-3 and abs(error.mean()) < 2e-4
    np.testing.assert_allclose(table["wz"][labelled], 0.02, atol=1e-3)

    meta = rec.meta
    assert (meta.robot, meta.recording_id, meta.split, meta.sample_rate) == (
        "labbot",
        "lab",
        "train",
        50.0,
    )
    src = lab / f"lab.{fmt}"
    assert meta.provenance["source"] == str(src.resolve())
    assert meta.provenance["source_sha256"] == hashlib.sha256(src.read_bytes()).hexdigest()
    assert (
        meta.provenance["mapping_sha256"]
        == hashlib.sha256((lab / "map.toml").read_bytes()).hexdigest()
    )
    assert meta.provenance["time_origin"] == pytest.approx(5.0)


def test_the_report_counts_every_row(lab: Path) -> None:
    result = import_log("csv", lab / "lab.csv", lab / "map.toml", lab / "out")
    report = ImportReport.model_validate_json(result.report_path.read_text())
    assert report == result.report
    assert result.report_path == lab / "out" / "lab.import.json"
    assert (report.rows_in, report.rows_out, report.source_format) == (2000, 1000, "csv")
    by = {c.column: c for c in report.columns}
    for c in report.columns:
        assert c.exact + c.interpolated + c.filled + c.nan_out == report.rows_out, c.column
    assert (by["roll"].samples_in, by["roll"].dropped, by["roll"].exact) == (2000, 1, 1000)
    assert by["roll"].rate_in == pytest.approx(100.0)
    assert (by["pose_x"].kind, by["pose_x"].missing_in, by["pose_x"].exact) == ("frames", 1333, 667)
    assert by["vx"].kind == "derived" and by["vx"].source == "pose_x, pose_y, pose_yaw"
    assert by["fin1_amp"].kind == "hold" and by["fin1_amp"].source == "s1_amp [deg]"
    assert report.warnings == []


def test_sparse_columns_are_filled_and_counted(lab: Path) -> None:
    frame = lab_log()
    frame.loc[1::4, "depth_m"] = np.nan
    frame.loc[2::4, "depth_m"] = np.nan
    frame.to_csv(lab / "sparse.csv", index=False)
    result = import_log("csv", lab / "sparse.csv", lab / "map.toml", lab / "out")
    c = next(c for c in result.report.columns if c.column == "pressure")
    assert (c.missing_in, c.filled, c.exact) == (1000, 500, 500)
    assert c.exact + c.interpolated + c.filled + c.nan_out == 1000
    t = result.recording.table["time"].to_numpy()
    np.testing.assert_allclose(result.recording.table["pressure"], pressure(t), rtol=1e-6)


def test_body_frame_acceleration_with_gravity(lab: Path) -> None:
    frame = lab_log()
    t = np.arange(len(frame)) / 100.0
    force = specific_force(t) / G
    frame["ax"], frame["ay"], frame["az"] = force.T
    frame.to_parquet(lab / "imu.parquet", index=False)
    (lab / "body.toml").write_text(
        LAB_MAPPING + '\n[acceleration]\ngravity = "included"\nframe = "body"\n'
    )
    result = import_log("parquet", lab / "imu.parquet", lab / "body.toml", lab / "out")
    table = result.recording.table
    tt = table["time"].to_numpy()
    inner = slice(20, -20)
    np.testing.assert_allclose(
        table[["acc_x", "acc_y", "acc_z"]].to_numpy()[inner], TRUTH.acc(tt)[inner], atol=1e-4
    )


def test_no_overwrite_without_force(lab: Path) -> None:
    out = lab / "out"
    import_log("csv", lab / "lab.csv", lab / "map.toml", out)
    with pytest.raises(FileExistsError) as info:
        import_log("csv", lab / "lab.csv", lab / "map.toml", out)
    assert str(info.value) == (
        f"{out / 'lab.parquet'}, {out / 'lab.json'} and {out / 'lab.import.json'} already "
        "exist; pass --force to overwrite"
    )
    again = import_log(
        "csv", lab / "lab.csv", lab / "map.toml", out, force=True, split="test", table_format="csv"
    )
    assert again.path == out / "lab.csv"
    assert json.loads((out / "lab.json").read_text())["split"] == "test"


def test_a_constant_column_and_a_renamed_id(lab: Path) -> None:
    text = LAB_MAPPING.replace('fin_freq = "freq_hz"', "fin_freq = { value = 2.0 }")
    (lab / "const.toml").write_text(text)
    result = import_log(
        "csv", lab / "lab.csv", lab / "const.toml", lab / "out", recording_id="run-7"
    )
    assert result.path.name == "run-7.parquet"
    assert (result.recording.table["fin_freq"] == 2.0).all()
    c = next(c for c in result.report.columns if c.column == "fin_freq")
    assert (c.kind, c.source, c.exact) == ("constant", "= 2", 1000)
