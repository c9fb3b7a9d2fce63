"""Grids over config keys and presets: cell order, configs and names; bad grids refused in one
line before anything runs; each swept key's sensitivity against an independent computation."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from dadyn.cli import app
from dadyn.compare import FULL, CompareError, CompareGrid, cell_dir, plan
from dadyn.compare.outputs import markdown_report, sensitivity_lines
from dadyn.compare.presets import PRESETS, resolve_axes
from dadyn.compare.sensitivity import SENSITIVITY_COLUMNS, sensitivity_table, t_interval
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.experiment import MODELS, ZERO_SHOT
from tests.compare.toy import compare_args, runner, toy_grid


def _grid(data_dirs, **kw) -> CompareGrid:
    return toy_grid(data_dirs, **{"aligners": ("mmd", "none"), "seeds": 2, **kw})


def test_a_grid_crosses_aligners_keys_and_seeds(data_dirs) -> None:
    grid = (("train.lambda_align", (0, "0.5")), ("window.length", ("20", "30")))
    cells = plan(_grid(data_dirs, grid=grid, ablations=("dyn",)))
    assert len(cells) == (2 + 1) * 4 * 2
    first = cells[:4]
    assert [c.key for c in first] == [
        "mmd-cnn-train.lambda_align=0,window.length=20-seed0",
        "mmd-cnn-train.lambda_align=0,window.length=20-seed1",
        "mmd-cnn-train.lambda_align=0,window.length=30-seed0",
        "mmd-cnn-train.lambda_align=0,window.length=30-seed1",
    ]
    by = {c.key: c for c in cells}
    cell = by["none-cnn-train.lambda_align=0.5,window.length=30-seed1"]
    assert (cell.config.train.lambda_align, cell.config.window.length) == (0.5, 30)
    assert cell.point == (("train.lambda_align", "0.5"), ("window.length", "30"))
    assert not cell.ablated and cell.config.seed == 1 and cell.config.aligner.name == "none"
    ablated = by["mmd-cnn-no_dyn,train.lambda_align=0.5,window.length=20-seed0"]
    assert ablated.ablated and ablated.variant == "no_dyn,train.lambda_align=0.5,window.length=20"
    assert (ablated.config.train.lambda_dyn, ablated.config.train.lambda_align) == (0.0, 0.5)
    assert cell_dir(Path("o"), ablated).parent == Path("o/cells")


def test_a_swept_plugin_parameter_and_a_swept_component_name(data_dirs) -> None:
    cells = plan(_grid(data_dirs, aligners=("mmd",), seeds=1,
                       grid=(("aligner.params.sigma", ("0.5", "2")),)))  # fmt: skip
    assert [c.config.aligner.params["sigma"] for c in cells] == [0.5, 2.0]
    cells = plan(_grid(data_dirs, aligners=("mmd",), seeds=1,
                       grid=(("baseline_encoder.name", ("cnn", "gru")),)))  # fmt: skip
    cnn, gru = (c.config.baseline_encoder for c in cells)
    assert cnn.name == "cnn" and cnn.params["dense"] is False
    assert gru.name == "gru" and "dense" not in gru.params and gru.params["hidden"] == 32
    grid = toy_grid(data_dirs, aligners=("mmd",), seeds=1,
                    grid=(("scaler.name", ("similarity", "zscore")),))  # fmt: skip
    base = {**grid.base, "scaler": {"name": "similarity", "params": {"rate": "frequency"}}}
    cells = plan(dataclasses.replace(grid, base=base))
    similarity, zscore = (c.config.scaler for c in cells)
    assert similarity.name == "similarity" and similarity.params["rate"] == "frequency"
    assert (zscore.name, zscore.params) == ("zscore", {})
    assert [c.key for c in cells] == ["mmd-cnn-scaler.name=similarity-seed0",
                                      "mmd-cnn-scaler.name=zscore-seed0"]  # fmt: skip


def test_no_grid_keeps_the_full_variant(data_dirs) -> None:
    cells = plan(_grid(data_dirs, seeds=1))
    assert [c.key for c in cells] == ["mmd-cnn-seed0", "none-cnn-seed0"]
    assert {c.variant for c in cells} == {FULL} and all(c.point == () for c in cells)


def test_presets_and_flags_laid_over_them() -> None:
    axes = resolve_axes("lambda-sweep", aligners=("mmd",), grid=[("window.length", ("20",))])
    assert axes.aligners == ("mmd",) and axes.encoders == ("cnn",)
    assert axes.grid == (("train.lambda_align", ("0", "0.1", "0.5", "2")),
                         ("window.length", ("20",)))  # fmt: skip
    axes = resolve_axes("lambda-sweep", grid=[("train.lambda_align", ("1",))])
    assert axes.grid == (("train.lambda_align", ("1",)),)
    assert axes.aligners == PRESETS["lambda-sweep"].aligners
    default = resolve_axes(None)
    assert default.aligners == ("mmd", "kl", "dann", "coral", "none") and default.grid == ()
    abl = resolve_axes("ablations")
    assert (abl.aligners, abl.ablations) == (("mmd", "none"), ("dyn", "align"))
    with pytest.raises(CompareError, match="unknown preset 'ablation'; choose from: ablations"):
        resolve_axes("ablation")


def test_the_ablations_preset_plans_the_papers_ablations(data_dirs, tmp_path: Path) -> None:
    axes = resolve_axes("ablations")
    cells = plan(_grid(data_dirs, aligners=axes.aligners, ablations=axes.ablations, seeds=1))
    assert [c.key for c in cells] == [
        "mmd-cnn-seed0", "none-cnn-seed0", "mmd-cnn-no_dyn-seed0", "mmd-cnn-no_align-seed0"
    ]  # fmt: skip


def _write_results(out: Path, cells, value) -> None:
    """Each cell's results.csv: every metric of model k is value(cell) + k / 100."""
    for cell in cells:
        folder = cell_dir(out, cell)
        folder.mkdir(parents=True)
        rows = [{"model": m, **{c: value(cell) + k / 100 for c in METRIC_COLUMNS}}
                for k, m in enumerate(MODELS)]  # fmt: skip
        pd.DataFrame(rows).to_csv(folder / "results.csv", index=False)


