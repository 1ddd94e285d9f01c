"""TOPP-RA on a fixed path: velocity and acceleration limits exact, the jerk limit ignored."""

from __future__ import annotations

import numpy as np
import pytest
import toppra.algorithm
import toppra.constraint

from bench import judge
from bench.judge import sample_times
from methods import REGISTRY, PlanStatus, Problem
from methods.toppra_planner import NOTE, ToppraPath, ToppraPlanner, path_grid




def detour(problem: Problem) -> list:
    """Waypoints start, a point 0.2 rad off the joint line, goal."""
    middle = (problem.q_start + problem.q_goal) / 2 + 0.2
    return [problem.q_start.tolist(), middle.tolist(), problem.q_goal.tolist()]


def test_registered_and_deterministic():
    assert REGISTRY["toppra"] is ToppraPlanner
    assert ToppraPlanner.stochastic is False


def test_paper_task_matches_the_velocity_acceleration_optimum(paper_problem):
    plan = ToppraPlanner().plan(paper_problem)
    assert plan.status is PlanStatus.OK
    assert plan.trajectory.duration == pytest.approx(2.7386, abs=1e-4)
    assert "jerk" in plan.stats["note"] and plan.stats["note"] == NOTE
    assert plan.stats["return_code"] == "Ok"


def test_velocity_and_acceleration_hold_exactly_and_the_judge_rejects_the_jerk(three_problems):
    trajectory = ToppraPlanner().plan(three_problems).trajectory
    verdict = judge(three_problems, trajectory)
    assert not verdict.feasible
    assert "jerk" in verdict.violated
    assert verdict.max_ratio["velocity"] <= 1 + 1e-9
    assert verdict.max_ratio["acceleration"] <= 1 + 1e-9
    assert verdict.max_ratio["acceleration"] > 0.999  # time-optimal: some joint at its limit
    assert verdict.boundary_error["position"] < 1e-12
    q, qd, _, qddd = trajectory.evaluate(np.array([0.0, trajectory.duration]))
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    np.testing.assert_array_equal(qddd, 0.0)  # the straight line: constant acceleration per piece


def test_timing_is_toppras_constant_acceleration_parametrisation(paper_problem):
    """TimedPath reproduces toppra's own ParametrizeConstAccel on a curved path."""
    planner = ToppraPlanner(path=detour(paper_problem), gridpoints=40)
    plan = planner.plan(paper_problem)
    path = planner.geometric_path(paper_problem)
    constraints = [toppra.constraint.JointVelocityConstraint(paper_problem.velocity),
                   toppra.constraint.JointAccelerationConstraint(paper_problem.acceleration)]
    reference = toppra.algorithm.TOPPRA(constraints, ToppraPath(path), gridpoints=path_grid(path, 40),
                                        parametrizer="ParametrizeConstAccel").compute_trajectory()
    assert plan.trajectory.duration == pytest.approx(reference.duration, rel=1e-12)
    t = np.linspace(0.0, reference.duration, 301)
    ours = plan.trajectory.evaluate(t)
    for order in range(3):
        np.testing.assert_allclose(ours[order], reference(t, order), atol=1e-9)


def test_jerk_is_consistent_with_the_acceleration_on_a_curved_path(paper_problem):
    """Inside a grid interval qddd = q''' s'^3 + 3 q'' s' s'' matches the change of qdd."""
    trajectory = ToppraPlanner(path=detour(paper_problem)).plan(paper_problem).trajectory
    knots = np.concatenate([[0.0], trajectory.breakpoints, [trajectory.duration]])
    middle = (knots[:-1] + knots[1:]) / 2
    h = 1e-6
    _, _, before, _ = trajectory.evaluate(middle - h)
    _, _, after, _ = trajectory.evaluate(middle + h)
    jerk = trajectory.evaluate(middle)[3]
    assert np.max(np.abs(jerk)) > 1e-3  # curved: the jerk inside pieces is not zero
    np.testing.assert_allclose((after - before) / (2 * h), jerk, atol=1e-4)


def test_waypoint_path_passes_through_its_waypoints(paper_problem):
    waypoints = np.array(detour(paper_problem))
    trajectory = ToppraPlanner(path=waypoints.tolist()).plan(paper_problem).trajectory
    q = trajectory.evaluate(sample_times(trajectory.duration, trajectory.breakpoints))[0]
    distance = np.min(np.linalg.norm(q - waypoints[1], axis=1))
    assert distance < 1e-3
    assert judge(paper_problem, trajectory).max_ratio["velocity"] <= 1 + 1e-6


def test_uniform_bspline_path_is_the_joint_line(paper_problem):
    line = ToppraPlanner().plan(paper_problem)
    bspline = ToppraPlanner(path="bspline-uniform").plan(paper_problem)
    assert bspline.stats["path"] == "bspline-uniform"
    assert bspline.trajectory.duration == pytest.approx(line.trajectory.duration, rel=1e-5)
    verdict = judge(paper_problem, bspline.trajectory)
    assert verdict.max_ratio["acceleration"] <= 1 + 1e-6


def test_more_gridpoints_change_the_duration_little(paper_problem):
    coarse = ToppraPlanner(gridpoints=20).plan(paper_problem).trajectory.duration
    fine = ToppraPlanner(gridpoints=400).plan(paper_problem).trajectory.duration
    assert fine == pytest.approx(coarse, rel=1e-5)


@pytest.mark.parametrize("options, words", [
    ({"path": "spiral"}, "option 'path'"),
    ({"path": [[0.0, 1.0], [0.0]]}, "option 'path'"),
    ({"path": [[0.0] * 6]}, "at least 2 waypoints"),
    ({"path": [[0.0] * 6, [0.0] * 6, [1.0] * 6]}, "consecutive waypoints are equal"),
    ({"gridpoints": 0}, "gridpoints"),
    ({"grid": 10}, "unknown option 'grid'"),
])
def test_bad_options_are_rejected(options, words):
    with pytest.raises(ValueError, match=words):
        ToppraPlanner(**options)


def test_waypoints_must_start_and_end_at_the_task(paper_problem):
    wrong_start = [[0.0] * 6, paper_problem.q_goal.tolist()]
    with pytest.raises(ValueError, match="first waypoint"):
        ToppraPlanner(path=wrong_start).plan(paper_problem)
    with pytest.raises(ValueError, match="angles"):
        ToppraPlanner(path=[[0.0] * 5, [1.0] * 5]).plan(paper_problem)


def test_torque_limits_hold_at_the_judge_and_cost_time(dynamics_problem):
    kinematic = Problem(dynamics_problem.robot, dynamics_problem.q_start, dynamics_problem.q_goal,
                        dynamics_problem.velocity, dynamics_problem.acceleration, dynamics_problem.jerk)
    free = judge(dynamics_problem, ToppraPlanner().plan(kinematic).trajectory)
    plan = ToppraPlanner().plan(dynamics_problem)
    assert plan.stats["torque_limits"] is True
    verdict = judge(dynamics_problem, plan.trajectory)
    assert "torque" not in verdict.violated and "jerk" in verdict.violated, verdict.reasons  # no jerk limit
    assert free.max_ratio["torque"] > 1.2 and verdict.max_ratio["torque"] <= 1.0 + 1e-3
    assert verdict.duration_s > 1.1 * free.duration_s
