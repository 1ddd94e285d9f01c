"""How sure a reported figure is: 95 % intervals of a median and of a rate, and the sign test.

- Median: percentile bootstrap that resamples tasks and seeds independently (runs are a
  tasks x seeds grid; neither the runs of a task nor those of a seed are independent). Fixed
  seed, so the same runs give the same interval.
- Rate (feasible runs): Wilson score interval over runs.
- Paired comparison: exact two-sided sign test on independent units (one value per task, or
  per seed when there is one task). Why these and not others: docs/report.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95
#: bootstrap resamples and the generator's seed
RESAMPLES = 2000
SEED = 0
#: fewest distinct tasks or seeds for a median interval
MIN_UNITS = 6
#: |difference| at or below this counts as a tie in the sign test (relative durations)
TIE = 1e-9


def median_interval(values, tasks=None, seeds=None) -> tuple[float, float] | None:
    """95 % bootstrap interval of the median of ``values``, resampling tasks and seeds.

    The runs of a suite are a grid of tasks x seeds, and a seed draws the same random numbers on
    every task, so both are resampled, independently (the two-way "pigeonhole" bootstrap): a
    resample takes each run as often as its task times its seed was drawn.

    Parameters
    ----------
    values : (n,) floats, +inf allowed (a failed run's gap)
    tasks, seeds : (n,) the task and the seed of each value; a factor left None is not
        resampled; both None: every value is its own unit (the ordinary bootstrap)

    Returns
    -------
    (low, high), or None when neither tasks nor seeds have :data:`MIN_UNITS` distinct values
    """
    values = np.asarray(values, dtype=float)
    given = [labels for labels in (tasks, seeds) if labels is not None]
    factors = [_levels(labels) for labels in given] or [(np.arange(len(values)), len(values))]
    if not len(values) or max(levels for _, levels in factors) < MIN_UNITS:
        return None
    rng = np.random.default_rng(SEED)
    order = np.argsort(values, kind="stable")
    # resamples in blocks of at most ~4e6 weights, so that a large suite stays within memory
    block = max(1, min(RESAMPLES, 4_000_000 // len(values)))
    medians = np.concatenate([_resampled_medians(values[order], [(member[order], levels) for member, levels in factors],
                                                 min(block, RESAMPLES - start), rng)
                              for start in range(0, RESAMPLES, block)])
    tail = (1 - LEVEL) / 2  # outward order statistics: no interpolation towards an infinite median
    return float(np.quantile(medians, tail, method="lower")), float(np.quantile(medians, 1 - tail, method="higher"))


def _resampled_medians(ordered: np.ndarray, factors: list[tuple[np.ndarray, int]], count: int,
                       rng: np.random.Generator) -> np.ndarray:
    """Medians of ``count`` resamples of the sorted ``ordered`` (n,) values.

    ``factors``: per factor, (level of each value (n,), number of levels); a resample weighs each
    value by the product over factors of how often its level was drawn. Resamples that drew no
    value at all (possible when tasks x seeds is not a full grid) are left out.
    """
    weights = np.ones((count, len(ordered)), dtype=np.int64)
    for member, levels in factors:
        draws = rng.integers(0, levels, (count, levels)) + levels * np.arange(count)[:, None]
        counts = np.bincount(draws.ravel(), minlength=count * levels).reshape(count, levels)
        weights *= counts[:, member]
    cumulative = np.cumsum(weights, axis=1)
    total = cumulative[:, -1]
    cumulative, total = cumulative[total > 0], total[total > 0]
    low = ordered[np.argmax(cumulative >= ((total + 1) // 2)[:, None], axis=1)]
    high = ordered[np.argmax(cumulative >= (total // 2 + 1)[:, None], axis=1)]
    infinite = np.isinf(low) | np.isinf(high)
    return np.where(infinite, np.inf, 0.5 * (np.where(infinite, 0.0, low) + np.where(infinite, 0.0, high)))


def _levels(labels) -> tuple[np.ndarray, int]:
    """(level index of each value, number of levels) of one factor."""
    _, member = np.unique(np.asarray(list(labels)), return_inverse=True)
    return member, int(member.max()) + 1 if len(member) else 0


def wilson_interval(successes: int, n: int) -> tuple[float, float] | None:
    """95 % Wilson score interval of the rate ``successes / n`` (None when n = 0)."""
    if n == 0:
        return None
    z = stats.norm.ppf(0.5 + LEVEL / 2)
    rate = successes / n
    centre = (rate + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n))
    # exact at the ends: no run failed (succeeded) means the interval reaches 1 (0)
    return (0.0 if successes == 0 else float(centre - half)), (1.0 if successes == n else float(centre + half))


@dataclass(frozen=True)
class SignTest:
    """Exact two-sided sign test of "the median difference is 0".

    Attributes
    ----------
    above, below, ties : units with a difference > TIE, < -TIE, and within TIE
    p_value : two-sided, over the units that are not ties (1.0 when all are ties)
    """

    above: int
    below: int
    ties: int
    p_value: float

    @property
    def significant(self) -> bool:
        """Whether the difference is significant at the 5 % level."""
        return self.p_value < 1 - LEVEL


def sign_test(differences) -> SignTest:
    """The :class:`SignTest` of ``differences`` (one per independent unit)."""
    differences = np.asarray(differences, dtype=float)
    above, below = int(np.sum(differences > TIE)), int(np.sum(differences < -TIE))
    ties = len(differences) - above - below
    p_value = stats.binomtest(above, above + below, 0.5).pvalue if above + below else 1.0
    return SignTest(above, below, ties, float(p_value))
