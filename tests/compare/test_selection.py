"""Selection over a grid's cells: the model fingerprint, and ρ over distinct models."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from dadyn.cli import app
from dadyn.compare.selection import MODEL_ID, TRUTH, model_fingerprint, selection_ranks
from dadyn.experiment import ZERO_SHOT
from dadyn.selection import SCORES
from tests.compare.toy import compare_args, runner


def _arrays(seed: int = 0) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    out = {"source_val/labels": rng.normal(size=(20, 3))}
    for part in ("source_val", "target_train"):
        out[f"{part}/inputs"] = rng.normal(size=(20, 6))
        out[f"{part}/latents"] = rng.normal(size=(20, 4)).astype(np.float32)
        for model in (ZERO_SHOT, "target-only"):
            out[f"{part}/pred/{model}"] = rng.normal(size=(20, 3)).astype(np.float32)
    return out


def test_the_fingerprint_follows_the_models_predictions_and_latents() -> None:
    arrays = _arrays()
    fp = model_fingerprint(arrays, ZERO_SHOT)
    assert fp.startswith("sha256:") and len(fp) == len("sha256:") + 16
    assert model_fingerprint({k: v.copy() for k, v in arrays.items()}, ZERO_SHOT) == fp
    assert model_fingerprint(_arrays(seed=1), ZERO_SHOT) != fp
    for key in (f"target_train/pred/{ZERO_SHOT}", "source_val/latents"):
        changed = {k: v.copy() for k, v in arrays.items()}
        changed[key][3, 1] = np.nextafter(changed[key][3, 1], np.float32(np.inf))
        assert model_fingerprint(changed, ZERO_SHOT) != fp, key
    other = {k: v.copy() for k, v in arrays.items()}
    other["target_train/pred/target-only"] += 1.0
    other["source_val/inputs"] += 1.0
    assert model_fingerprint(other, ZERO_SHOT) == fp
    assert model_fingerprint(arrays, "no such row") == ""


def test_the_models_view_counts_each_model_once() -> None:
    rng = np.random.default_rng(3)
    ids = ["sha256:a", "sha256:b", "sha256:a", "", "sha256:c", "sha256:b", "", "sha256:d"]
    table = pd.DataFrame({"cell": [f"c{i}" for i in range(len(ids))], MODEL_ID: ids})
    for name in (*SCORES, TRUTH):
        table[name] = rng.normal(size=len(ids))
    table[["aligner", "encoder", "variant", "seed"]] = ["mmd", "cnn", "full", 0]
    ranks = selection_ranks(table).set_index(["over", "score"])
    assert list(dict.fromkeys(ranks.index.get_level_values("over"))) == [
        "cells", "models", "combinations"
    ]  # fmt: skip
    kept = table.iloc[[0, 1, 3, 4, 6, 7]]
    for name in SCORES:
        row = ranks.loc[("models", name)]
        assert row["n"] == 6
        assert row["spearman_rho"] == pytest.approx(stats.spearmanr(kept[name], kept[TRUTH])[0])
        assert row["picked"] == kept.loc[kept[name].idxmin(), "cell"]
        assert ranks.loc[("cells", name), "n"] == len(ids)


def test_a_combination_trained_again_counts_once() -> None:
    ids = {
        "a": ["sha256:a0", "sha256:a1", "sha256:a2"],
        "b": ["sha256:a0", "sha256:a1", "sha256:a2"],
        "c": ["sha256:c0", "sha256:c1", "sha256:c2"],
        "d": ["sha256:a0", "sha256:d1", "sha256:d2"],
        "e": ["sha256:a0", "", "sha256:a2"],
        "f": ["", "", ""],
    }
    rows = [
        {"cell": f"{v}-{seed}", "aligner": "mmd", "encoder": "cnn", "variant": v, "seed": seed,
         MODEL_ID: model}
        for v, models in ids.items() for seed, model in enumerate(models)
    ]  # fmt: skip
    table = pd.DataFrame(rows)
    rng = np.random.default_rng(5)
    for name in (*SCORES, TRUTH):
        table[name] = rng.normal(size=len(table))
    ranks = selection_ranks(table).set_index(["over", "score"])
    means = table.groupby("variant")[[*SCORES, TRUTH]].mean().loc[["a", "c", "d", "e", "f"]]
    for name in SCORES:
        row = ranks.loc[("combinations", name)]
        assert row["n"] == 5
        assert row["spearman_rho"] == pytest.approx(stats.spearmanr(means[name], means[TRUTH])[0])
        assert row["picked"] == f"mmd/cnn/{means[name].idxmin()}"


@pytest.mark.slow
def test_an_aligner_switched_off_is_the_same_model_as_none(data_dirs, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = compare_args(data_dirs, out, "--grid", "train.lambda_align=0,0.5")
    args[args.index("--seeds") + 1] = "1"
    res = runner.invoke(app, args, env={"COLUMNS": "200"})
    assert res.exit_code == 0, res.output
    selection = pd.read_csv(out / "selection.csv").set_index("cell")
    ids = selection[MODEL_ID]
    off = ids["mmd-cnn-train.lambda_align=0-seed0"]
    assert off == ids["none-cnn-train.lambda_align=0-seed0"]
    assert off == ids["none-cnn-train.lambda_align=0.5-seed0"]
    assert ids["mmd-cnn-train.lambda_align=0.5-seed0"] != off
    ranks = pd.read_csv(out / "selection_rho.csv")
    assert set(ranks[ranks["over"] == "cells"]["n"]) == {4}
    assert set(ranks[ranks["over"] == "models"]["n"]) == {2}
    assert set(ranks[ranks["over"] == "combinations"]["n"]) == {2}
    assert "| source_val | models | 2 |" in (out / "selection.md").read_text()
