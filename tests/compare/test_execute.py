"""Executing: cell folders and outputs, skip and rerun, the process pool, refused cell lists."""

from __future__ import annotations

import json
import os
from pathlib import Path
from unittest.mock import Mock

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from dadyn.cli import app
from dadyn.compare import CompareError, CompareGrid, is_finished, plan, run_compare
from dadyn.compare.selection import SELECTION_COLUMNS, TRUTH
from dadyn.experiment import ZERO_SHOT, ExperimentConfig
from dadyn.run_folder import RunFolder
from dadyn.selection import RANK_COLUMNS, SCORES
from tests.compare.toy import KEYS, compare_args, runner


def _cli_grid(data_dirs) -> CompareGrid:
    """The grid ``compare_args`` builds on the command line."""
    base = ExperimentConfig().model_dump(mode="json")
    base["source"] = {"name": "ucat", "params": {"data_dir": str(data_dirs[0])}}
    base["target"] = {"name": "microcat", "params": {"data_dir": str(data_dirs[1])}}
    base["train"]["epochs"] = 1
    base["train"]["batch_size"] = 128
    return CompareGrid(base=base, aligners=("mmd", "none"), seeds=2)


@pytest.mark.slow
def test_cells_and_outputs(compared) -> None:
    out, stdout = compared
    assert sorted(p.name for p in (out / "cells").iterdir()) == KEYS
    for key in KEYS:
        manifest = json.loads((out / "cells" / key / "manifest.json").read_text())
        aligner, _, seed = key.split("-")
        assert manifest["config"]["aligner"]["name"] == aligner
        assert manifest["config"]["seed"] == int(seed.removeprefix("seed"))
        assert manifest["config"]["train"]["epochs"] == 1
    for name in ("compare.csv", "compare.md", "compare.json", "divergence.csv"):
        assert (out / name).stat().st_size > 0
    assert (out / "compare.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in (out / "compare.svg").read_bytes()[:500]
    assert "cells: 4 run, 0 rerun (config changed or incomplete), 0 skipped" in stdout
    assert all(RunFolder(out / "cells" / key).selection_inputs.is_file() for key in KEYS)


@pytest.mark.slow
def test_selection_files(compared) -> None:
    out, stdout = compared
    selection = pd.read_csv(out / "selection.csv")
    assert list(selection.columns) == SELECTION_COLUMNS and list(selection["cell"]) == KEYS
    for key, truth in zip(KEYS, selection[TRUTH], strict=True):
        results = pd.read_csv(out / "cells" / key / "results.csv").set_index("model")
        assert truth == pytest.approx(results.loc[ZERO_SHOT, "rmse_vx"])
    assert np.isfinite(selection[list(SCORES)].to_numpy()).all()
    ranks = pd.read_csv(out / "selection_rho.csv")
    assert list(ranks.columns) == ["over", *RANK_COLUMNS]
    cells = ranks[ranks["over"] == "cells"].set_index("score")
    for score in SCORES:
        rho = stats.spearmanr(selection[score], selection[TRUTH]).statistic
        assert cells.loc[score, "spearman_rho"] == pytest.approx(rho)
        assert cells.loc[score, "picked"] == selection.loc[selection[score].idxmin(), "cell"]
    assert cells["best"].nunique() == 1
    assert cells["best"].iloc[0] == selection.loc[selection[TRUTH].idxmin(), "cell"]
    assert selection["model_id"].nunique() == len(KEYS)
    models = ranks[ranks["over"] == "models"].set_index("score")
    assert models["spearman_rho"].to_dict() == cells["spearman_rho"].to_dict()
    md = (out / "selection.md").read_text()
    assert md.startswith("# Label-free model selection") and "| iwv_latents | cells | 4 |" in md
    assert "label-free selection of the zero-shot model" in stdout


@pytest.mark.slow
def test_second_run_skips_and_a_stale_cell_is_rerun(compared, data_dirs) -> None:
    out, _ = compared
    mtimes = {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS}
    res = runner.invoke(app, compare_args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 0 run, 0 rerun (config changed or incomplete), 4 skipped" in res.stdout
    assert {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS} == mtimes

    stale = out / "cells" / "none-cnn-seed1"
    manifest = json.loads((stale / "manifest.json").read_text())
    manifest["config"]["train"]["lr"] = 0.5
    (stale / "manifest.json").write_text(json.dumps(manifest))
    before = pd.read_csv(stale / "results.csv")
    res = runner.invoke(app, compare_args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 0 run, 1 rerun (config changed or incomplete), 3 skipped" in res.stdout
    after = {k: (out / "cells" / k / "results.json").stat().st_mtime_ns for k in KEYS}
    assert [k for k in KEYS if after[k] != mtimes[k]] == ["none-cnn-seed1"]
    fixed = json.loads((stale / "manifest.json").read_text())
    assert fixed["config"]["train"]["lr"] == 1e-3
    pd.testing.assert_frame_equal(pd.read_csv(stale / "results.csv"), before)
    payload = json.loads((out / "compare.json").read_text())
    assert {c["key"]: c["status"] for c in payload["cells"]} == {
        "mmd-cnn-seed0": "skipped",
        "mmd-cnn-seed1": "skipped",
        "none-cnn-seed0": "skipped",
        "none-cnn-seed1": "rerun",
    }


@pytest.mark.slow
def test_run_compare_takes_the_planned_cells(compared, data_dirs) -> None:
    out, _ = compared
    cells = plan(_cli_grid(data_dirs))
    assert [c.key for c in cells] == KEYS and all(is_finished(out, c) for c in cells)
    written = {n: (out / n).read_bytes() for n in ("compare.csv", "compare.md", "divergence.csv")}
    reporter = Mock()
    result = run_compare(cells, out, workers=1, reporter=reporter)
    assert result.status == dict.fromkeys(KEYS, "skipped") and result.errors == {}
    assert {n: (out / n).read_bytes() for n in written} == written
    assert [p.name for p in result.files] == [
        "compare.csv", "compare.md", "compare.json", "paired.csv", "divergence.csv",
        "compare.png", "compare.svg", "selection.csv", "selection_rho.csv", "selection.md"
    ]  # fmt: skip
    events = [(name, args[0], args[1:] if name != "advance" else sorted(args[1]))
              for name, args, _ in reporter.method_calls]  # fmt: skip
    assert events == [
        ("start", "cells", (0,)),
        ("end", "cells", ()),
        ("start", "divergence", (2,)),
        ("advance", "divergence", ["mmd", "none"]),
        ("advance", "divergence", ["mmd", "none"]),
        ("end", "divergence", ()),
        ("start", "selection", (4,)),
        *[("advance", "selection", [])] * 4,
        ("end", "selection", ()),
    ]


def test_run_compare_refuses_a_bad_cell_list(data_dirs, tmp_path: Path) -> None:
    cells = plan(_cli_grid(data_dirs))
    out = tmp_path / "cmp"
    for given, workers, message in (
        ([], None, "no cells to compare; plan a grid with dadyn.compare.plan"),
        ([cells[0], cells[1], cells[0]], None,
         "cell 'mmd-cnn-seed0' is given twice; pass the cells plan() returns"),
        (cells, 0, "workers must be at least 1, got 0"),
    ):  # fmt: skip
        with pytest.raises(CompareError) as err:
            run_compare(given, out, workers=workers)
        assert str(err.value) == message
    with pytest.raises(CompareError) as err:
        run_compare(cells, out, reference="kl")
    assert str(err.value) == "reference aligner 'kl' is not compared (aligners: mmd, none)"
    assert not out.exists()


@pytest.mark.slow
def test_two_workers_match_one(compared, data_dirs, tmp_path: Path) -> None:
    if (os.cpu_count() or 1) < 2:
        pytest.skip("needs two cores")
    out = tmp_path / "parallel"
    args = compare_args(data_dirs, out, aligners="none")
    args[args.index("--workers") + 1] = "2"
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 2 run" in res.stdout
    ref, _ = compared
    for key in ("none-cnn-seed0", "none-cnn-seed1"):
        got = pd.read_csv(out / "cells" / key / "results.csv")
        want = pd.read_csv(ref / "cells" / key / "results.csv")
        pd.testing.assert_frame_equal(got, want)


@pytest.mark.slow
def test_a_cell_without_the_completion_marker_is_rerun(compared, data_dirs) -> None:
    out, _ = compared
    cell = plan(_cli_grid(data_dirs))[0]
    folder = out / "cells" / cell.key
    RunFolder(folder).complete_marker.unlink()
    assert RunFolder(folder).missing(RunFolder.RESULT_FILES) == []
    assert not is_finished(out, cell)
    res = runner.invoke(app, compare_args(data_dirs, out), env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    assert "cells: 0 run, 1 rerun (config changed or incomplete), 3 skipped" in res.stdout
    assert is_finished(out, cell)
