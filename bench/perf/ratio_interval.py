"""The new/old planning-time ratio of paired rounds and its bootstrap confidence interval.

Round i timed the old and the new code back to back, so its ratio ``new_i / old_i`` cancels
what the machine's load did to both; the estimate is the median of the round ratios, and the
interval is the percentile bootstrap of that median: the rounds are resampled with replacement
(a fixed seed, so the same rounds give the same interval). With few rounds the interval's ends
are close to the smallest and largest round ratios: the lower end exceeds a limit only when
(nearly) every round does.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: bootstrap resamples
RESAMPLES = 10_000
#: the seed of the resampling
SEED = 20240607


@dataclass(frozen=True)
class RatioInterval:
    """new/old with its interval.

    Attributes
    ----------
    ratio : median over rounds of new_i / old_i
    low, high : the interval's ends
    confidence : e.g. 0.95
    round_ratios : (rounds,) tuple, new_i / old_i
    """

    ratio: float
    low: float
    high: float
    confidence: float
    round_ratios: tuple


def paired_ratio(old_s, new_s, confidence: float = 0.95, resamples: int = RESAMPLES,
                 seed: int = SEED) -> RatioInterval:
    """The ratio of paired round times and its bootstrap interval.

    Parameters
    ----------
    old_s, new_s : (rounds,) per-round times of the old and the new code, s (> 0), paired by
        index
    confidence : the interval's coverage, in (0, 1)
    resamples : bootstrap resamples
    seed : the resampling's seed
    """
    old, new = np.asarray(old_s, dtype=float), np.asarray(new_s, dtype=float)
    if old.shape != new.shape or old.ndim != 1 or len(old) < 1 or not (np.all(old > 0) and np.all(new > 0)):
        raise ValueError("paired_ratio: expected two equally long 1-D arrays of positive times")
    ratios = new / old
    picks = np.random.default_rng(seed).integers(0, len(ratios), size=(resamples, len(ratios)))
    medians = np.median(ratios[picks], axis=1)
    tail = (1.0 - confidence) / 2.0
    low, high = np.quantile(medians, [tail, 1.0 - tail])
    return RatioInterval(float(np.median(ratios)), float(low), float(high), confidence,
                         tuple(float(r) for r in ratios))
