"""Paired differences from the reference aligner, on hand-made per-recording tables: the
numbers against an independent computation, identical and shifted cells, too few pairs, and
the best line with and without a significant winner."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from dadyn.compare import (
    FULL,
    KEYS,
    PAIRED_COLUMNS,
    ZERO_SHOT,
    CompareError,
    best_combination,
    best_line,
    paired_differences,
    paired_stats,
    reference_aligner,
)
from dadyn.compare.analyse import DIVERGENCE_COLUMNS
from dadyn.compare.outputs import json_payload, markdown_report
from dadyn.evaluate import METRIC_COLUMNS
from dadyn.experiment import MODELS

RECORDINGS = ("rec-a", "rec-b", "rec-c")


def _scores(
    by_aligner: dict[str, np.ndarray], *, variant: str = FULL, model: str = ZERO_SHOT
) -> pd.DataFrame:
    """A per-recording table: ``by_aligner[a][seed, recording]`` is the RMSE vx of aligner
    ``a``; every other metric k is that value × (k + 1)."""
    records = []
    for aligner, values in by_aligner.items():
        for seed, recording in itertools.product(range(values.shape[0]), range(values.shape[1])):
            row = {"aligner": aligner, "encoder": "cnn", "variant": variant, "seed": seed,
                   "model": model, "recording": RECORDINGS[recording]}  # fmt: skip
            for k, metric in enumerate(METRIC_COLUMNS):
                row[metric] = float(values[seed, recording]) * (k + 1)
            records.append(row)
    return pd.DataFrame(records)


def _summary(scores: pd.DataFrame) -> pd.DataFrame:
    """The mean ± std over seeds of each cell's mean over recordings, as summary_table."""
    per_cell = scores.groupby([*KEYS, "model", "seed"], sort=False)[METRIC_COLUMNS].mean()
    groups = per_cell.groupby([*KEYS, "model"], sort=False)
    table = groups.agg(["mean", "std"])
    table.columns = [f"{m}_{s}" for m, s in table.columns]
    table["n_seeds"] = groups.size()
    return table.reset_index()


def _exact_signed_rank_p(d: np.ndarray) -> float:
    """Two-sided exact Wilcoxon p by enumerating every sign flip (no ties, no zeros)."""
    ranks = stats.rankdata(np.abs(d))
    observed = ranks[d > 0].sum()
    centre = len(d) * (len(d) + 1) / 4
    flips = [sum(r for r, s in zip(ranks, signs, strict=True) if s)
             for signs in itertools.product((False, True), repeat=len(d))]  # fmt: skip
    extreme = [abs(w - centre) >= abs(observed - centre) - 1e-12 for w in flips]
    return sum(extreme) / len(flips)


NONE = np.array([[0.070, 0.080, 0.075], [0.072, 0.081, 0.079], [0.068, 0.077, 0.074]])
DIFF = np.array([[-0.004, 0.001, -0.0065], [-0.002, -0.005, -0.0031], [0.0022, -0.0043, -0.0012]])
"""A hand-made reference and the mmd − none differences: no ties, no zeros. Ranked by size,
the positive ones (0.001, 0.0022) hold ranks 1 and 4, so W+ = 5; 10 of the 2⁹ sign patterns
give W+ ≤ 5 ({}, {1}, {2}, {3}, {1,2}, {4}, {1,3}, {5}, {1,4}, {2,3}): p = 2 · 10 / 512."""


