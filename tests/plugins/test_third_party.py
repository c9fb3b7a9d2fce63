"""A third party's row and input format, each defined in one place (its own distribution's
entry points), reach every command: ``import``, ``run``, ``compare`` and ``export``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dadyn.cli import app
from dadyn.data.io import read_recording, write_recording
from dadyn.export import Estimator
from dadyn.report.saved import load_run
from tests.conftest import FakeDist
from tests.importers.test_formats import JSONL_PLUGIN, _jsonl_lab
from tests.method.toy import toy_robot_recordings

runner = CliRunner()
ENV = {"COLUMNS": "200"}

ROWS_PLUGIN = '''
"""A third party's row: the target's mean training label, with an on-board form."""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dadyn.experiment import FittedRow, RowGraph, RowSet, RowSpec
from dadyn.models.si_heads import ConstantHead


@dataclass(frozen=True)
class TargetMeanRow(RowSpec):
    has_graph: ClassVar[bool] = True

    def _mean(self, ctx):
        sets = [ws.labelled() for ws in ctx.windows(self.trains_on, "train")]
        y = np.concatenate([(ws.y() / ctx.divisor(ws)).numpy() for ws in sets])
        return y.mean(axis=0).astype(np.float32)

    def fit(self, ctx):
        mean = self._mean(ctx)
        return FittedRow(predict=lambda ws: np.tile(mean, (len(ws), 1)))

    def graph(self, ctx, weights, stats):
        value = self._mean(ctx).astype(np.float64) * ctx.label_scales["target"]
        return RowGraph(ConstantHead(value).eval(), "none")


class ThirdPartyRows(RowSet):
    name = "thirdparty"

    def specs(self):
        return (TargetMeanRow("target mean", ("target",)),)
'''


@pytest.fixture
def robots(tmp_path: Path) -> tuple[Path, Path]:
    dirs = []
    for name, gain, seed in (("ucat", 2.0, 1), ("microcat", 1.0, 2)):
        folder = tmp_path / "robots" / name
        folder.mkdir(parents=True)
        for r in toy_robot_recordings(name, gain=gain, seed=seed):
            write_recording(r, folder / f"{r.recording_id}.parquet")
        dirs.append(folder)
    return dirs[0], dirs[1]


def _robot_options(robots: tuple[Path, Path]) -> list[str]:
    return [
        "--source", "ucat", "--target", "microcat", "--epochs", "1", "--quiet",
        "-o", f"source.params.data_dir={robots[0]}",
        "-o", f"target.params.data_dir={robots[1]}",
    ]  # fmt: skip


@pytest.mark.slow
def test_a_third_party_row_and_format_reach_every_command(
    fake_dist: FakeDist, robots: tuple[Path, Path], tmp_path: Path
) -> None:
    fake_dist(
        "dadyn-thirdparty",
        {
            "dadyn.rows": {"thirdparty": "dadyn_third_rows:ThirdPartyRows"},
            "dadyn.formats": {"jsonl": "dadyn_jsonl:JsonLinesFormat"},
        },
        {"dadyn_third_rows": ROWS_PLUGIN, "dadyn_jsonl": JSONL_PLUGIN},
    )
    log = _jsonl_lab(tmp_path)
    res = runner.invoke(
        app,
        ["import", "jsonl", str(log), "--mapping", str(tmp_path / "map.toml"),
         "--out", str(tmp_path / "imported")],
        env=ENV,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert (
        json.loads((tmp_path / "imported" / "lab.import.json").read_text())["source_format"]
        == "jsonl"
    )

    run_dir = tmp_path / "run"
    res = runner.invoke(
        app, ["run", *_robot_options(robots), "--rows", "thirdparty,baselines",
              "--out", str(run_dir)], env=ENV
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    table = pd.read_csv(run_dir / "results.csv")
    assert list(table["model"]) == ["target mean", "gyro", "mean", "ridge"]
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert "dadyn-thirdparty" in json.dumps(manifest["plugins"])

    model = tmp_path / "mean.onnx"
    res = runner.invoke(
        app, ["export", str(run_dir), "--model", "target mean", "--out", str(model)], env=ENV
    )
    assert res.exit_code == 0, res.output
    est = Estimator.load(model)
    run = load_run(run_dir)
    for rid in run.recordings:
        samples = read_recording(robots[1] / f"{rid}.parquet").table
        out = est.estimate(samples[est.columns].to_numpy())
        at = np.searchsorted(samples["time"].to_numpy(), run.time(rid))
        np.testing.assert_allclose(out[at], run.predictions["target mean"][rid], atol=1e-6)

    cmp_dir = tmp_path / "cmp"
    res = runner.invoke(
        app,
        ["compare", *_robot_options(robots), "--aligners", "none", "--encoders", "cnn",
         "--seeds", "1", "--workers", "1", "-o", "rows=thirdparty,baselines",
         "--out", str(cmp_dir)],
        env=ENV,
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert "target mean" in set(pd.read_csv(cmp_dir / "compare.csv")["model"])
