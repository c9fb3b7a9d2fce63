"""The label-free estimators against cases whose answer is known: identical domains, a shifted
Gaussian pair with its analytic density ratio, constant weights, a constant loss, a reverse
model that recovers a known bias, and ρ on hand-made rankings."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from dadyn.selection import (
    control_variate,
    dev_risk,
    effective_sample_size,
    importance_weights,
    iwv_risk,
    model_scores,
    rank_scores,
    reverse_validation,
    spearman,
)


def test_identical_domains_give_unit_weights_and_iwv_equal_to_plain_validation() -> None:
    rng = np.random.default_rng(0)
    xs, xt = rng.normal(size=(2000, 3)), rng.normal(size=(2000, 3))
    w = importance_weights(xs, xt, seed=0)
    assert abs(w.mean() - 1) < 0.02
    assert np.median(np.abs(w - 1)) < 0.05 and np.quantile(np.abs(w - 1), 0.95) < 0.2
    loss = (xs[:, 0] + 0.3 * rng.normal(size=2000)) ** 2
    assert iwv_risk(loss, w) == pytest.approx(loss.mean(), rel=0.02)
    assert effective_sample_size(w) > 0.99 * len(w)


def test_a_shifted_gaussian_pair_gives_the_analytic_density_ratio() -> None:
    rng = np.random.default_rng(1)
    mu = np.array([0.6, -0.4])
    xs, xt = rng.normal(size=(6000, 2)), mu + rng.normal(size=(6000, 2))
    w = importance_weights(xs, xt, seed=3, c=100.0)
    exact = np.exp(xs @ mu - mu @ mu / 2)
    middle = np.abs(xs @ mu) < 2 * np.linalg.norm(mu)
    assert np.median(np.abs(w[middle] / exact[middle] - 1)) < 0.05
    assert np.corrcoef(np.log(w), np.log(exact))[0, 1] > 0.995
    # E_t[x0²] = 1 + mu0² under the shift: IWV on source rows recovers it, within 3 standard
    # errors of the exact-ratio estimator, and the estimated ratio moves it little.
    loss = xs[:, 0] ** 2
    se = np.std(exact * loss, ddof=1) / np.sqrt(len(loss))
    assert abs(iwv_risk(loss, exact) - (1 + mu[0] ** 2)) < 3 * se
    assert abs(iwv_risk(loss, w) - (1 + mu[0] ** 2)) < 3 * se
    assert abs(iwv_risk(loss, w) - iwv_risk(loss, exact)) < se


def test_weights_refuse_mismatched_or_tiny_inputs() -> None:
    with pytest.raises(ValueError, match="differ in width: 2 and 3"):
        importance_weights(np.zeros((10, 2)), np.zeros((10, 3)))
    with pytest.raises(ValueError, match="at least 5 rows per domain, got 3 source"):
        importance_weights(np.zeros((3, 2)), np.zeros((10, 2)))


def test_dev_with_constant_weights_is_iwv() -> None:
    loss = np.array([0.5, 1.0, 2.0, 0.25])
    for c in (1.0, 1.7):
        w = np.full(4, c)
        assert control_variate(loss, w) == 0.0
        assert dev_risk(loss, w) == iwv_risk(loss, w) == pytest.approx(c * loss.mean())


def test_dev_control_variate_against_a_hand_computation() -> None:
    rng = np.random.default_rng(2)
    loss, w = rng.exponential(size=50), rng.lognormal(sigma=0.5, size=50)
    weighted = w * loss
    eta = -np.sum((weighted - weighted.mean()) * (w - w.mean())) / np.sum((w - w.mean()) ** 2)
    assert control_variate(loss, w) == pytest.approx(eta)
    assert dev_risk(loss, w) == pytest.approx(weighted.mean() + eta * (w.mean() - 1))


def test_dev_recovers_a_constant_loss_exactly_where_iwv_does_not() -> None:
    w = np.random.default_rng(3).lognormal(sigma=1.0, size=200)
    loss = np.full(200, 0.3)
    assert abs(iwv_risk(loss, w) - 0.3) > 0.01
    assert dev_risk(loss, w) == pytest.approx(0.3, abs=1e-12)


def test_dev_has_a_lower_spread_than_iwv_over_repeated_draws() -> None:
    rng = np.random.default_rng(4)
    mu, iwv, dev = 0.8, [], []
    for _ in range(300):
        x = rng.normal(size=200)
        w, loss = np.exp(mu * x - mu**2 / 2), 1.0 + 0.1 * x**2
        iwv.append(iwv_risk(loss, w))
        dev.append(dev_risk(loss, w))
    truth = 1.0 + 0.1 * (1 + mu**2)
    assert abs(np.mean(dev) - truth) < 0.02 and abs(np.mean(iwv) - truth) < 0.03
    assert np.std(dev) < 0.5 * np.std(iwv)


@pytest.mark.parametrize("learner", ["ridge", "knn"])
def test_reverse_validation_recovers_a_known_bias(learner: str) -> None:
    rng = np.random.default_rng(5)
    xv, xt = rng.uniform(-1, 1, size=(800, 2)), rng.uniform(-1, 1, size=(800, 2))
    a = np.array([1.5, -0.5])
    yv = xv @ a
    assert reverse_validation(xt, xt @ a, xv, yv, learner=learner) < 0.01  # type: ignore[arg-type]
    biased = reverse_validation(xt, xt @ a + 0.4, xv, yv, learner=learner)  # type: ignore[arg-type]
    assert biased == pytest.approx(0.16, rel=0.1)


def test_reverse_validation_refuses_bad_input() -> None:
    with pytest.raises(ValueError, match="unknown reverse learner 'svm'; choose from: ridge, knn"):
        reverse_validation(np.zeros((5, 1)), np.zeros(5), np.zeros((5, 1)), np.zeros(5),
                           learner="svm")  # type: ignore[arg-type]  # fmt: skip
    with pytest.raises(ValueError, match="one pseudo-label per target row"):
        reverse_validation(np.zeros((5, 1)), np.zeros(4), np.zeros((5, 1)), np.zeros(5))


def test_model_scores_on_identical_domains() -> None:
    rng = np.random.default_rng(6)
    x = {k: rng.normal(size=(600, 4)) for k in ("source_val", "target_train")}
    labels = np.stack([x["source_val"] @ [1, 0.5, 0, 0], np.zeros(600), np.zeros(600)], 1)
    pred = labels + 0.2 * rng.normal(size=labels.shape)
    arrays = {
        "source_val/inputs": x["source_val"],
        "target_train/inputs": x["target_train"],
        "source_val/labels": labels,
        "source_val/pred/m": pred,
        "target_train/pred/m": np.stack([x["target_train"] @ [1, 0.5, 0, 0]] * 3, 1),
    }
    got = model_scores(arrays, "m", seed=0)
    plain = float(np.mean((pred[:, 0] - labels[:, 0]) ** 2))
    assert got["source_val"] == pytest.approx(plain)
    assert got["iwv_inputs"] == pytest.approx(plain, rel=0.05)
    assert got["dev_inputs"] == pytest.approx(plain, rel=0.05)
    assert got["rv_inputs"] < 1e-3
    assert math.isnan(got["iwv_latents"]) and math.isnan(got["ess_latents"])
    assert got["ess_inputs"] > 590


def test_spearman_and_picks_on_hand_made_rankings() -> None:
    truth = np.array([0.3, 0.1, 0.2, 0.4])
    table = pd.DataFrame(
        {"cell": list("abcd"), "truth": truth, "good": truth * 2, "bad": -truth,
         "some": [1.0, 2.0, 3.0, 4.0], "none": [np.nan] * 4}
    )  # fmt: skip
    ranks = rank_scores(table, ["good", "bad", "some", "none"], "truth", "cell").set_index("score")
    assert ranks.loc["good", "spearman_rho"] == pytest.approx(1.0)
    assert ranks.loc["bad", "spearman_rho"] == pytest.approx(-1.0)
    assert ranks.loc["some", "spearman_rho"] == pytest.approx(
        stats.spearmanr([1, 2, 3, 4], truth)[0]
    )
    assert ranks.loc["good", "picked"] == "b" and ranks.loc["good", "regret"] == 0
    assert ranks.loc["bad", "picked"] == "d"
    assert ranks.loc["bad", "regret"] == pytest.approx(0.3)
    assert ranks.loc["some", "picked"] == "a" and ranks.loc["some", "best"] == "b"
    assert math.isnan(ranks.loc["none", "spearman_rho"]) and pd.isna(ranks.loc["none", "picked"])
    assert spearman(np.ones(4), truth)[2] == 4 and math.isnan(spearman(np.ones(4), truth)[0])
