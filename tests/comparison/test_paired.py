"""The paired statistics of ``shakerdeck crosscheck`` on synthetic ensembles with a known answer."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shakerdeck.comparison.paired import ALPHA, field_comparison, paired_difference


def _ensemble(rng, k, shift, noise=1.0, seed_spread=5.0):
    """k seeds: a seed's own value (spread ``seed_spread``) shared by both variants, plus independent noise."""
    base = rng.normal(10.0, seed_spread, k)
    return base + rng.normal(0.0, noise, k), base + shift + rng.normal(0.0, noise, k)


def test_a_known_difference_is_found_with_its_size():
    rng = np.random.default_rng(1)
    a, b = _ensemble(rng, 16, 3.0)
    s = paired_difference(a, b)
    assert s["verdict"] == "differ" and s["text"].startswith("differ by +")
    assert abs(s["mean"] - 3.0) < 4 * s["se"]
    # the pairing removes the seeds' own spread: the SE is the noise's, sqrt(2)/sqrt(16), not the seed spread's
    assert s["se"] == pytest.approx(math.sqrt(2) / 4, rel=0.5)


def test_no_difference_agrees_within_its_bound():
    rng = np.random.default_rng(2)
    a, b = _ensemble(rng, 8, 0.0)
    s = paired_difference(a, b)
    assert s["verdict"] == "agree" and s["text"].startswith("agree within")
    bound = float(s["text"].split()[-1])
    assert bound == pytest.approx(abs(s["mean"]) + s["t_crit"] * s["se"], rel=1e-2)


def test_false_alarm_rate_is_alpha():
    """With no true difference the verdict says 'differ' in a fraction ALPHA of ensembles (t test, K − 1 dof):
    4000 synthetic ensembles of 8 seeds give 40 ± 6.3 false alarms; the bounds are 5 sigma wide."""
    rng = np.random.default_rng(3)
    n = 4000
    alarms = sum(paired_difference(*_ensemble(rng, 8, 0.0))["verdict"] == "differ" for _ in range(n))
    expected = ALPHA * n
    assert abs(alarms - expected) < 5 * math.sqrt(expected)


def test_missing_seeds_are_dropped_and_too_few_are_undecided():
    s = paired_difference(np.array([1.0, np.nan, 3.0, 4.0]), np.array([2.0, 5.0, np.nan, 6.0]))
    assert s["n"] == 2 and s["mean"] == pytest.approx(1.5)
    one = paired_difference(np.array([1.0]), np.array([2.0]))
    assert one["verdict"] == "undecided" and one["n"] == 1


def test_identical_variants_agree_exactly():
    a = np.array([1.0, 2.0, 3.0])
    s = paired_difference(a, a.copy())
    assert s["mean"] == 0.0 and s["se"] == 0.0 and s["verdict"] == "agree"


def test_field_comparison_finds_a_shifted_region_and_not_noise():
    rng = np.random.default_rng(4)
    k, ny, nx = 10, 20, 30
    seeds = rng.normal(0.0, 3.0, (k, ny, nx))
    a = seeds + rng.normal(0.0, 1.0, (k, ny, nx))
    b = seeds + rng.normal(0.0, 1.0, (k, ny, nx))
    a[:, 0, 0] = np.nan  # an empty cell in one seed drops that cell
    null = field_comparison(a, b)
    assert null["n_cells"] == ny * nx - 1
    assert null["mean_z2"] == pytest.approx(null["mean_z2_expected"], rel=0.15)  # (K-1)/(K-3) = 9/7
    assert null["frac_abs_z_gt_3"] == pytest.approx(null["frac_abs_z_gt_3_expected"], abs=0.01)
    b[:, :5, :] += 3.0  # a quarter of the cells flow differently
    shifted = field_comparison(a, b)
    assert shifted["mean_z2"] > 10 * null["mean_z2"]
    assert shifted["frac_abs_z_gt_3"] > 0.2
