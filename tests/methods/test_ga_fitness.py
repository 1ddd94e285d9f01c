"""The fitness of bspline-ga's family, eqs. (15)-(16) (methods/ga_fitness.py)."""

from __future__ import annotations

import numpy as np
import pytest

from methods import Problem, bspline
from methods.bspline_ga import BSplineGAPlanner, minimum_durations
from methods.ga_fitness import PenaltyFitness
from methods.ga_layouts import SEGMENTS, ClampedLayout, ThirdDifferenceShape
from methods.ga_options import BSplineGAOptions


def test_fitness_is_eq_15_with_the_penalty_of_eq_16_in_degrees(paper_problem):
    options = BSplineGAOptions(time_scaling=False, margin=0.0, samples=64)
    nominal = np.max(minimum_durations(paper_problem)) / SEGMENTS
    layout = ClampedLayout(ThirdDifferenceShape(1, 0.2), (0.5 * nominal, 2 * nominal))
    fitness = PenaltyFitness(paper_problem, layout, options)
    values = np.concatenate([np.zeros(4), np.full(9, 0.8 * nominal)])[None]  # fast: violates limits
    T, R = layout.control_points(values)
    trajectory = bspline.ParametricBSplineTrajectory(T[0], paper_problem.q_start + R[0] * paper_problem.displacement)
    t = np.linspace(0, trajectory.duration, 20001)
    maxima = [np.rad2deg(np.max(np.abs(x), axis=0)) for x in trajectory.evaluate(t)[1:]]
    critical = [np.rad2deg(x) for x in (paper_problem.velocity, paper_problem.acceleration, paper_problem.jerk)]
    penalty = sum(k * np.sum(np.where(m > c, m, 0.0)) for k, m, c in zip((10, 10, 1), maxima, critical))
    assert penalty > 0
    found, feasible = fitness(values)
    assert found[0] == pytest.approx(100 / (100 * trajectory.duration + penalty), rel=1e-3)
    assert not feasible[0]


def test_a_path_into_an_obstacle_is_penalised(pillar):
    """A path near the straight line goes through the pillar: the GA's own check marks it
    infeasible there, and its fitness falls by K_C per mm of the clearance shortfall."""
    planner = BSplineGAPlanner(per_joint=True)
    free = Problem(pillar.robot, pillar.q_start, pillar.q_goal)
    scores = {}
    for name, problem in (("free", free), ("pillar", pillar)):
        fitness = PenaltyFitness(problem, planner.layout(problem, (0.1, 0.1), np.random.default_rng(0)), planner.options)
        genes = np.full((1, fitness.layout.low.size), 0.1)
        scores[name] = (fitness, fitness.evaluate(genes))
    fitness, evaluation = scores["pillar"]
    shortfall = planner.options.clearance_m - fitness.clearances(evaluation.R)[0]
    assert shortfall > 0.05  # deep in the pillar
    assert scores["free"][1].feasible[0] and not evaluation.feasible[0]
    o = planner.options
    assert evaluation.fitness[0] == pytest.approx(o.K / (o.K_t * evaluation.durations[0] + o.K_C * 1000 * shortfall))
