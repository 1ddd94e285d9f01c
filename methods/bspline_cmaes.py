"""bspline-cmaes: CMA-ES (the ``cmaes`` package) over exactly bspline-ga's decoded genes and fitness.

The search space, the fitness (exact maxima, every individual time-scaled onto the limits), the
winner's dense re-check and the trajectory are bspline-ga's own code
(:meth:`methods.bspline_ga.BSplineGAPlanner.search_space`, :func:`methods.bspline_ga.family_plan`);
only the optimiser differs. CMA-ES searches the unit cube, mapped linearly onto the genes' box.

- Bounds: a sample outside the cube is folded back into it by reflection at its faces
  (z -> |z| on [-1, 1], periodic with period 2), and CMA-ES is told the sample it drew with the
  duration of the reflected point, so every evaluated point lies in the box and the search
  distribution never sees a clipped or resampled point.
- Restarts (IPOP): a run stops when its best duration improved by at most
  :data:`STALL_TOLERANCE` (relative) over the last ``10 + ceil(30 n / population)``
  generations, or when ``cmaes`` says it should stop (asked every :data:`STOP_CHECK`
  generations); the next run starts from a uniformly random mean with twice the population,
  until the budget is spent. The first run's mean is uniformly random too: the box's centre
  has a uniform time law, a saddle of the duration.
- Budget: whole generations while fewer than ``evaluations`` have been made, so at most
  ``evaluations + population`` (of the last run) in all.

Usage: ``BSplineCmaesPlanner(time_range=(0.8, 1.25)).plan(problem, seed=0)``; every option is
a field of :class:`BSplineCmaesOptions`. Measurements: ``docs/methods.md#bspline-cmaes-and-bspline-de``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from methods.family_search import BestSoFar, FamilyOptions, search
from methods.options import build_options
from methods.plan import Plan
from methods.problem import Problem

if TYPE_CHECKING:
    import cmaes

#: a run has stalled when its best duration improved by at most this (relative) over its window
STALL_TOLERANCE = 1e-6
#: generations between two of ``cmaes``' own stop tests (each costs about a third of a ``tell``)
STOP_CHECK = 10


@dataclass(frozen=True)
class BSplineCmaesOptions(FamilyOptions):
    """Options of :class:`BSplineCmaesPlanner`.

    Attributes
    ----------
    population : individuals per generation of the first run (each restart doubles it)
    sigma : initial step size, in units of the box's width (CMA-ES searches the unit cube)
    restarts : restart with twice the population when a run stalls (IPOP-CMA-ES)
    evaluations, time_range, derived_band, shape_range, per_joint, samples, margin : the budget,
        the family and its fitness (:class:`methods.family_search.FamilyOptions`)
    """

    population: int = 40
    sigma: float = 0.15
    restarts: bool = True


class BSplineCmaesPlanner:
    """Time-optimal trajectory by IPOP-CMA-ES over bspline-ga's genes (``bspline-cmaes``).

    ``Plan.stats``: the record of :meth:`methods.family_search.BestSoFar.plan` (history, clock,
    evaluations, genome, dense check ...) and ``runs``, the population and evaluations of every
    CMA-ES run.
    """

    name = "bspline-cmaes"
    stochastic = True
    Options = BSplineCmaesOptions

    def __init__(self, **options):
        """Raises ValueError for an unknown option, a wrong type or a value out of range."""
        self.options = build_options(self.Options, options)
        o = self.options
        if o.evaluations < 1 or o.population < 2:
            raise ValueError(f"need evaluations >= 1 and population >= 2, got {o.evaluations} and {o.population}")
        if not 0 < o.sigma <= 1:
            raise ValueError(f"sigma must be in (0, 1] (a fraction of the box), got {o.sigma}")
        self.family = o.family_planner()

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        return search(self.family, problem, seed, self._optimise)

    def _optimise(self, layout, fitness, record: BestSoFar, rng: np.random.Generator) -> tuple[np.ndarray, dict]:
        """IPOP-CMA-ES in the unit cube over ``layout``'s box until the budget is spent (the
        ``optimise`` of :func:`methods.family_search.search`)."""
        import cmaes  # here, not at the top: it imports scipy.stats (~1 s), which every process
        # importing methods would pay (sweep and Dask workers, restarted ones too)

        low, width = layout.low, layout.high - layout.low
        o = self.options
        dimension = len(low)
        runs, population = [], o.population
        mean = rng.uniform(0.0, 1.0, dimension)  # not the box's centre: its uniform time law is a saddle
        while record.evaluations < o.evaluations:
            optimizer = cmaes.CMA(mean=mean, sigma=o.sigma, population_size=population,
                                  seed=int(rng.integers(2**31)))
            window = 10 + math.ceil(30 * dimension / population)
            run_best, run_start = [], record.evaluations
            while record.evaluations < o.evaluations:
                drawn = ask(optimizer, population)
                values = low + width * reflect(drawn)
                durations = record.add(values, fitness.evaluate(values))
                optimizer.tell(list(zip(drawn, durations)))
                run_best.append(min([float(durations.min()), *run_best[-1:]]))
                stalled = (len(run_best) > window
                           and run_best[-window - 1] - run_best[-1] <= STALL_TOLERANCE * run_best[-1])
                if stalled or (len(run_best) % STOP_CHECK == 0 and optimizer.should_stop()):
                    break
            runs.append({"population": population, "evaluations": record.evaluations - run_start})
            if not o.restarts:
                break
            population, mean = 2 * population, rng.uniform(0.0, 1.0, dimension)
        # with no feasible individual at all, the point of the last mean
        return low + width * reflect(optimizer.mean[None])[0], {"runs": runs}


def ask(optimizer: "cmaes.CMA", count: int) -> np.ndarray:
    """``count`` samples of ``optimizer`` at once: the same numbers as ``count`` calls of its
    ``ask()`` (an optimizer without bounds draws one standard normal vector per call from its
    RandomState, in order), in one matrix product instead of ``count`` Python calls.

    Reads ``cmaes.CMA``'s eigen decomposition, step size and generator (cmaes 0.13, pinned; the
    tests check it against ``ask()``).

    Returns
    -------
    (count, dim)
    """
    B, D = optimizer._eigen_decomposition()
    z = optimizer._rng.randn(count, optimizer.dim)
    return optimizer.mean + optimizer._sigma * (z * D) @ B.T


def reflect(z: np.ndarray) -> np.ndarray:
    """Points of R^n folded into the unit cube by reflection at its faces (period 2 per coordinate)."""
    folded = np.mod(z, 2.0)
    return np.where(folded > 1.0, 2.0 - folded, folded)
