"""Summary statistics: quantiles with infinities, status counts, method aggregates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.report.aggregate import (gap_or_infinity, median_duration_run, method_aggregate, quantiles, spread,
                             status_counts)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=30),
       st.lists(st.floats(0, 1), min_size=1, max_size=5))
def test_quantiles_match_numpy_for_finite_values(values, probabilities):
    assert np.allclose(quantiles(values, probabilities), np.percentile(values, np.multiply(probabilities, 100)),
                       rtol=1e-12, atol=1e-9)


def test_quantiles_treat_infinity_as_the_largest_value():
    q25, median, q75 = quantiles([3.0, math.inf, 1.0, 2.0, math.inf], [0.25, 0.5, 0.75])
    assert (q25, median) == (2.0, 3.0)
    assert q75 == math.inf
    assert quantiles([1.0, math.inf], [0.5])[0] == math.inf
    assert quantiles([math.inf], [0.0, 1.0]).tolist() == [math.inf, math.inf]


def test_spread_of_nothing_is_none_and_of_values_has_quartiles():
    assert spread([]) is None
    s = spread([4.0, 1.0, 3.0, 2.0, 5.0])
    assert (s.n, s.median, s.q25, s.q75, s.best, s.worst, s.iqr) == (5, 3.0, 2.0, 4.0, 1.0, 5.0, 2.0)


def _row(status: str, gap: float | None = None, seed: int = 0, duration: float | None = None, time: float | None = 0.1):
    return {"task": "t", "status": status, "gap": gap, "seed": seed, "duration_s": duration, "planning_time_s": time}


def test_status_counts_list_every_status_with_zeros():
    counts = status_counts([_row("ok"), _row("failed"), _row("ok")])
    assert counts == {"ok": 2, "infeasible": 0, "failed": 1, "timeout": 0, "unjudged": 0}
    with pytest.raises(KeyError):
        status_counts([_row("bogus")])


def test_failures_count_as_infinite_gap_not_dropped():
    rows = [_row("ok", 0.01), _row("ok", 0.03), _row("infeasible", -0.2), _row("timeout", None, time=None)]
    assert gap_or_infinity(rows[2]) == math.inf  # an infeasible run's negative gap is not a result
    aggregate = method_aggregate("m", rows)
    assert aggregate.n == 4 and aggregate.success == 0.5
    assert aggregate.counts == {"ok": 2, "infeasible": 1, "failed": 0, "timeout": 1, "unjudged": 0}
    assert aggregate.gap.best == 0.01 and aggregate.gap.worst == math.inf
    assert aggregate.gap.median == math.inf  # (0.03 + inf) / 2: half the runs failed
    assert aggregate.planning_time.n == 3


def test_median_duration_run_is_the_lower_median_with_seed_ties():
    rows = [_row("ok", seed=s, duration=d) for s, d in [(0, 3.0), (1, 1.0), (2, 2.0), (3, 2.0), (4, None)]]
    assert median_duration_run(rows)["seed"] == 2  # 1.0, 2.0 (s2), 2.0 (s3), 3.0 -> lower median s2
    assert median_duration_run(rows[:3])["seed"] == 2
    assert median_duration_run([rows[4]]) is None
