"""``dadyn import csv|parquet|rosbag``: the report as a table, errors as one clear line each."""

from __future__ import annotations

import json
from io import StringIO
from pathlib import Path

import numpy as np
import pandas as pd
from rich.console import Console
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.cli.imports import print_report
from dadyn.importers import ImportReport, import_log
from tests.importers.factory import BAG_MAPPING, BagSpec, lab_log, write_bag

runner = CliRunner()
ENV = {"COLUMNS": "200"}


def test_import_csv_prints_the_report(lab: Path) -> None:
    out = lab / "labs" / "labbot"
    args = ["import", "csv", str(lab / "lab.csv"), "--mapping", str(lab / "map.toml")]
    res = runner.invoke(app, [*args, "--out", str(out), "--split", "val"], env=ENV)
    assert res.exit_code == 0, res.output
    assert "lab: 2000 rows in, 1000 rows out at 50 Hz" in res.stdout
    line = next(ln for ln in res.stdout.splitlines() if "pose_x" in ln and "cam_x" in ln)
    assert [cell.strip() for cell in line.split("│")[1:-1]] == [
        "pose_x", "cam_x", "frames", "33.33", "2000", "1333", "0", "667", "0", "0", "333",
    ]  # fmt: skip
    assert f"wrote {out / 'lab.parquet'} (robot labbot, split val)" in res.stdout
    assert json.loads((out / "lab.json").read_text())["split"] == "val"
    assert json.loads((out / "lab.import.json").read_text())["rows_out"] == 1000

    again = runner.invoke(app, [*args, "--out", str(out)], env=ENV)
    assert again.exit_code == 1
    assert again.stderr.strip() == (
        f"error: {out / 'lab.parquet'}, {out / 'lab.json'} and {out / 'lab.import.json'} "
        "already exist; pass --force to overwrite"
    )
    forced = runner.invoke(app, [*args, "--out", str(out), "--force", "--robot", "b2"], env=ENV)
    assert forced.exit_code == 0, forced.output
    assert json.loads((out / "lab.json").read_text())["robot"] == "b2"


