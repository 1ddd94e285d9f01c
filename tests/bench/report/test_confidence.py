"""Intervals and tests of the report: the bootstrap interval of a median (coverage, both factors
resampled, infinities, determinism), the Wilson interval and the sign test (against SciPy)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from bench.report.confidence import MIN_UNITS, median_interval, sign_test, wilson_interval


def test_the_median_interval_covers_the_true_median_about_95_percent_of_the_time():
    rng = np.random.default_rng(7)
    covered = [low <= 0.0 <= high for low, high in (median_interval(rng.standard_normal(31)) for _ in range(200))]
    assert 0.9 <= np.mean(covered) <= 0.99


def test_the_median_interval_is_deterministic_and_holds_the_median():
    values = np.random.default_rng(1).exponential(size=40)
    low, high = median_interval(values)
    assert median_interval(values) == (low, high)
    assert low <= np.median(values) <= high and low < high


def test_a_seed_shared_by_every_task_widens_the_interval():
    """5 seeds x 50 tasks where the seed decides the value: resampling tasks alone would claim
    a sharp median; resampling the seeds too shows that 5 seeds cannot pin it."""
    tasks, seeds = np.repeat(np.arange(50), 5), np.tile(np.arange(5), 50)
    values = np.array([0.8, 1.5, 2.1, 1.5, 1.4])[seeds] + 0.01 * np.random.default_rng(0).standard_normal(250)
    tasks_only = median_interval(values, tasks)
    both = median_interval(values, tasks, seeds)
    assert tasks_only[1] - tasks_only[0] < 0.05
    assert both[0] < 1.0 and both[1] > 2.0


def test_too_few_units_give_no_interval_and_failures_count_as_infinity():
    assert median_interval(np.arange(MIN_UNITS - 1.0)) is None
    assert median_interval([1.0, 2.0, 3.0], tasks=["a", "a", "a"], seeds=[0, 1, 2]) is None
    assert median_interval(np.arange(MIN_UNITS, dtype=float)) is not None
    low, high = median_interval([1.0, 2.0, 3.0, 4.0, 5.0, math.inf, math.inf])
    assert low >= 1.0 and high == math.inf
    assert median_interval([math.inf] * 8) == (math.inf, math.inf)


@pytest.mark.parametrize("successes, n", [(0, 1), (5, 10), (20, 20), (0, 250), (249, 250)])
def test_wilson_matches_scipy(successes, n):
    expected = stats.binomtest(successes, n).proportion_ci(method="wilson")
    assert wilson_interval(successes, n) == pytest.approx((expected.low, expected.high), abs=1e-12)
    assert wilson_interval(0, 0) is None


def test_sign_test_ignores_ties_and_matches_the_binomial_test():
    test = sign_test([0.01] * 15 + [-0.02] * 5 + [0.0, 1e-12])
    assert (test.above, test.below, test.ties) == (15, 5, 2)
    assert test.p_value == pytest.approx(stats.binomtest(15, 20).pvalue) and test.significant
    assert not sign_test([0.01, -0.01, 0.02]).significant
    assert sign_test([0.0, 0.0]).p_value == 1.0