def test_paired_difference_against_a_hand_computed_case() -> None:
    scores = _scores({"mmd": NONE + DIFF, "none": NONE})
    extra = scores[scores["aligner"] == "none"].iloc[[0]].assign(recording="rec-unpaired")
    shuffled = pd.concat([scores, extra]).sample(frac=1.0, random_state=3)
    paired = paired_differences(shuffled, "none")
    assert list(paired.columns) == PAIRED_COLUMNS
    assert list(paired["metric"]) == METRIC_COLUMNS
    assert set(paired["aligner"]) == {"mmd"} and set(paired["reference"]) == {"none"}
    row = paired[paired["metric"] == "rmse_vx"].iloc[0]
    d = DIFF.ravel()
    assert row["n_pairs"] == 9
    assert row["mean_diff"] == pytest.approx(d.mean(), abs=1e-12)
    assert row["p_value"] == pytest.approx(_exact_signed_rank_p(d), rel=1e-9)
    assert row["p_value"] == pytest.approx(2 * 10 / 512, rel=1e-9)
    rng = np.random.default_rng(12345)
    means = d[rng.integers(0, 9, size=(100_000, 9))].mean(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    assert row["ci95_low"] == pytest.approx(low, abs=2e-4)
    assert row["ci95_high"] == pytest.approx(high, abs=2e-4)
    assert row["ci95_high"] < 0 and row["significant"]
    mae_vy = paired[paired["metric"] == "mae_vy"].iloc[0]
    assert mae_vy["mean_diff"] == pytest.approx(4 * d.mean(), abs=1e-12)
    assert mae_vy["p_value"] == pytest.approx(row["p_value"], rel=1e-9)


def test_identical_cells_differ_by_zero() -> None:
    paired = paired_differences(_scores({"coral": NONE, "none": NONE}), "none")
    assert len(paired) == len(METRIC_COLUMNS)
    assert (paired["mean_diff"] == 0).all() and (paired["ci95_low"] == 0).all()
    assert (paired["ci95_high"] == 0).all() and (paired["p_value"] == 1).all()
    assert not paired["significant"].any()


@pytest.mark.parametrize("shift", [0.01, -0.01])
def test_a_constant_shift_is_significant_with_its_sign(shift: float) -> None:
    paired = paired_differences(
        _scores({"kl": NONE + shift, "none": NONE}), "none", metrics=["rmse_vx"]
    )
    row = paired[paired["metric"] == "rmse_vx"].iloc[0]
    assert row["mean_diff"] == pytest.approx(shift, abs=1e-12)
    assert row["ci95_low"] == pytest.approx(shift) and row["ci95_high"] == pytest.approx(shift)
    assert row["p_value"] == pytest.approx(2 / 2**9) and row["significant"]


def test_a_noisy_shift_is_significant_and_the_ci_is_seeded() -> None:
    noise = np.random.default_rng(0).normal(0.0, 0.002, size=NONE.shape)
    scores = _scores({"dann": NONE - 0.01 + noise, "none": NONE})
    first = paired_differences(scores, "none")
    row = first[first["metric"] == "rmse_vx"].iloc[0]
    assert row["ci95_high"] < 0 and row["p_value"] == pytest.approx(2 / 2**9)
    assert row["significant"]
    pd.testing.assert_frame_equal(paired_differences(scores, "none"), first)
    other = paired_differences(scores, "none", seed=1)
    assert other["ci95_low"].iloc[0] != first["ci95_low"].iloc[0]


def test_ties_and_zeros_use_the_exact_permutation_test() -> None:
    d = np.array([0.0, 0.002, 0.002, -0.001, 0.003])
    got = paired_stats(d)
    nonzero = d[d != 0]
    ranks = stats.rankdata(np.abs(nonzero))
    observed = ranks[nonzero > 0].sum()
    flips = [np.dot(ranks, s) for s in itertools.product((0, 1), repeat=len(ranks))]
    centre = len(ranks) * (len(ranks) + 1) / 4
    want = np.mean([abs(w - centre) >= abs(observed - centre) - 1e-12 for w in flips])
    assert got["n_pairs"] == 5 and got["p_value"] == pytest.approx(want)


def test_fewer_than_two_pairs_give_null_statistics() -> None:
    one = _scores({"mmd": NONE[:1, :1] + 0.01, "none": NONE[:1, :1]})
    paired = paired_differences(one, "none")
    assert (paired["n_pairs"] == 1).all() and not paired["significant"].any()
    assert paired[["mean_diff", "ci95_low", "ci95_high", "p_value"]].isna().all().all()
    assert paired_stats(np.array([]))["n_pairs"] == 0
    table = _summary(one)
    best = best_combination(table, paired, "none")
    md = markdown_report(table, best, pd.DataFrame(columns=DIVERGENCE_COLUMNS), 1, paired)
    assert f"| mmd | cnn | full | {ZERO_SHOT} | 1 | n/a | n/a | n/a |" in md
    assert f"n/a: fewer than 2 pairs, no statistics (mmd/cnn/full/{ZERO_SHOT})." in md
    assert best is not None and best["significant"] is False and best["p_value"] is None


def test_pairs_need_the_reference_with_the_same_encoder_and_variant() -> None:
    full = _scores({"mmd": NONE, "none": NONE})
    ablated = _scores({"mmd": NONE + 0.01}, variant="no_dyn")
    paired = paired_differences(pd.concat([full, ablated]), "none")
    assert set(paired["variant"]) == {FULL}
    assert paired_differences(full, None).empty
    assert list(paired_differences(full, None).columns) == PAIRED_COLUMNS


def test_reference_aligner_defaults_to_none_and_refuses_an_uncompared_name() -> None:
    assert reference_aligner(None, ["mmd", "none"]) == "none"
    assert reference_aligner(None, ["mmd", "kl"]) is None
    assert reference_aligner("kl", ["mmd", "kl", "kl"]) == "kl"
    with pytest.raises(CompareError) as err:
        reference_aligner("coral", ["mmd", "kl", "mmd"])
    assert str(err.value) == "reference aligner 'coral' is not compared (aligners: mmd, kl)"


FEW = ["rmse_vx", "rmse_wz", "mae_vx"]
"""Metrics enough for a test: each tied difference costs scipy an enumerated permutation test."""


def _grid_scores() -> pd.DataFrame:
    """mmd: lowest mean but noisy (not significant); kl: a significant constant gain of 0.004;
    coral: significantly worse."""
    noise = np.array([[-0.02, 0.03, -0.01], [0.02, -0.03, 0.015], [-0.025, 0.01, -0.006]])
    return _scores({"mmd": NONE - 0.0045 + noise, "kl": NONE - 0.004,
                    "coral": NONE + 0.003, "none": NONE})  # fmt: skip


def test_best_names_the_lowest_significant_combination() -> None:
    scores = _grid_scores()
    table, paired = _summary(scores), paired_differences(scores, "none", metrics=["rmse_vx"])
    assert table.set_index("aligner")["rmse_vx_mean"].idxmin() == "mmd"
    best = best_combination(table, paired, "none")
    assert best is not None
    assert (best["aligner"], best["significant"], best["n_pairs"]) == ("kl", True, 9)
    assert best["mean_diff"] == pytest.approx(-0.004)
    assert best["ci95"] == pytest.approx([-0.004, -0.004])
    assert best["p_value"] == pytest.approx(2 / 512)
    line = best_line(best)
    assert line.startswith(
        f"best on the zero-shot row ({ZERO_SHOT}, lowest mean RMSE vx against the labels over "
        "3 seed(s), "
        "ablations excluded): aligner kl, encoder cnn, RMSE vx "
    )
    assert line.endswith(
        "m/s, significantly below none: paired difference -0.0040 m/s, 95 % CI "
        "[-0.0040, -0.0040], Wilcoxon p = 0.00391 over 9 pairs"
    )


def test_best_line_without_a_significant_winner() -> None:
    scores = _grid_scores()
    scores = scores[scores["aligner"].isin(["mmd", "coral", "none"])]
    table, paired = _summary(scores), paired_differences(scores, "none", metrics=["rmse_vx"])
    best = best_combination(table, paired, "none")
    assert best is not None and best["aligner"] == "mmd" and best["significant"] is False
    assert best_line(best) == (
        f"best on the zero-shot row ({ZERO_SHOT}, RMSE vx against the labels, ablations "
        "excluded): no significant "
        "difference from none; no combination's paired RMSE vx is significantly lower "
        "(Wilcoxon p < 0.05 and 95 % CI below 0)"
    )
    untested = best_combination(table)
    assert untested is not None and untested["significant"] is None
    assert best_line(untested).endswith(
        "; not tested for significance (no reference aligner in the grid)"
    )


def test_markdown_marks_significant_differences_and_json_rows_carry_them() -> None:
    scores = _grid_scores()
    table, paired = _summary(scores), paired_differences(scores, "none", metrics=FEW)
    best = best_combination(table, paired, "none")
    empty = pd.DataFrame(columns=DIVERGENCE_COLUMNS)
    md = markdown_report(table, best, empty, 3, paired)
    section = md.split("## Paired differences from the reference aligner")[1]
    kl = f"| kl | cnn | full | {ZERO_SHOT} | 9 | **-0.0040 [-0.0040, -0.0040], p 0.00391** |"
    assert kl in section
    mmd_row = next(line for line in section.splitlines() if line.startswith("| mmd |"))
    assert "**" not in mmd_row and "p " in mmd_row
    assert "| none |" not in section
    payload = json.loads(json.dumps(json_payload([], {}, table, best, empty, paired)))
    rows = {r["aligner"]: r for r in payload["rows"]}
    assert "ci95" not in rows["none"] and "p_vs_none" not in rows["none"]
    assert rows["kl"]["ci95"]["rmse_vx"] == pytest.approx([-0.004, -0.004])
    assert rows["kl"]["p_vs_none"]["rmse_wz"] == pytest.approx(2 / 512)
    assert rows["coral"]["mean_diff_vs_none"]["mae_vx"] == pytest.approx(0.006)
    assert rows["coral"]["significant_vs_none"]["rmse_vx"] is True
    assert set(rows["kl"]) >= {"aligner", "encoder", "variant", "model", "rmse_vx_mean"}
    assert payload["reference"] == "none" and payload["best"]["significant"] is True
    assert len(payload["paired"]) == 3 * len(FEW)


def test_json_and_markdown_without_a_reference() -> None:
    scores = _scores({"mmd": NONE, "kl": NONE + 0.01})
    table = _summary(scores)
    best = best_combination(table)
    empty = pd.DataFrame(columns=DIVERGENCE_COLUMNS)
    md = markdown_report(table, best, empty, 3)
    assert "(needs a reference aligner: `none` in the grid, or `--reference NAME`)" in md
    payload = json_payload([], {}, table, best, empty)
    assert payload["reference"] is None and payload["paired"] == []
    assert all("ci95" not in r for r in payload["rows"])
    assert math.isclose(payload["best"]["rmse_vx_mean"], float(NONE.mean()))
    assert payload["best"]["reference"] is None


@pytest.mark.slow
def test_paired_csv_of_the_shared_comparison(compared) -> None:
    """On real cells every pair is complete, so each mean difference is the difference of the
    two combinations' means in compare.csv."""
    out, stdout = compared
    paired = pd.read_csv(out / "paired.csv")
    table = pd.read_csv(out / "compare.csv").set_index(["aligner", "model"])
    n_recordings = len(pd.read_csv(out / "cells" / "none-cnn-seed0" / "results_per_recording.csv")
                       .query("model == @ZERO_SHOT"))  # fmt: skip
    assert list(paired.columns) == PAIRED_COLUMNS
    assert len(paired) == len(MODELS) * len(METRIC_COLUMNS)
    assert set(paired["aligner"]) == {"mmd"} and (paired["n_pairs"] == 2 * n_recordings).all()
    for r in paired.to_dict("records"):
        want = table.loc[("mmd", r["model"]), f"{r['metric']}_mean"]
        want -= table.loc[("none", r["model"]), f"{r['metric']}_mean"]
        assert r["mean_diff"] == pytest.approx(want, abs=1e-9)
        assert r["ci95_low"] <= r["mean_diff"] <= r["ci95_high"] and 0 < r["p_value"] <= 1
    payload = json.loads((out / "compare.json").read_text())
    mmd = next(r for r in payload["rows"] if r["aligner"] == "mmd" and r["model"] == ZERO_SHOT)
    crit = paired[(paired["model"] == ZERO_SHOT) & (paired["metric"] == "rmse_vx")].iloc[0]
    assert mmd["p_vs_none"]["rmse_vx"] == pytest.approx(crit["p_value"])
    assert mmd["ci95"]["rmse_vx"] == pytest.approx([crit["ci95_low"], crit["ci95_high"]])
    assert f"{ZERO_SHOT}: paired RMSE difference from none" in stdout
    md = (out / "compare.md").read_text()
    assert f"| mmd | cnn | full | {ZERO_SHOT} | {2 * n_recordings} |" in md
