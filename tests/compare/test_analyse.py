"""Analysing: the table is mean ± std of the cells, the best combination, the divergences."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import torch

from dadyn.compare import CRITERION, FULL, ZERO_SHOT, best_combination, best_line
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.experiment import MODELS


@pytest.mark.slow
def test_table_is_mean_and_std_of_the_cells(compared) -> None:
    out, _ = compared
    table = pd.read_csv(out / "compare.csv")
    assert len(table) == 2 * len(MODELS)
    assert list(table["model"]) == list(MODELS) * 2
    assert list(table["aligner"]) == ["mmd"] * 5 + ["none"] * 5
    assert set(table["encoder"]) == {"cnn"} and set(table["variant"]) == {FULL}
    assert (table["n_seeds"] == 2).all()
    for aligner in ("mmd", "none"):
        folders = [out / "cells" / f"{aligner}-cnn-seed{k}" for k in (0, 1)]
        cells = [pd.read_csv(f / "results.csv") for f in folders]
        for model in MODELS:
            row = table[(table["aligner"] == aligner) & (table["model"] == model)].iloc[0]
            for metric in METRIC_COLUMNS:
                values = np.array([c.loc[c["model"] == model, metric].item() for c in cells])
                assert row[f"{metric}_mean"] == pytest.approx(values.mean(), rel=1e-9)
                assert row[f"{metric}_std"] == pytest.approx(values.std(ddof=1), rel=1e-9)
    md = (out / "compare.md").read_text()
    first = table.iloc[0]
    assert f"{first['rmse_vx_mean']:.4f} ± {first['rmse_vx_std']:.4f}" in md


@pytest.mark.slow
def test_best_combination(compared) -> None:
    out, stdout = compared
    table = pd.read_csv(out / "compare.csv")
    zero_shot = table[table["model"] == "AE source head"].set_index("aligner")
    paired = pd.read_csv(out / "paired.csv")
    crit = paired[(paired["model"] == "AE source head") & (paired["metric"] == "rmse_vx")]
    assert list(crit["aligner"]) == ["mmd"] and list(crit["reference"]) == ["none"]
    stat = crit.iloc[0]
    winner = bool(stat["significant"]) and stat["mean_diff"] < 0
    if winner:
        row = zero_shot.loc["mmd"]
        line = (
            "best on the zero-shot row (AE source head, lowest mean RMSE vx against the labels "
            "over 2 seed(s), "
            f"ablations excluded): aligner mmd, encoder cnn, RMSE vx "
            f"{row['rmse_vx_mean']:.4f} ± {row['rmse_vx_std']:.4f} m/s, significantly below "
            f"none: paired difference {stat['mean_diff']:+.4f} m/s"
        )
    else:
        line = (
            "best on the zero-shot row (AE source head, RMSE vx against the labels, ablations "
            "excluded): no "
            "significant difference from none; no combination's paired RMSE vx is "
            "significantly lower (Wilcoxon p < 0.05 and 95 % CI below 0)"
        )
    payload = json.loads((out / "compare.json").read_text())
    assert payload["best_line"].startswith(line) and payload["criterion"] == CRITERION
    assert payload["best"]["significant"] is winner and payload["best"]["reference"] == "none"
    assert payload["best"]["aligner"] == ("mmd" if winner else zero_shot["rmse_vx_mean"].idxmin())
    assert payload["best_line"] in " ".join(stdout.split())
    assert payload["best_line"] + "." in (out / "compare.md").read_text()


def _zero_shot_table(rows: list[tuple[str, str, float, float, int]]) -> pd.DataFrame:
    """A summary table of (aligner, variant, rmse_vx mean, std, n_seeds) zero-shot rows, each
    preceded by a better non-zero-shot row that must not count."""
    records = []
    for aligner, variant, mean, std, n in rows:
        for model, shift in ((MODELS[0], -1.0), (ZERO_SHOT, 0.0)):
            records.append(
                {"aligner": aligner, "encoder": "cnn", "variant": variant, "model": model,
                 "n_seeds": n, "rmse_vx_mean": mean + shift, "rmse_vx_std": std}
            )  # fmt: skip
    return pd.DataFrame(records)


def test_best_combination_ranks_full_zero_shot_rows_only() -> None:
    table = _zero_shot_table(
        [("mmd", FULL, 0.30, 0.01, 3), ("kl", FULL, 0.20, 0.02, 3),
         ("coral", FULL, 0.20, 0.05, 3), ("mmd", "no_dyn", 0.10, 0.01, 3)]
    )  # fmt: skip
    best = best_combination(table)
    assert best == {
        "aligner": "kl", "encoder": "cnn", "variant": FULL, "rmse_vx_mean": 0.20,
        "rmse_vx_std": 0.02, "score_against": "labels",
        "n_seeds": 3, "criterion": CRITERION, "reference": None, "significant": None,
        "n_pairs": None, "mean_diff": None, "ci95": None, "p_value": None,
    }  # fmt: skip
    assert best_line(best).endswith(
        "aligner kl, encoder cnn, RMSE vx 0.2000 ± 0.0200 m/s; not tested for significance "
        "(no reference aligner in the grid)"
    )


def test_best_combination_ranks_grid_points_and_skips_their_ablations() -> None:
    point, ablated = "train.lambda_align=2", "no_dyn,train.lambda_align=2"
    table = _zero_shot_table(
        [("mmd", "train.lambda_align=0", 0.30, 0.01, 3), ("mmd", point, 0.25, 0.01, 3),
         ("mmd", ablated, 0.10, 0.01, 3)]
    )  # fmt: skip
    best = best_combination(table)
    assert best is not None and (best["aligner"], best["variant"]) == ("mmd", point)
    assert "aligner mmd, encoder cnn at train.lambda_align=2, RMSE vx 0.2500" in best_line(best)


def test_best_combination_with_one_seed_or_only_ablations() -> None:
    one = best_combination(_zero_shot_table([("mmd", FULL, 0.25, float("nan"), 1)]))
    assert one is not None and one["rmse_vx_std"] is None
    assert best_line(one).endswith("over 1 seed(s), ablations excluded): aligner mmd, "
                                   "encoder cnn, RMSE vx 0.2500 m/s; not tested for "
                                   "significance (no reference aligner in the grid)")  # fmt: skip
    assert best_combination(_zero_shot_table([("mmd", "no_align", 0.1, 0.01, 2)])) is None
    assert best_line(None) == "no finished combination to rank"


@pytest.mark.slow
def test_divergence_against_none(compared) -> None:
    out, _ = compared
    div = pd.read_csv(out / "divergence.csv")
    assert list(div.columns) == [
        "aligner", "encoder", "variant", "seed", "measure", "none", "aligned", "reduced"
    ]  # fmt: skip
    assert list(div["aligner"]) == ["mmd", "mmd"] and list(div["seed"]) == [0, 1]
    assert set(div["measure"]) == {"mmd loss"}
    assert (div["reduced"] == (div["aligned"] < div["none"])).all()

    from dadyn_aligners.mmd import MmdAligner

    with np.load(out / "cells" / "none-cnn-seed1" / "embeddings.npz") as npz:
        zs, zt = torch.from_numpy(npz["latents_source"]), torch.from_numpy(npz["latents_target"])
    assert len(zs) <= 1000 and len(zt) <= 1000
    want = MmdAligner(latent_dim=zs.shape[1])(zs.double(), zt.double()).item()
    assert div.loc[1, "none"] == pytest.approx(want, rel=1e-6)
