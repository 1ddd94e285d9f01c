"""The best-so-far record of an optimiser over bspline-ga's genes (``bspline-cmaes``, ``bspline-de``).

It accounts every evaluated batch, keeps the best individual the fitness's own check accepted and
writes the convergence history under bspline-ga's keys (``evaluations``, ``best_feasible_duration_s``;
the report's convergence figure reads them), one entry where the best so far improved and one at
the end: the same step function as one entry per generation, in far fewer numbers.
"""

from __future__ import annotations

import math
import time

import numpy as np


class BestSoFar:
    """Best feasible individual seen, evaluations made, and the history of both.

    Parameters
    ----------
    started : ``time.perf_counter()`` when the plan began (the clock of the history)
    """

    def __init__(self, started: float):
        self.started = started
        self.duration = math.inf
        self.values: np.ndarray | None = None
        self.evaluations = 0
        self._evaluations: list[int] = []
        self._durations: list[float] = []
        self._clock: list[float] = []

    def add(self, values: np.ndarray, evaluation) -> np.ndarray:
        """Account one evaluated batch.

        Parameters
        ----------
        values : (pop, genes) decoded genes
        evaluation : their :class:`methods.bspline_ga.Evaluation`

        Returns
        -------
        (pop,) s, the durations, inf where the fitness's own check rejected the individual
        """
        durations = np.where(evaluation.feasible, evaluation.durations, np.inf)
        self.evaluations += len(values)
        index = int(np.argmin(durations))
        if durations[index] < self.duration:
            self.duration, self.values = float(durations[index]), values[index].copy()
            self._record()
        return durations

    def _record(self) -> None:
        self._evaluations.append(self.evaluations)
        self._durations.append(self.duration)
        self._clock.append(round(time.perf_counter() - self.started, 6))

    def stats(self) -> dict:
        """``history`` ({evaluations, best_feasible_duration_s}), ``generation_clock_s`` (s since
        the plan began, at each entry: a timing, kept outside the reproducible history) and
        ``evaluations``; the last entry is at the last evaluation."""
        if self.values is not None and self._evaluations[-1] != self.evaluations:
            self._record()
        return {"history": {"evaluations": list(self._evaluations), "best_feasible_duration_s": list(self._durations)},
                "generation_clock_s": list(self._clock), "evaluations": self.evaluations}
