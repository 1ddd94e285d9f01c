"""bspline-de: SciPy's differential evolution over exactly bspline-ga's genes and fitness, on small budgets."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge, lower_bound
from methods import REGISTRY, bspline_ga
from methods.bspline_de import BSplineDePlanner

SMALL = {"evaluations": 400, "population": 10}


def test_registered_and_stochastic():
    assert REGISTRY["bspline-de"] is BSplineDePlanner
    assert BSplineDePlanner.stochastic and BSplineDePlanner.Options().evaluations == 10_000


def test_it_searches_bspline_gas_box_and_its_winner_is_judge_feasible(three_problems):
    problem = three_problems
    plan = BSplineDePlanner(**SMALL, time_range=(0.8, 1.25)).plan(problem, seed=1)
    layout, fitness = bspline_ga.BSplineGAPlanner(time_range=(0.8, 1.25)).search_space(problem, np.random.default_rng(0))
    assert plan.stats["decoding_ranges"] == {"low": layout.low.tolist(), "high": layout.high.tolist()}
    increments = np.array(plan.stats["genome"]["time_increments_s"])
    assert np.all(increments >= layout.low[-9:] - 1e-12) and np.all(increments <= layout.high[-9:] + 1e-12)
    verdict = judge(problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(problem) * (1 - 2e-3)
    assert plan.stats["feasible_by_own_check"]


def test_a_fixed_seed_gives_the_same_result(paper_problem):
    planner = BSplineDePlanner(**SMALL)
    first, again, other = (planner.plan(paper_problem, seed=s) for s in (3, 3, 4))
    np.testing.assert_array_equal(first.trajectory.T, again.trajectory.T)
    np.testing.assert_array_equal(first.trajectory.Q, again.trajectory.Q)
    assert not np.array_equal(first.trajectory.T, other.trajectory.T)


@pytest.mark.parametrize("evaluations", [400, 405])
def test_the_budget_holds_and_the_history_is_the_best_so_far(paper_problem, evaluations):
    plan = BSplineDePlanner(evaluations=evaluations, population=10).plan(paper_problem, seed=2)
    stats = plan.stats
    assert stats["evaluations"] == 10 * (stats["generations"] + 1) == 400  # whole generations within the budget
    history = stats["history"]
    assert history["evaluations"] == sorted(set(history["evaluations"])) and history["evaluations"][-1] == 400
    best = history["best_feasible_duration_s"]
    assert all(later <= earlier for earlier, later in zip(best, best[1:]))
    assert best[-1] == pytest.approx(plan.trajectory.duration, rel=1e-12)


@pytest.mark.parametrize("options, words", [({"population": 4}, "population"), ({"evaluations": 30}, "evaluations"),
                                            ({"strategy": "rand3bin"}, "strategy"), ({"mutation": [1.0, 0.5]}, "mutation"),
                                            ({"recombination": 1.5}, "recombination"), ({"seed": 1}, "unknown")])
def test_bad_options_are_rejected(options, words):
    with pytest.raises(ValueError, match=words):
        BSplineDePlanner(**options)


def test_gravity_over_a_limit_at_rest_is_a_failed_plan(robot, dynamics_problem):
    from methods import PlanStatus, Problem
    weak = Problem(robot, dynamics_problem.q_start, dynamics_problem.q_goal, torque=[133.0, 1.0, 133.0, 13.5, 13.5, 13.5])
    plan = BSplineDePlanner(**SMALL).plan(weak)
    assert plan.status is PlanStatus.FAILED and "at the start" in plan.message