def test_sensitivity_against_an_independent_t_interval(data_dirs, tmp_path: Path) -> None:
    grid = (("train.lambda_align", ("0", "2")), ("window.length", ("20", "30")))
    cells = plan(_grid(data_dirs, grid=grid, seeds=3, ablations=("dyn",)))
    noise = {s: [0.0, 0.01, 0.05][s] for s in range(3)}

    def value(cell) -> float:
        lam, length = (float(t) for _, t in cell.point)
        return 0.1 + 0.02 * lam + 0.001 * length + noise[cell.seed] + (cell.aligner == "none")

    _write_results(tmp_path, cells, value)
    table = sensitivity_table(tmp_path, cells)
    assert list(table.columns) == SENSITIVITY_COLUMNS
    assert set(table["key"]) == {"train.lambda_align", "window.length"}
    assert len(table) == 2 * 2 * 2 * 2 * len(MODELS) * 3  # keys × values × aligners × others
    row = table[(table["key"] == "train.lambda_align") & (table["value"] == "2")
                & (table["aligner"] == "none") & (table["others"] == "window.length=30")
                & (table["model"] == ZERO_SHOT) & (table["metric"] == "rmse_vx")]  # fmt: skip
    k = MODELS.index(ZERO_SHOT)
    seeds = np.array([1.1 + 0.04 + 0.03 + noise[s] + k / 100 for s in range(3)])
    low, high = stats.t.interval(0.95, 2, loc=seeds.mean(), scale=stats.sem(seeds))
    (r,) = row.to_dict("records")
    assert r["n_seeds"] == 3 and r["encoder"] == "cnn"
    assert r["mean"] == pytest.approx(seeds.mean())
    assert (r["ci95_low"], r["ci95_high"]) == pytest.approx((low, high))
    assert list(table[table["key"] == "window.length"]["others"].unique()) == [
        "train.lambda_align=0", "train.lambda_align=2"
    ]  # fmt: skip
    assert t_interval(np.array([0.5]))[0] == 0.5 and np.isnan(t_interval(np.array([0.5]))[2])
    lines = sensitivity_lines(table)
    assert "### train.lambda_align" in lines and "### window.length" in lines
    want = f"| {ZERO_SHOT} | none | cnn | window.length=30 | "
    line = next(ln for ln in lines if ln.startswith(want))
    assert line.endswith(f"{seeds.mean():.4f} [{low:.4f}, {high:.4f}] |")


def test_without_a_swept_key_compare_md_has_no_sensitivity_section(data_dirs, tmp_path) -> None:
    cells = plan(_grid(data_dirs, seeds=1, grid=(("train.lambda_align", ("0.5",)),)))
    _write_results(tmp_path, cells, lambda c: 0.1)
    assert sensitivity_table(tmp_path, cells).empty
    table = pd.DataFrame(columns=["aligner", "encoder", "variant", "model"])
    assert "Sensitivity" not in markdown_report(table, None, pd.DataFrame(), 1)


@pytest.mark.slow
def test_a_grid_runs_end_to_end(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "grid"
    args = compare_args(data_dirs, out, "--grid", "window.length=20,30", aligners="none")
    args[args.index("--seeds") + 1] = "1"
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    keys = ["none-cnn-window.length=20-seed0", "none-cnn-window.length=30-seed0"]
    assert sorted(p.name for p in (out / "cells").iterdir()) == keys
    table = pd.read_csv(out / "compare.csv")
    assert list(dict.fromkeys(table["variant"])) == ["window.length=20", "window.length=30"]
    sens = pd.read_csv(out / "sensitivity.csv", keep_default_na=False)
    zero = sens[(sens["model"] == ZERO_SHOT) & (sens["metric"] == "rmse_vx")]
    want = table[table["model"] == ZERO_SHOT]["rmse_vx_mean"].to_numpy()
    np.testing.assert_allclose(zero["mean"].to_numpy(dtype=float), want)
    md = (out / "compare.md").read_text()
    assert "## Sensitivity to the swept keys" in md and "### window.length" in md
    assert (out / "sensitivity-window.length.png").read_bytes()[:4] == b"\x89PNG"
    again = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert "cells: 0 run, 0 rerun (config changed or incomplete), 2 skipped" in again.stdout


def test_the_commands_max_cells_is_the_librarys() -> None:
    import inspect

    from dadyn.cli.compare import compare
    from dadyn.compare import MAX_CELLS

    assert inspect.signature(compare).parameters["max_cells"].default == MAX_CELLS
