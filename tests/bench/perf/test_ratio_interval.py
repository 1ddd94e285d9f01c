"""The paired ratio and its bootstrap interval: load that slows both sides of a round cancels,
the same rounds give the same interval, and with few rounds the lower end is one of the
smallest round ratios (so one fast or slow round alone decides nothing)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.perf.ratio_interval import paired_ratio


def test_load_that_hits_both_sides_of_a_round_cancels():
    old = np.array([0.08, 0.17, 0.09, 0.21, 0.12, 0.30])  # s: the machine's load varied 4x
    result = paired_ratio(old, 1.5 * old)
    assert result.ratio == pytest.approx(1.5) and result.low == pytest.approx(1.5) and result.high == pytest.approx(1.5)
    assert result.round_ratios == pytest.approx((1.5,) * 6) and result.confidence == 0.95


def test_the_lower_end_needs_nearly_every_round():
    ratios = np.arange(1.0, 9.0)  # 8 rounds with ratios 1 .. 8
    result = paired_ratio(np.ones(8), ratios)
    assert result.ratio == 4.5
    assert result.low == 2.0 and result.high == 7.0  # the second smallest and the second largest
    three = paired_ratio(np.ones(3), [2.0, 2.5, 9.0])
    assert three.low == 2.0 and three.high == 9.0  # with 3 rounds: the smallest and the largest


def test_a_fixed_seed_gives_the_same_interval():
    rng = np.random.default_rng(1)
    old, new = rng.uniform(0.05, 0.1, 7), rng.uniform(0.05, 0.1, 7)
    assert paired_ratio(old, new) == paired_ratio(old, new)


@pytest.mark.parametrize("old, new", [([1.0, 2.0], [1.0]), ([], []), ([1.0, 0.0], [1.0, 1.0]),
                                      ([[1.0]], [[1.0]])])
def test_bad_times_are_refused(old, new):
    with pytest.raises(ValueError, match="positive times"):
        paired_ratio(old, new)
