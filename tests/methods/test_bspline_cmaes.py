"""bspline-cmaes: CMA-ES over exactly bspline-ga's genes and fitness, on small budgets."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge, lower_bound
from methods import REGISTRY, bspline_ga, ga_layouts
from methods.bspline_cmaes import BSplineCmaesPlanner, ask, reflect

SMALL = {"evaluations": 600, "population": 12}


def test_registered_and_stochastic():
    assert REGISTRY["bspline-cmaes"] is BSplineCmaesPlanner
    assert BSplineCmaesPlanner.stochastic and BSplineCmaesPlanner.Options().evaluations == 10_000


def test_it_searches_bspline_gas_box_and_its_winner_is_rebuilt_by_the_gas_code(three_problems):
    """Same family: the box is bspline-ga's for the same options, the winner a point of it, and the
    trajectory what bspline-ga's own decoding, time scaling and dense re-check make of it."""
    problem = three_problems
    plan = BSplineCmaesPlanner(**SMALL).plan(problem, seed=1)
    layout, fitness = bspline_ga.BSplineGAPlanner().search_space(problem, np.random.default_rng(0))
    assert plan.stats["decoding_ranges"] == {"low": layout.low.tolist(), "high": layout.high.tolist()}
    genome = plan.stats["genome"]
    winner = np.concatenate([np.ravel(_third_differences(genome["interior_ratios"])), genome["time_increments_s"]])
    assert np.all(winner >= layout.low - 1e-12) and np.all(winner <= layout.high + 1e-12)
    rebuilt = bspline_ga.family_plan(problem, fitness, winner, True, {}, 0.0)
    np.testing.assert_allclose(rebuilt.trajectory.T, plan.trajectory.T, rtol=1e-12)
    np.testing.assert_allclose(rebuilt.trajectory.Q, plan.trajectory.Q, rtol=1e-12, atol=1e-12)
    verdict = judge(problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(problem) * (1 - 2e-3)
    assert plan.stats["feasible_by_own_check"] and plan.stats["dense_check"]["time_rescale"] == 1.0


def _third_differences(interior_ratios) -> np.ndarray:
    """The shape genes of shared interior ratios (4, 1): their third differences of segments 1, 2, 4, 5."""
    R = np.concatenate([np.zeros(3), np.ravel(interior_ratios), np.ones(3)])
    third = R[3:] - 3 * R[2:-1] + 3 * R[1:-2] - R[:-3]
    return third[list(ga_layouts.SHAPE_SEGMENTS)]


def test_a_fixed_seed_gives_the_same_result(paper_problem):
    planner = BSplineCmaesPlanner(**SMALL)
    first, again, other = (planner.plan(paper_problem, seed=s) for s in (3, 3, 4))
    np.testing.assert_array_equal(first.trajectory.T, again.trajectory.T)
    np.testing.assert_array_equal(first.trajectory.Q, again.trajectory.Q)
    assert first.stats["history"] == again.stats["history"]
    assert not np.array_equal(first.trajectory.T, other.trajectory.T)


@pytest.mark.parametrize("options", [{"evaluations": 1000, "population": 8},
                                     {"evaluations": 500, "population": 7, "restarts": False}])
def test_the_budget_holds_and_the_history_is_the_best_so_far(paper_problem, options):
    plan = BSplineCmaesPlanner(**options).plan(paper_problem, seed=2)
    stats, runs = plan.stats, plan.stats["runs"]
    assert stats["evaluations"] <= options["evaluations"] + runs[-1]["population"]
    assert sum(run["evaluations"] for run in runs) == stats["evaluations"]
    history = stats["history"]
    assert history["evaluations"] == sorted(set(history["evaluations"])) and history["evaluations"][-1] == stats["evaluations"]
    best = history["best_feasible_duration_s"]
    assert all(later <= earlier for earlier, later in zip(best, best[1:]))
    assert best[-1] == pytest.approx(plan.trajectory.duration, rel=1e-12)
    assert len(stats["generation_clock_s"]) == len(best)


def test_restarts_double_the_population_when_a_run_stalls(paper_problem, monkeypatch):
    """Every run made to stall once its window is full: runs of 6, 12, 24 ... individuals, each
    1 + 10 + ceil(30 x 13 / population) generations long, until the budget is spent."""
    from methods import bspline_cmaes
    monkeypatch.setattr(bspline_cmaes, "STALL_TOLERANCE", 1.0)
    stats = BSplineCmaesPlanner(evaluations=2000, population=6).plan(paper_problem, seed=0).stats
    populations = [run["population"] for run in stats["runs"]]
    assert populations == [6 * 2**k for k in range(len(populations))] and len(populations) >= 3
    for run in stats["runs"][:-1]:
        assert run["evaluations"] == run["population"] * (11 + -(-30 * 13 // run["population"]))
    assert 2000 <= stats["evaluations"] <= 2000 + populations[-1]


def test_asking_a_whole_generation_at_once_gives_what_ask_gives():
    import cmaes
    one, batch = (cmaes.CMA(mean=np.full(5, 0.5), sigma=0.2, population_size=6, seed=9) for _ in range(2))
    for _ in range(3):  # also after the distribution has moved
        expected = np.array([one.ask() for _ in range(6)])
        drawn = ask(batch, 6)
        np.testing.assert_allclose(drawn, expected, rtol=1e-13, atol=1e-15)
        values = np.sum((expected - 0.3) ** 2, axis=1)
        one.tell(list(zip(expected, values)))
        batch.tell(list(zip(drawn, values)))


def test_reflection_folds_every_point_into_the_unit_cube():
    z = np.array([[-0.25, 0.5, 1.25, 2.5, -3.75, 1.0]])
    np.testing.assert_allclose(reflect(z), [[0.25, 0.5, 0.75, 0.5, 0.25, 1.0]])


@pytest.mark.parametrize("options, words", [({"evaluations": 0}, "evaluations"), ({"population": 1}, "population"),
                                            ({"sigma": 0.0}, "sigma"), ({"sigma": 1.5}, "sigma"),
                                            ({"time_range": [1.2, 1.1]}, "time_range"), ({"step": 1}, "unknown")])
def test_bad_options_are_rejected(options, words):
    with pytest.raises(ValueError, match=words):
        BSplineCmaesPlanner(**options)


def test_under_torque_limits_the_winner_holds_them_and_gravity_at_rest_fails(robot, dynamics_problem):
    """bspline-ga's fitness slows every individual onto the torques; its refusal is CMA-ES's too."""
    from methods import PlanStatus, Problem
    plan = BSplineCmaesPlanner(**SMALL).plan(dynamics_problem, seed=1)
    verdict = judge(dynamics_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.max_ratio["torque"] <= 1 + 1e-3
    weak = Problem(robot, dynamics_problem.q_start, dynamics_problem.q_goal, torque=[133.0, 1.0, 133.0, 13.5, 13.5, 13.5])
    refused = BSplineCmaesPlanner(**SMALL).plan(weak)
    assert refused.status is PlanStatus.FAILED and "at the start" in refused.message
