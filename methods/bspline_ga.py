"""The paper's method (secs. 4-6): a genetic algorithm over the parametric cubic B-spline.

Four planners share one class, :class:`BSplineGAPlanner`, and differ only in their options
(:mod:`methods.ga_options`) and genome layout (:mod:`methods.ga_layouts`: how a decoded genome
becomes the time control points T and joint control points Q):

- ``bspline-ga``: Q clamped at both ends (rest to rest), 4 shape genes (the third differences
  of the interior ratio control points; one set for every joint, or one per joint with
  ``per_joint=True``) and 9 time genes, 13 genes x 10 bits;
- ``bspline-ga-paper``: the paper's eq. (9) path-point interpolation, binary coding, penalty
  fitness without time scaling, as written;
- ``bspline-uniform`` / ``bspline-random`` (Table 4, exps. 2, 3): fixed uniform / seeded random
  interior ratios, only the time genes searched.

Fitness: the paper's eqs. (15)-(16) with exact maxima, every individual time-scaled onto the
limits by default (:mod:`methods.ga_fitness`). The time genes decode onto a band around the
uniform time law derived from each joint's own closed-form optimum (:func:`time_genes_range`,
:func:`minimum_durations`); the winner is re-measured densely and rebuilt by
:func:`family_plan`, which ``bspline-cmaes`` and ``bspline-de`` share.

Usage: ``BSplineGAPlanner(population=100, generations=100).plan(problem, seed=0)``. Every
option is a field of :class:`methods.ga_options.BSplineGAOptions`. How exact the fitness is,
where the defaults depart from the paper and the measurements behind them:
``docs/methods.md#bspline-ga``.
"""

from __future__ import annotations

import time

import numpy as np

from methods import bspline, ga
from methods.ga_fitness import PenaltyFitness
from methods.ga_layouts import INTERIOR, SEGMENTS, ClampedLayout, FixedShape, PathPointLayout, ThirdDifferenceShape
from methods.ga_options import (BSplineGAOptions, BSplineGAPaperOptions, BSplineRandomOptions, BSplineSearchOptions,
                                check_search_options)
from methods.options import build_options
from methods.plan import Plan, PlanStatus, stationary_plan
from methods.problem import Problem
from methods.torque_scaling import rest_violation


def minimum_durations(problem: Problem) -> np.ndarray:
    """Each joint's own time-optimal jerk-limited rest-to-rest duration, closed form.

    The classical three cases of the symmetric S-curve: cruise at the velocity limit; the
    acceleration limit reached but not the velocity limit; neither reached.

    Returns
    -------
    (dof,) s
    """
    d = np.abs(problem.displacement)
    v, a, j = problem.velocity, problem.acceleration, problem.jerk
    ramp = np.where(v * j >= a * a, v / a + a / j, 2 * np.sqrt(v / j))  # time to reach v
    cruise = ramp + d / v
    peak = a / 2 * (np.sqrt((a / j) ** 2 + 4 * d / a) - a / j)  # peak velocity, a reached
    accelerating = 2 * (peak / a + a / j)
    short = 4 * np.cbrt(d / (2 * j))
    return np.where(d >= v * ramp, cruise, np.where(peak * j >= a * a, accelerating, short))


def jerk_phase_durations(problem: Problem) -> np.ndarray:
    """The duration of one jerk phase (the time from zero to peak acceleration) of each joint's
    own time-optimal rest-to-rest profile (:func:`minimum_durations`), closed form.

    Returns
    -------
    (dof,) s
    """
    d = np.abs(problem.displacement)
    v, a, j = problem.velocity, problem.acceleration, problem.jerk
    reaches_a_before_v = v * j >= a * a
    ramp = np.where(reaches_a_before_v, v / a + a / j, 2 * np.sqrt(v / j))
    cruise_phase = np.where(reaches_a_before_v, a / j, np.sqrt(v / j))
    peak = a / 2 * (np.sqrt((a / j) ** 2 + 4 * d / a) - a / j)
    return np.where(d >= v * ramp, cruise_phase, np.where(peak * j >= a * a, a / j, np.cbrt(d / (2 * j))))


