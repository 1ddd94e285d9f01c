"""What the optimisers over bspline-ga's genes share besides the GA's own code (``bspline-cmaes``,
``bspline-de``): the options that select the family and its fitness (:class:`FamilyOptions`), and
the best-so-far record (:class:`BestSoFar`), and the plan around the optimiser (:func:`search`).

The record accounts every evaluated batch, keeps the best individual the fitness's own check
accepted and writes the convergence history under bspline-ga's keys (``evaluations``,
``best_feasible_duration_s``; the report's convergence figure reads them), one entry where the
best so far improved and one at the end: the same step function as one entry per generation, in
far fewer numbers. Its :meth:`BestSoFar.plan` hands the winner to bspline-ga's
:func:`~methods.bspline_ga.family_plan`.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from methods import bspline_ga
from methods.ga_options import MAX_EVALUATIONS, MAX_POPULATION, BSplineGAOptions
from methods.options import check_ranges
from methods.plan import Plan
from methods.problem import Problem


@dataclass(frozen=True)
class FamilyOptions:
    """The budget (``evaluations``, fitness evaluations, bspline-ga's 10,000 by default), and the
    searched family and its fitness as :class:`methods.ga_options.BSplineGAOptions` gives them (same
    defaults): ``time_range``, ``derived_band``, ``shape_range``, ``per_joint``, ``samples``, ``margin``."""

    evaluations: int = 10_000
    time_range: tuple[float, float] = BSplineGAOptions.time_range
    derived_band: bool = BSplineGAOptions.derived_band
    shape_range: float = BSplineGAOptions.shape_range
    per_joint: bool = BSplineGAOptions.per_joint
    samples: int = BSplineGAOptions.samples
    margin: float = BSplineGAOptions.margin

    def family_planner(self) -> bspline_ga.BSplineGAPlanner:
        """bspline-ga with these options: its ``search_space`` is what the optimiser searches
        (and its constructor checks them); ``evaluations`` and ``population`` checked against
        bspline-ga's bounds of its budget and population (:data:`methods.ga_options.MAX_EVALUATIONS`)."""
        check_ranges(self, {"evaluations": (None, MAX_EVALUATIONS), "population": (None, MAX_POPULATION)})
        return bspline_ga.BSplineGAPlanner(**{field.name: getattr(self, field.name)
                                              for field in dataclasses.fields(FamilyOptions)
                                              if field.name != "evaluations"})


def search(family: bspline_ga.BSplineGAPlanner, problem: Problem, seed: int, optimise: Callable) -> Plan:
    """The plan of one optimiser over ``family``'s genes (:meth:`~methods.bspline_ga.BSplineGAPlanner.search`:
    the stationary case, the refusal, the search space from ``seed``), its best so far rebuilt by
    :meth:`BestSoFar.plan`.

    Parameters
    ----------
    optimise : ``optimise(layout, fitness, record, rng) -> (fallback, stats)``: spends the budget,
        accounting every evaluated batch in ``record`` (:class:`BestSoFar`); ``fallback``
        (genes,) decoded genes to return when nothing was feasible, ``stats`` its own figures
    """
    def run(problem: Problem, layout, fitness, rng: np.random.Generator, started: float) -> Plan:
        record = BestSoFar(started)
        fallback, stats = optimise(layout, fitness, record, rng)
        return record.plan(problem, fitness, fallback, stats)

    return family.search(problem, seed, run)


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
        evaluation : their :class:`methods.ga_fitness.Evaluation`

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

    def plan(self, problem: Problem, fitness, fallback: np.ndarray, stats: dict) -> Plan:
        """The plan of the best individual (``fallback``, decoded genes, when none was feasible), by
        :func:`methods.bspline_ga.family_plan`; ``stats`` (the optimiser's own) join the record's."""
        found = self.values is not None
        winner = self.values if found else fallback
        stats = {**self.stats(), **stats, "fitness": float(fitness.evaluate(winner[None]).fitness[0])}
        return bspline_ga.family_plan(problem, fitness, winner, found, stats, self.started)

    def stats(self) -> dict:
        """``history`` ({evaluations, best_feasible_duration_s}), ``generation_clock_s`` (s since
        the plan began, at each entry: a timing, kept outside the reproducible history) and
        ``evaluations``; the last entry is at the last evaluation."""
        if self.values is not None and self._evaluations[-1] != self.evaluations:
            self._record()
        return {"history": {"evaluations": list(self._evaluations), "best_feasible_duration_s": list(self._durations)},
                "generation_clock_s": list(self._clock), "evaluations": self.evaluations}