def test_import_parquet_warns_on_stderr(lab: Path) -> None:
    frame = lab_log()
    frame.loc[100:450, "gy"] = 1.5
    frame.to_parquet(lab / "stuck.parquet", index=False)
    res = runner.invoke(
        app,
        ["import", "parquet", str(lab / "stuck.parquet"), "--mapping", str(lab / "map.toml"),
         "--out", str(lab / "out"), "--recording-id", "run-3", "--format", "csv"],
        env=ENV,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert res.stderr.strip() == (
        "warning: column 'gy': gyro_y is stuck at 0.0261799 for 3.5 s at rows 100–450"
    )
    assert (lab / "out" / "run-3.csv").is_file()


def test_import_errors_exit_1(lab: Path) -> None:
    (lab / "bad.toml").write_text("sample_rate = 50\n[columns]\nroll = { frm = 'x' }\n")
    res = runner.invoke(
        app,
        ["import", "csv", str(lab / "lab.csv"), "--mapping", str(lab / "bad.toml"),
         "--out", str(lab / "out")],
    )  # fmt: skip
    assert res.exit_code == 1
    assert res.stderr.splitlines()[0] == (
        f"error: {lab / 'bad.toml'}: columns.roll.frm: Extra inputs are not permitted (did you "
        "mean 'from'?)"
    )
    assert not (lab / "out").exists()


def test_import_rosbag(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "run1", 2, BagSpec(seconds=4.0))
    (tmp_path / "m.toml").write_text(BAG_MAPPING)
    res = runner.invoke(
        app,
        ["import", "rosbag", str(bag), "--mapping", str(tmp_path / "m.toml"),
         "--out", str(tmp_path / "out"), "--split", "test"],
        env=ENV,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "run1: 620 rows in, 198 rows out at 50 Hz" in res.stdout
    meta = json.loads((tmp_path / "out" / "run1.json").read_text())
    assert (meta["robot"], meta["split"], meta["provenance"]["source_format"]) == (
        "bagbot",
        "test",
        "rosbag2",
    )
    assert np.isfinite(meta["provenance"]["time_origin"])


def _printed(report: ImportReport, width: int) -> list[str]:
    out = StringIO()
    print_report(report, Console(width=width, file=out))
    return out.getvalue().splitlines()


def test_the_report_is_compact_on_80_columns_and_full_on_200(lab: Path) -> None:
    report = import_log("csv", lab / "lab.csv", lab / "map.toml", lab / "out").report
    narrow = _printed(report, 80)
    assert max(len(line) for line in narrow) <= 80
    assert narrow[:2] == [
        "lab: 2000 rows in, 1000 rows out at 50 Hz",
        "column       kind          in missing  filled NaN out  source",
    ]
    rows = {line.split()[0]: line.split() for line in narrow[2:]}
    assert rows.keys() == {c.column for c in report.columns}
    assert rows["pose_x"] == ["pose_x", "frames", "2000", "1333", "0", "333", "cam_x"]
    wide = _printed(report, 200)
    assert any("interpolated" in line for line in wide)
    cells = next(ln for ln in wide if "pose_x" in ln and "cam_x" in ln)
    assert [c.strip() for c in cells.split("│")[1:-1]][:4] == ["pose_x", "cam_x", "frames", "33.33"]
    assert max(len(line) for line in wide) < 200


def test_long_sources_are_cut_to_the_width(lab: Path) -> None:
    report = import_log("csv", lab / "lab.csv", lab / "map.toml", lab / "out").report
    lines = _printed(report, 60)
    assert max(len(line) for line in lines) <= 60
    roll = next(line for line in lines if line.startswith("roll "))
    assert roll.endswith("…") and "roll_deg [deg]".startswith(roll.split()[-1][:-1])


def test_a_pipe_gets_the_compact_report(lab: Path) -> None:
    args = ["import", "csv", str(lab / "lab.csv"), "--mapping", str(lab / "map.toml")]
    res = runner.invoke(app, [*args, "--out", str(lab / "out")], env={"COLUMNS": "80"})
    assert res.exit_code == 0, res.output
    report = [line for line in res.stdout.splitlines() if not line.startswith("wrote ")]
    assert len(report) == 27 and max(len(line) for line in report) <= 80
    assert "column       kind          in missing  filled NaN out  source" in res.stdout
    assert "│" not in res.stdout


def test_every_format_has_a_command() -> None:
    from dadyn.registry import formats

    names = formats.names()
    assert {"csv", "parquet", "rosbag", "mcap"} <= set(names)
    res = runner.invoke(app, ["import", "--help"], env=ENV)
    listed = [ln.split()[1] for ln in res.stdout.splitlines() if ln.startswith("│ ")]
    assert listed[-len(names) :] == names
    for name in names:
        fmt = formats.load(name)
        usage = runner.invoke(app, ["import", name, "--help"], env=ENV)
        assert usage.exit_code == 0 and f"{{{fmt.argument}}}" in usage.stdout
        assert fmt.help in " ".join(usage.stdout.replace("│", " ").split())


def test_import_labels_flag(lab: Path) -> None:
    """``--labels fused`` gives the library's fused import; without it the pose labels."""
    args = ["import", "csv", str(lab / "lab.csv"), "--mapping", str(lab / "map.toml")]
    for labels in ("poses", "fused"):
        res = runner.invoke(app, [*args, "--out", str(lab / labels), "--labels", labels], env=ENV)
        assert res.exit_code == 0, res.output
    direct = import_log("csv", lab / "lab.csv", lab / "map.toml", lab / "lib", labels="fused")
    fused = json.loads((lab / "fused" / "lab.json").read_text())["provenance"]
    assert fused["labels"] == "fused"
    assert "labels" not in json.loads((lab / "poses" / "lab.json").read_text())["provenance"]
    table = pd.read_parquet(lab / "fused" / "lab.parquet")
    pd.testing.assert_frame_equal(table, direct.recording.table, check_exact=True)
    res = runner.invoke(app, [*args, "--out", str(lab / "x"), "--labels", "ekf"], env=ENV)
    assert res.exit_code == 2 and "'ekf' is not one of 'poses', 'fused'" in res.output
