"""bspline-de: differential evolution (SciPy) over exactly bspline-ga's decoded genes and fitness.

The search space, the fitness, the winner's dense re-check and the trajectory are bspline-ga's own
code (:meth:`methods.bspline_ga.BSplineGAPlanner.search_space`,
:func:`methods.bspline_ga.family_plan`); only the optimiser differs:
``scipy.optimize.differential_evolution``, vectorised (the fitness is called once per generation
with the whole population), ``updating="deferred"``, no gradient polish (it would spend evaluations
outside the budget on a fitness that is not smooth), no early stop (``tol = atol = 0``).

- Population: ``population`` individuals, a Latin hypercube over the box drawn from the seed.
- Budget: ``evaluations // population - 1`` generations after the initial population, so at most
  ``evaluations`` evaluations (SciPy has no ``maxfun`` for this solver: its budget is counted in
  generations).
- Bounds: SciPy's rule: a trial coordinate outside the box is redrawn uniformly inside it.

Usage: ``BSplineDePlanner(time_range=(0.8, 1.25)).plan(problem, seed=0)``; every option is a
field of :class:`BSplineDeOptions`. Measurements: ``docs/methods.md#bspline-cmaes-and-bspline-de``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from methods.family_search import BestSoFar, FamilyOptions, search
from methods.options import build_options
from methods.plan import Plan
from methods.problem import Problem

#: the value DE is given for an individual the fitness's own check rejected (SciPy wants finite values)
_REJECTED = 1e30


@dataclass(frozen=True)
class BSplineDeOptions(FamilyOptions):
    """Options of :class:`BSplineDePlanner`.

    Attributes
    ----------
    population : individuals per generation
    strategy : SciPy's mutation strategy ("rand1bin": DE/rand/1/bin, "best1bin", ...)
    mutation : differential weight F, or (low, high) for dithering (a new F per generation)
    recombination : crossover probability CR
    evaluations, time_range, derived_band, shape_range, per_joint, samples, margin : the budget,
        the family and its fitness (:class:`methods.family_search.FamilyOptions`)
    """

    population: int = 20
    strategy: str = "rand1bin"
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.9


#: SciPy's strategies that take one population-sized array of random indices per generation
STRATEGIES = ("best1bin", "best1exp", "rand1bin", "rand1exp", "rand2bin", "rand2exp", "randtobest1bin",
              "randtobest1exp", "currenttobest1bin", "currenttobest1exp", "best2bin", "best2exp")


class BSplineDePlanner:
    """Time-optimal trajectory by differential evolution over bspline-ga's genes (``bspline-de``).

    ``Plan.stats``: the record of :meth:`methods.family_search.BestSoFar.plan` and ``generations``
    (SciPy's ``maxiter``).
    """

    name = "bspline-de"
    stochastic = True
    Options = BSplineDeOptions

    def __init__(self, **options):
        """Raises ValueError for an unknown option, a wrong type or a value out of range."""
        self.options = build_options(self.Options, options)
        o = self.options
        if o.population < 5 or o.evaluations < 2 * o.population:
            raise ValueError(f"need population >= 5 and evaluations >= 2 x population, got {o.population} "
                             f"and {o.evaluations}")
        if o.strategy not in STRATEGIES:
            raise ValueError(f"strategy must be one of {', '.join(STRATEGIES)}, got {o.strategy!r}")
        if not (0 <= o.mutation[0] <= o.mutation[1] < 2) or not 0 <= o.recombination <= 1:
            raise ValueError(f"need 0 <= mutation low <= high < 2 and 0 <= recombination <= 1, got {o.mutation} "
                             f"and {o.recombination}")
        self.family = o.family_planner()

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        return search(self.family, problem, seed, self._optimise)

    def _optimise(self, layout, fitness, record: BestSoFar, rng: np.random.Generator) -> tuple[np.ndarray, dict]:
        """SciPy's differential evolution over ``layout``'s box for the budget's generations (the
        ``optimise`` of :func:`methods.family_search.search`)."""
        from scipy.optimize import differential_evolution  # here: scipy.stats (qmc) takes ~1 s to
        from scipy.stats import qmc  # import, which every process importing methods would pay

        o = self.options

        def objective(columns: np.ndarray) -> np.ndarray:  # (genes, pop) -> (pop,): SciPy's vectorised form
            values = np.ascontiguousarray(columns.T)
            durations = record.add(values, fitness.evaluate(values))
            return np.where(np.isfinite(durations), durations, _REJECTED)

        initial = qmc.scale(qmc.LatinHypercube(d=len(layout.low), rng=rng).random(o.population), layout.low, layout.high)
        generations = o.evaluations // o.population - 1
        mutation = o.mutation[0] if o.mutation[0] == o.mutation[1] else tuple(o.mutation)
        differential_evolution(objective, list(zip(layout.low, layout.high)), strategy=o.strategy,
                               maxiter=generations, init=initial, mutation=mutation,
                               recombination=o.recombination, tol=0.0, atol=0.0, polish=False, rng=rng,
                               updating="deferred", vectorized=True)
        return initial[0], {"generations": generations}
