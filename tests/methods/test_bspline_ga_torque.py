"""bspline-ga under torque limits: each individual slowed onto its torques, the winner re-checked,
the path per joint as a shared shape plus deviations."""

from __future__ import annotations

import numpy as np
import pytest

from bench.judge import judge
from methods import PlanStatus, Problem
from methods import bspline_ga as bg
from methods import ga_fitness, ga_layouts, ga_options, torque_scaling


def _kinematic(problem: Problem) -> Problem:
    return Problem(problem.robot, problem.q_start, problem.q_goal, problem.velocity, problem.acceleration,
                   problem.jerk)


@pytest.mark.parametrize("per_joint", [False, True])
def test_torque_only_slows_individuals_down_and_fits_them(dynamics_problem, per_joint):
    options = ga_options.BSplineGAOptions(per_joint=per_joint)
    planner = bg.BSplineGAPlanner(per_joint=per_joint)
    nominal = float(np.max(bg.minimum_durations(dynamics_problem))) / ga_layouts.SEGMENTS
    layout = planner.layout(dynamics_problem, (0.95 * nominal, 1.05 * nominal), np.random.default_rng(0))
    genes = np.random.default_rng(3).uniform(layout.low, layout.high, size=(40, len(layout.low)))
    with_torque = ga_fitness.PenaltyFitness(dynamics_problem, layout, options).evaluate(genes)
    without = ga_fitness.PenaltyFitness(_kinematic(dynamics_problem), layout, options).evaluate(genes)
    assert np.all(with_torque.durations >= without.durations * (1 - 1e-12))
    assert np.any(with_torque.durations > without.durations * 1.01)  # torque binds on some
    torque = torque_scaling.PopulationTorque(dynamics_problem, options.margin)
    assert np.all(torque.ratio(with_torque.T, with_torque.R, options.samples) <= 1 + 1e-9)


def test_the_winner_holds_the_torques_at_the_judge(dynamics_problem):
    plan = bg.BSplineGAPlanner(population=30, generations=15, per_joint=True, joint_deviation=0.05).plan(
        dynamics_problem, seed=1)
    assert plan.status is PlanStatus.OK
    check = plan.stats["dense_check"]
    assert check["feasible"] and set(check["ratios"]) == {"velocity", "acceleration", "jerk", "torque"}
    verdict = judge(dynamics_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.max_ratio["torque"] <= 1 + 1e-3


def test_a_shared_shape_with_deviations_is_a_path_per_joint():
    shape = ga_layouts.ThirdDifferenceShape(3, 0.2, deviation=0.05)
    assert shape.genes == 4 + 4 * 3
    np.testing.assert_array_equal(shape.high, [0.2] * 4 + [0.05] * 12)
    genes = np.random.default_rng(0).uniform(shape.low, shape.high, size=(5, shape.genes))
    independent = ga_layouts.ThirdDifferenceShape(3, 1.0)
    per_joint = (genes[:, None, :4] + genes[:, 4:].reshape(5, 3, 4)).reshape(5, 12)
    np.testing.assert_allclose(shape.ratios(genes), independent.ratios(per_joint), atol=1e-15)
    with pytest.raises(ValueError, match="joint_deviation"):
        bg.BSplineGAPlanner(joint_deviation=0.0)


def test_gravity_over_a_limit_at_rest_is_a_failed_plan(robot, dynamics_problem):
    weak = Problem(robot, dynamics_problem.q_start, dynamics_problem.q_goal, torque=[133.0, 1.0, 133.0, 13.5, 13.5, 13.5])
    plan = bg.BSplineGAPlanner(population=10, generations=2).plan(weak)
    assert plan.status is PlanStatus.FAILED and "at the start" in plan.message