class BSplineGAPlanner:
    """Time-optimal trajectory by the paper's GA over the clamped 7-segment B-spline (``bspline-ga``)."""

    name = "bspline-ga"
    stochastic = True
    Options = BSplineGAOptions

    def __init__(self, **options):
        """Raises ValueError for an unknown option, a wrong type or a value out of range."""
        self.options = build_options(self.Options, options)
        check_search_options(self.options)
        self.settings = ga.GASettings(self.options.population, self.options.generations, self.options.crossover,
                                      self.options.mutation, self.options.bits, self.options.coding)

    def layout(self, problem: Problem, time_range, rng: np.random.Generator):
        """The genome layout for ``problem``; ``time_range`` is already in s."""
        columns = problem.dof if self.options.per_joint else 1
        return ClampedLayout(ThirdDifferenceShape(columns, self.options.shape_range, self.options.joint_deviation),
                             time_range)

    def refusal(self, problem: Problem) -> str:
        """Why no plan is attempted, "" when one is: under torque limits with time scaling, gravity
        alone breaking a torque limit at rest (no time scale can help; :func:`rest_violation`)."""
        if problem.torque is not None and self.options.time_scaling:
            return rest_violation(problem)
        return ""

    def search_space(self, problem: Problem, rng: np.random.Generator):
        """The genome layout (its box: ``layout.low``, ``layout.high``) and the fitness that this
        planner's options give ``problem``: what any optimiser over these decoded genes searches
        (``bspline-cmaes``, ``bspline-de`` use bspline-ga's)."""
        derived = getattr(self.options, "derived_band", False)
        layout = self.layout(problem, time_genes_range(problem, self.options.time_range, derived), rng)
        return layout, PenaltyFitness(problem, layout, self.options)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        return self.search(problem, seed, self._run_ga)

    def search(self, problem: Problem, seed: int, optimise) -> Plan:
        """The plan of an optimiser over this planner's genes: a stationary problem and
        :meth:`refusal` answered first, then the search space (:meth:`search_space`) drawn from
        ``seed`` and handed to ``optimise(problem, layout, fitness, rng, started) -> Plan`` (the GA's own, or
        ``bspline-cmaes``' and ``bspline-de``'s through :func:`methods.family_search.search`);
        ``started`` is the ``time.perf_counter()`` of the plan's start."""
        started = time.perf_counter()
        if problem.is_stationary:
            return stationary_plan(problem, started)
        if message := self.refusal(problem):
            return Plan(None, time.perf_counter() - started, PlanStatus.FAILED, {}, message)
        rng = np.random.default_rng(seed)
        layout, fitness = self.search_space(problem, rng)
        return optimise(problem, layout, fitness, rng, started)

    def _run_ga(self, problem: Problem, layout, fitness: "PenaltyFitness", rng: np.random.Generator,
                started: float) -> Plan:
        """The GA over ``layout``'s box, its winner rebuilt by :func:`family_plan`."""
        result = ga.run(fitness, layout.low, layout.high, self.settings, rng)
        found_feasible = result.best_feasible_values is not None
        best_durations, best_feasible_durations = _history_durations(fitness, result.history_values,
                                                                     result.history_feasible_values)
        stats = {
            "history": {"best_fitness": result.history_fitness.tolist(),
                        "best_duration_s": best_durations,
                        "best_feasible_duration_s": best_feasible_durations,
                        "evaluations": result.history_evaluations.tolist()},
            # the GA's own clock at each generation's end: a timing, so outside the reproducible history
            "generation_clock_s": np.round(result.history_elapsed_s, 6).tolist(),
            "evaluations": result.evaluations,
            "fitness": result.best_feasible_fitness if found_feasible else result.best_fitness,
        }
        winner = result.best_feasible_values if found_feasible else result.best_values
        return family_plan(problem, fitness, winner, found_feasible, stats, started)


def time_genes_range(problem: Problem, time_range, derived: bool = False) -> tuple[float, float]:
    """The decoding range of every time gene, s: ``time_range`` x h, h = D*/7 with D* the slowest
    joint's own minimum duration (:func:`minimum_durations`).

    With ``derived`` the range is widened to contain [1/w, w] x h, w = sqrt(h / t_j), t_j the
    jerk phase of that joint's own optimum (:func:`jerk_phase_durations`): the band's
    longest / shortest increment is then at least h / t_j, so segments as short as the optimum's
    jerk phases fit beside nominal ones (docs/methods.md: why, and what it changes)."""
    durations = minimum_durations(problem)
    slowest = int(np.argmax(durations))
    nominal = float(durations[slowest]) / SEGMENTS
    low, high = time_range
    if derived:
        width = float(np.sqrt(nominal / jerk_phase_durations(problem)[slowest]))
        low, high = min(low, 1 / width), max(high, width)
    return low * nominal, high * nominal


