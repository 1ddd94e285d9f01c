"""Summary statistics over runs, in the OMPL / Planner Arena spirit: failures are counted.

A run that gave no feasible trajectory has no meaningful duration, so in the aggregate of a
quality figure (the gap) it counts as +infinity: it is not dropped, and a method that fails in
more than half of its runs has an infinite median.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bench.report.confidence import median_interval, wilson_interval
from bench.sweep.results_file import STATUSES


def quantiles(values, probabilities) -> np.ndarray:
    """Linear-interpolation quantiles that allow +infinity among the values.

    Parameters
    ----------
    values : (n,) floats, n >= 1, possibly +inf
    probabilities : (k,) in [0, 1]

    Returns
    -------
    (k,) quantiles; +inf where the interpolation touches an infinite value
    """
    ordered = np.sort(np.asarray(values, dtype=float))
    position = np.asarray(probabilities, dtype=float) * (len(ordered) - 1)
    low = np.floor(position).astype(int)
    high = np.ceil(position).astype(int)
    fraction = position - low
    below, above = ordered[low], ordered[high]
    finite = np.isfinite(below) & np.isfinite(above)
    step = np.subtract(above, below, out=np.zeros_like(above), where=finite)
    interpolated = np.where(finite, below + fraction * step, np.inf)
    return np.where(fraction == 0.0, below, interpolated)


@dataclass(frozen=True)
class Spread:
    """Distribution of one figure over runs.

    Attributes
    ----------
    n : number of values
    median, q25, q75 : quartiles (IQR = q75 - q25)
    best, worst : minimum and maximum
    """

    n: int
    median: float
    q25: float
    q75: float
    best: float
    worst: float

    @property
    def iqr(self) -> float:
        return self.q75 - self.q25 if math.isfinite(self.q75) else math.inf


def spread(values) -> Spread | None:
    """The :class:`Spread` of ``values`` (None when there are none)."""
    values = [float(v) for v in values]
    if not values:
        return None
    q25, median, q75, best, worst = quantiles(values, [0.25, 0.5, 0.75, 0.0, 1.0])
    return Spread(len(values), float(median), float(q25), float(q75), float(best), float(worst))


def status_counts(rows: list[dict]) -> dict[str, int]:
    """Number of runs per status, every status present (zeros included), in STATUSES order."""
    counts = dict.fromkeys(STATUSES, 0)
    for row in rows:
        counts[row["status"]] += 1
    return counts


def gap_or_infinity(row: dict) -> float:
    """The run's gap to the bound when it is ok, +inf when it did not give a feasible motion."""
    if row["status"] == "ok" and row.get("gap") is not None:
        return float(row["gap"])
    return math.inf


@dataclass(frozen=True)
class MethodAggregate:
    """A method's runs over a whole suite.

    Attributes
    ----------
    method : the method label
    counts : runs per status (ok / infeasible / failed / timeout)
    gap : Spread of the gap over every run, non-ok runs counted as +inf
    planning_time : Spread of the planning time, s, over the runs that report one
    gap_interval, time_interval : 95 % intervals of those medians (tasks and seeds resampled), or None
    success_interval : 95 % Wilson interval of the success rate
    """

    method: str
    counts: dict[str, int]
    gap: Spread
    planning_time: Spread | None
    gap_interval: tuple[float, float] | None = None
    time_interval: tuple[float, float] | None = None
    success_interval: tuple[float, float] | None = None

    @property
    def n(self) -> int:
        return sum(self.counts.values())

    @property
    def success(self) -> float:
        """Fraction of runs that are ok (judge-feasible)."""
        return self.counts["ok"] / self.n


def method_aggregate(method: str, rows: list[dict]) -> MethodAggregate:
    """The :class:`MethodAggregate` of the runs ``rows`` (at least one) of one method."""
    timed = [row for row in rows if row["planning_time_s"] is not None]
    times = [row["planning_time_s"] for row in timed]
    gaps = [gap_or_infinity(row) for row in rows]
    counts = status_counts(rows)
    return MethodAggregate(method, counts, spread(gaps), spread(times), median_interval(gaps, *_factors(rows)),
                           median_interval(times, *_factors(timed)) if timed else None,
                           wilson_interval(counts["ok"], len(rows)))


def _factors(rows: list[dict]) -> tuple[list[str], list[int]]:
    """The task and the seed of every run (what :func:`median_interval` resamples)."""
    return [row["task"] for row in rows], [row["seed"] for row in rows]


def median_duration_run(rows: list[dict]) -> dict | None:
    """The run of median duration among those that have a duration (the lower median for an
    even count; ties broken by seed); None when no run has one."""
    timed = sorted((row for row in rows if row.get("duration_s") is not None),
                   key=lambda row: (row["duration_s"], row["seed"]))
    return timed[(len(timed) - 1) // 2] if timed else None
