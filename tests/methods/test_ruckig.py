"""The Ruckig planner: judge-feasible, never faster than the lower bound."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge
from bench import lower_bound
from bench.judge import sample_times
from methods import REGISTRY, PlanStatus, Problem
from methods.ruckig_planner import RuckigPlanner


def distance_from_the_joint_line(problem: Problem, trajectory) -> float:
    """Max over the samples of the distance (rad) of q(t) from the straight line start-goal."""
    q = trajectory.evaluate(sample_times(trajectory.duration, trajectory.breakpoints))[0]
    direction = problem.displacement / np.linalg.norm(problem.displacement)
    offset = q - problem.q_start
    along = offset @ direction
    return float(np.max(np.linalg.norm(offset - along[:, None] * direction, axis=1)))


def test_registered_under_its_name():
    assert REGISTRY["ruckig"] is RuckigPlanner
    assert RuckigPlanner.stochastic is False


@pytest.mark.parametrize("synchronization", ["time", "phase"])
def test_paper_task_is_judge_feasible_and_optimal(paper_problem, synchronization):
    plan = RuckigPlanner(synchronization=synchronization).plan(paper_problem)
    assert plan.status is PlanStatus.OK
    assert plan.planning_time_s > 0
    verdict = judge(paper_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(paper_problem) - 1e-12
    assert verdict.duration_s == pytest.approx(3.4853, abs=1e-4)  # joint 4 alone sets it


def test_phase_synchronisation_stays_on_the_joint_line(paper_problem):
    phase = RuckigPlanner(synchronization="phase").plan(paper_problem).trajectory
    time = RuckigPlanner(synchronization="time").plan(paper_problem).trajectory
    assert distance_from_the_joint_line(paper_problem, phase) < 1e-9
    assert distance_from_the_joint_line(paper_problem, time) > 1e-2  # so the measure can fail


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("synchronization", ["time", "phase"])
def test_random_tasks_are_feasible_and_no_faster_than_the_bound(random_problem, seed, synchronization):
    problem = random_problem(seed)
    plan = RuckigPlanner(synchronization=synchronization).plan(problem)
    verdict = judge(problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(problem) - 1e-12


def test_the_same_problem_gives_the_same_trajectory(paper_problem):
    first, second = (RuckigPlanner().plan(paper_problem).trajectory for _ in range(2))
    t = sample_times(first.duration, first.breakpoints)
    for a, b in zip(first.evaluate(t), second.evaluate(t)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("options, words", [
    ({"synchronization": "none"}, "synchronization"),
    ({"sync": "time"}, "unknown option 'sync'"),
    ({"torque": "clip"}, "torque"),
])
def test_bad_options_are_rejected(options, words):
    with pytest.raises(ValueError, match=words):
        RuckigPlanner(**options)


def test_stats_carry_ruckig_timing_and_the_trajectory_pickles_as_a_polynomial(paper_problem):
    import pickle

    plan = RuckigPlanner().plan(paper_problem)
    assert 0 < plan.stats["calculation_time_s"] <= plan.planning_time_s
    assert max(plan.stats["independent_min_durations_s"]) == pytest.approx(plan.trajectory.duration)
    copy = pickle.loads(pickle.dumps(plan.trajectory))
    t = sample_times(plan.trajectory.duration, plan.trajectory.breakpoints)
    for a, b in zip(plan.trajectory.evaluate(t), copy.evaluate(t)):
        np.testing.assert_array_equal(a, b)


def test_torque_scale_slows_the_optimum_onto_the_torque_limits(dynamics_problem):
    plain = RuckigPlanner().plan(dynamics_problem)
    scaled = RuckigPlanner(torque="scale").plan(dynamics_problem)
    assert not judge(dynamics_problem, plain.trajectory).feasible  # the optimum breaks joint 4's torque
    verdict = judge(dynamics_problem, scaled.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.max_ratio["torque"] == pytest.approx(1.0, abs=1e-6)  # slowed just enough
    factor = scaled.stats["torque_scale"]
    assert factor > 1.0 and verdict.duration_s == pytest.approx(factor * plain.trajectory.duration, rel=1e-12)


def test_torque_scale_leaves_a_motion_within_the_limits_alone(robot, paper_problem):
    problem = Problem(robot, paper_problem.q_start, paper_problem.q_goal, torque=robot.limits.torque)
    plan = RuckigPlanner(torque="scale").plan(problem)
    assert plan.stats["torque_scale"] == 1.0
    assert plan.trajectory.duration == RuckigPlanner().plan(problem).trajectory.duration


def test_torque_scale_fails_in_words_where_gravity_alone_is_too_much(robot, dynamics_problem):
    weak = Problem(robot, dynamics_problem.q_start, dynamics_problem.q_goal, torque=[133.0] * 3 + [1.0] * 3,
                   payload={"mass": 5.0, "com": [0.0, 0.0, 0.1]})
    plan = RuckigPlanner(torque="scale").plan(weak)
    assert plan.status is PlanStatus.FAILED and plan.trajectory is None
    assert "gravity alone exceeds the torque limit of joint" in plan.message