def family_plan(problem: Problem, fitness: "PenaltyFitness", winner: np.ndarray, found_feasible: bool,
                stats: dict, started: float) -> Plan:
    """The plan of an optimiser's winner: decoded, measured and time-scaled by ``fitness``, re-measured
    densely (:meth:`PenaltyFitness.dense_check`) and rebuilt as the B-spline trajectory; shared by
    every optimiser over these genes (GA, CMA-ES, DE).

    Parameters
    ----------
    winner : (genes,) decoded genes
    found_feasible : whether the optimiser's own check accepted ``winner``
    stats : the optimiser's own figures (``history``, ``evaluations`` ...), JSON-ready; extended
        with ``genome``, ``time_scale``, ``feasible_by_own_check``, ``dense_check`` and
        ``decoding_ranges``
    started : ``time.perf_counter()`` when ``plan`` began
    """
    layout = fitness.layout
    chosen = fitness.evaluate(winner[None])
    T, dense_check = fitness.dense_check(chosen.T, chosen.R)
    clear = not problem.obstacles or bool(chosen.feasible[0])  # its own sampled clearance check
    feasible = dense_check["feasible"] and clear
    trajectory = bspline.ParametricBSplineTrajectory(T[0], problem.q_start + chosen.R[0] * problem.displacement)
    stats.update({
        "genome": layout.describe(winner),
        "time_scale": float(PenaltyFitness.durations(T)[0]
                            / PenaltyFitness.durations(layout.control_points(winner[None])[0])[0]),
        "feasible_by_own_check": feasible,
        "dense_check": dense_check,
        "decoding_ranges": {"low": layout.low.tolist(), "high": layout.high.tolist()},
    })
    met = "met the limits and kept the clearance" if problem.obstacles else "met the limits"
    message = ("" if feasible else "the returned individual exceeds the limits by the method's own dense check"
               if found_feasible else f"no individual {met} by the method's own check; returning the fittest")
    return Plan(trajectory, time.perf_counter() - started, PlanStatus.OK, stats, message)


def _history_durations(fitness, best: np.ndarray, best_feasible: np.ndarray):
    """Durations, s, per generation of the best individual (``best``: (generations, genes)) and of
    the best-so-far one the GA's own check called feasible (``best_feasible``: NaN rows before the
    first; None there), both from one evaluation: two lists."""
    found = ~np.isnan(best_feasible).any(axis=1)
    durations = fitness.evaluate(np.concatenate([best, best_feasible[found]])).durations
    feasible = [None] * len(best_feasible)
    for index, value in zip(np.flatnonzero(found), durations[len(best):]):
        feasible[index] = float(value)
    return durations[:len(best)].tolist(), feasible


class BSplineGAPaperPlanner(BSplineGAPlanner):
    """The paper's literal eq. (9) path-point interpolation (``bspline-ga-paper``); not rest-to-rest."""

    name = "bspline-ga-paper"
    Options = BSplineGAPaperOptions

    def layout(self, problem, time_range, rng):
        return PathPointLayout(self.options.ratio_range, time_range)


class BSplineUniformPlanner(BSplineGAPlanner):
    """Interior control points at uniformly spaced ratios, only times searched (``bspline-uniform``)."""

    name = "bspline-uniform"
    Options = BSplineSearchOptions

    def layout(self, problem, time_range, rng):
        ratios = bspline.uniform_ratios(INTERIOR)[:, None]
        return ClampedLayout(FixedShape(ratios), time_range)


class BSplineRandomPlanner(BSplineGAPlanner):
    """Interior control-point ratios drawn from the seed, only times searched (``bspline-random``)."""

    name = "bspline-random"
    Options = BSplineRandomOptions

    def layout(self, problem, time_range, rng):
        low, high = self.options.ratio_range
        return ClampedLayout(FixedShape(rng.uniform(low, high, size=(INTERIOR, 1))), time_range)
