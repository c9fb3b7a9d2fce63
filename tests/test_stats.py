"""The shared statistics against numpy and scikit-learn computed another way, and their errors."""

from __future__ import annotations

import re

import numpy as np
import pytest
import torch

from dadyn.stats import (
    check_pair,
    covariance,
    domain_accuracy,
    pooled_distances,
    squared_distances,
)


def test_covariance_is_numpys_sample_covariance() -> None:
    rng = np.random.default_rng(0)
    z = rng.normal(size=(30, 4)) @ rng.normal(size=(4, 4)) + 2.0
    np.testing.assert_allclose(covariance(torch.tensor(z)).numpy(), np.cov(z, rowvar=False))
    about = np.zeros(4)
    want = z.T @ z / (len(z) - 1)
    got = covariance(torch.tensor(z), torch.tensor(about)).numpy()
    np.testing.assert_allclose(got, want, rtol=1e-12)


def test_covariance_errors() -> None:
    with pytest.raises(ValueError, match=re.escape("needs an (n, D) batch, got shape (5,)")):
        covariance(torch.zeros(5))
    with pytest.raises(ValueError, match="at least 2 samples, got 1"):
        covariance(torch.zeros(1, 3))


def test_pooled_distances_are_the_pairwise_squared_distances() -> None:
    rng = np.random.default_rng(1)
    x, y = rng.normal(size=(5, 3)), rng.normal(size=(4, 3))
    z = np.concatenate([x, y])
    want = ((z[:, None] - z[None]) ** 2).sum(-1)
    got = pooled_distances(torch.tensor(x), torch.tensor(y)).numpy()
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)
    same = squared_distances(torch.tensor(x), torch.tensor(x)).diagonal()
    assert torch.all(same >= 0) and torch.all(same < 1e-12)


def test_check_pair_names_the_caller() -> None:
    check_pair(torch.zeros(3, 2), torch.zeros(5, 2), "coral_loss")
    with pytest.raises(ValueError, match=re.escape("coral_loss needs two (n, D) batches of one D")):
        check_pair(torch.zeros(3, 2), torch.zeros(3, 4), "coral_loss")


def test_domain_accuracy_is_chance_for_one_distribution_and_high_for_two() -> None:
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=(400, 3)), rng.normal(size=(400, 3))
    assert domain_accuracy(a, b, seed=0) == pytest.approx(0.5, abs=0.06)
    assert domain_accuracy(a, b + 3.0, seed=0) > 0.95
    assert domain_accuracy(a, b, seed=1) == domain_accuracy(a, b, seed=1)
