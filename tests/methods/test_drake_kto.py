"""Drake's KinematicTrajectoryOptimization: judge-feasible, never below the bound, failures as plans."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge
from bench import lower_bound
from methods import REGISTRY, PlanStatus
from methods.drake_kto import DrakeBsplineTrajectory, DrakeKtoPlanner, knot_vector, straight_line_guess




def test_registered_and_deterministic():
    assert REGISTRY["drake-kto"] is DrakeKtoPlanner
    assert DrakeKtoPlanner.stochastic is False


def test_judge_feasible_and_no_faster_than_the_bound(three_problems):
    plan = DrakeKtoPlanner().plan(three_problems)
    assert plan.status is PlanStatus.OK, plan.message
    assert plan.stats["success"] and plan.stats["solution_result"] == "kSolutionFound"
    verdict = judge(three_problems, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(three_problems)
    assert verdict.duration_s < plan.stats["initial_duration_s"]  # it improved on its start


def test_paper_task_with_snopt_and_ipopt(paper_problem):
    snopt = DrakeKtoPlanner(solver="snopt").plan(paper_problem)
    ipopt = DrakeKtoPlanner(solver="ipopt").plan(paper_problem)
    assert (snopt.stats["solver"], ipopt.stats["solver"]) == ("SNOPT", "Ipopt")
    assert ipopt.stats["solver_status"] == "Success"
    assert ipopt.trajectory.duration == pytest.approx(snopt.trajectory.duration, rel=1e-6)
    assert judge(paper_problem, ipopt.trajectory).feasible
    assert snopt.trajectory.duration < 3.6  # it searches the path: faster than the GA's line


def test_twenty_uniform_control_points_come_within_half_a_percent_of_the_bound(paper_problem):
    plan = DrakeKtoPlanner(control_points=20, knots="uniform").plan(paper_problem)
    verdict = judge(paper_problem, plan.trajectory)
    bound = lower_bound(paper_problem)
    assert verdict.feasible, verdict.reasons
    assert bound <= verdict.duration_s <= 1.005 * bound


def test_graded_knots_let_a_velocity_bound_motion_ramp_up_quickly():
    """On a long Panda move at its velocity limit, ten uniform control points spend a third of the
    motion ramping (the gap the robots suite showed); graded knots and 20 points do not."""
    import robots
    from methods import Problem

    panda = robots.load("panda")
    problem = Problem(panda, [-2.0, -1.2, -2.0, -2.8, -2.0, 0.5, -2.0], [2.0, 1.2, 2.0, -0.5, 2.0, 3.2, 2.0])
    bound = lower_bound(problem)
    gaps = {}
    for knots, count in (("uniform", 10), ("graded", 20)):
        verdict = judge(problem, DrakeKtoPlanner(control_points=count, knots=knots).plan(problem).trajectory)
        assert verdict.feasible, verdict.reasons
        gaps[knots] = verdict.duration_s / bound - 1
    assert gaps["uniform"] > 0.15 and gaps["graded"] < 0.03, gaps


def test_knot_vectors():
    uniform, graded = knot_vector(4, 10, "uniform"), knot_vector(4, 10, "graded")
    assert uniform.shape == graded.shape == (14,)
    np.testing.assert_allclose(uniform[3:11], np.linspace(0, 1, 8))
    assert np.all(graded[:4] == 0) and np.all(graded[-4:] == 1)
    spans = np.diff(graded[3:11])
    assert spans[0] < spans[3] and spans[-1] < spans[3] and np.allclose(spans, spans[::-1])


def test_trajectory_wraps_the_bspline_with_its_knots_as_breakpoints(paper_problem):
    trajectory = DrakeKtoPlanner().plan(paper_problem).trajectory
    assert len(trajectory.breakpoints) == 20 - 4  # interior knots of the clamped spline
    t = np.linspace(0.0, trajectory.duration, 7)
    q, qd, qdd, qddd = trajectory.evaluate(t)
    assert q.shape == qddd.shape == (7, 6)
    for k, value in enumerate((q, qd, qdd, qddd)):
        expected = np.column_stack([trajectory.bspline.EvalDerivative(time, k) for time in t]).T
        np.testing.assert_allclose(value, expected, atol=1e-12)


def test_initial_guess_is_the_feasible_straight_line_at_rest(paper_problem):
    guess = straight_line_guess(paper_problem, order=4, count=10)
    verdict = judge(paper_problem, DrakeBsplineTrajectory(guess))
    assert verdict.feasible, verdict.reasons
    assert max(verdict.max_ratio.values()) > 0.999  # the shortest duration the line allows


def test_an_impossible_spline_is_a_failed_plan(paper_problem):
    """Five control points cannot start and end at rest at two different configurations."""
    plan = DrakeKtoPlanner(control_points=5).plan(paper_problem)
    assert plan.status is PlanStatus.FAILED
    assert plan.trajectory is None
    assert plan.stats["success"] is False
    assert plan.stats["solution_result"] in plan.message


@pytest.mark.parametrize("options, words", [
    ({"order": 3}, "order"),
    ({"effort_samples": 1}, "effort_samples"),
    ({"control_points": 3}, "control_points"),
    ({"solver": "cplex"}, "solver"),
    ({"knots": "chebyshev"}, "knots"),
    ({"points": 10}, "unknown option 'points'"),
])
def test_bad_options_are_rejected(options, words):
    with pytest.raises(ValueError, match=words):
        DrakeKtoPlanner(**options)


def test_effort_bounds_with_the_payload_give_a_torque_feasible_motion(dynamics_problem):
    plan = DrakeKtoPlanner(effort_samples=20).plan(dynamics_problem)
    assert plan.status is PlanStatus.OK, plan.message
    assert plan.stats["effort_samples"] == 20
    verdict = judge(dynamics_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(dynamics_problem)


def test_around_an_obstacle_from_the_straight_line(pillar, drake_clearance):
    """The straight line sweeps the arm through the pillar; KTO with Drake's minimum-distance
    constraint goes around it, judge-feasible, and Drake's own dense check agrees."""
    plan = DrakeKtoPlanner().plan(pillar)
    assert plan.status is PlanStatus.OK, plan.message
    verdict = judge(pillar, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.min_clearance_m > 0
    t = np.linspace(0.0, plan.trajectory.duration, 600)
    assert drake_clearance(pillar, plan.trajectory.evaluate(t)[0]) > 0


def test_ompl_init_needs_a_valid_ompl_option():
    with pytest.raises(ValueError, match="option 'ompl'"):
        DrakeKtoPlanner(init="ompl", ompl={"budget": 1})
