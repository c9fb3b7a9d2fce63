"""A comparison keeps every row its cells have, in their order, and ranks by any yardstick."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dadyn.compare import best_combination, plan
from dadyn.compare.analyse import paired_table, summary_table
from dadyn.compare.plan import cell_dir
from dadyn.compare.sensitivity import sensitivity_metrics
from dadyn.evaluate import ALL_METRIC_COLUMNS
from dadyn.experiment import ZERO_SHOT
from tests.compare.toy import toy_grid

ROWS = ["target-only", ZERO_SHOT, "source-only, fine-tuned", "AE target head", "gyro"]
"""Paper rows, few-shot rows and a baseline, in a run's own (non-paper) order."""


def _cells(data_dirs, out: Path) -> list:
    cells = plan(toy_grid(data_dirs, aligners=("mmd", "none"), encoders=("cnn",), seeds=3))
    rng = np.random.default_rng(0)
    for cell in cells:
        folder = cell_dir(out, cell)
        folder.mkdir(parents=True)
        shift = 0.5 if cell.aligner == "mmd" else 0.0
        per = pd.DataFrame(
            [
                {
                    "model": m,
                    "recording": f"test-00{r}",
                    **{c: rng.uniform(1, 2) for c in ALL_METRIC_COLUMNS},
                }
                for m in ROWS
                for r in range(4)
            ]
        )
        per["rmse_true_vx"] -= shift
        per.loc[per["model"] == "gyro", ["rmse_vx", "rmse_true_vx"]] = np.nan
        per.to_csv(folder / "results_per_recording.csv", index=False)
        table = per.groupby("model", sort=False)[ALL_METRIC_COLUMNS].mean().reset_index()
        table.to_csv(folder / "results.csv", index=False)
    return cells


def test_the_table_keeps_every_row_in_the_cells_order_with_every_yardstick(
    data_dirs, tmp_path: Path
) -> None:
    cells = _cells(data_dirs, tmp_path)
    table = summary_table(tmp_path, cells)
    assert list(table["model"]) == ROWS * 2
    for metric in ALL_METRIC_COLUMNS:
        assert f"{metric}_mean" in table.columns and f"{metric}_std" in table.columns
    mmd = [cell_dir(tmp_path, c) / "results.csv" for c in cells if c.aligner == "mmd"]
    values = [pd.read_csv(f).set_index("model").loc[ZERO_SHOT, "rmse_true_wz"] for f in mmd]
    row = table[(table["aligner"] == "mmd") & (table["model"] == ZERO_SHOT)].iloc[0]
    assert row["rmse_true_wz_mean"] == pytest.approx(np.mean(values))
    assert row["rmse_true_wz_std"] == pytest.approx(np.std(values, ddof=1))
    assert np.isnan(table[table["model"] == "gyro"]["rmse_true_vx_mean"]).all()


def test_the_paired_table_and_best_combination_follow_the_yardstick(
    data_dirs, tmp_path: Path
) -> None:
    cells = _cells(data_dirs, tmp_path)
    table = summary_table(tmp_path, cells)
    paired = paired_table(tmp_path, cells, "none")
    assert set(paired["metric"]) == set(ALL_METRIC_COLUMNS)
    assert set(paired["model"]) == set(ROWS)
    truth = paired[(paired["model"] == ZERO_SHOT) & (paired["metric"] == "rmse_true_vx")].iloc[0]
    assert truth["mean_diff"] == pytest.approx(-0.5, abs=0.35)
    assert truth["n_pairs"] == 12
    best = best_combination(table, paired, "none", "truth")
    assert best is not None and best["score_against"] == "truth"
    zs = table[table["model"] == ZERO_SHOT].set_index("aligner")
    assert best["rmse_vx_mean"] == pytest.approx(zs.loc[best["aligner"], "rmse_true_vx_mean"])
    assert sensitivity_metrics("clean") == ("rmse_clean_vx", "rmse_clean_vy", "rmse_clean_wz")
