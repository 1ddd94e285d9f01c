"""The certified lower bound: Ruckig's per-joint minimum durations."""

from __future__ import annotations

import numpy as np
import pytest

from bench import lower_bound
from bench.judge import per_joint_minimum_durations
from methods import Problem
from methods.ruckig_planner import RuckigPlanner


def test_paper_task_bound_is_set_by_joint_4(paper_problem):
    assert lower_bound(paper_problem) == pytest.approx(3.4853, abs=1e-4)
    durations = per_joint_minimum_durations(paper_problem)
    assert durations.shape == (6,)
    assert int(np.argmax(durations)) == 3  # joint 4, 0-based index 3


def test_no_motion_takes_no_time(robot, paper_problem):
    assert lower_bound(Problem(robot, paper_problem.q_start, paper_problem.q_start)) == 0.0


def test_a_single_joint_alone_sets_the_bound(robot, paper_problem):
    goal = paper_problem.q_start.copy()
    goal[3] = paper_problem.q_goal[3]
    single = Problem(robot, paper_problem.q_start, goal)
    assert lower_bound(single) == pytest.approx(lower_bound(paper_problem), rel=1e-12)


def _joint_1_moves(robot, start, distance, velocity, acceleration, jerk) -> Problem:
    """Only joint 1 moves, by ``distance`` rad, under the same limits on every joint."""
    goal = start.copy()
    goal[0] += distance
    return Problem(robot, start, goal, velocity=[velocity] * 6, acceleration=[acceleration] * 6, jerk=[jerk] * 6)


def test_bound_is_the_closed_form_when_velocity_and_acceleration_are_reached(robot, paper_problem):
    # v / a = 0.5 s >= a / j = 0.2 s and d = 3 rad >= v (v / a + a / j) = 0.7 rad: the 7-phase profile
    problem = _joint_1_moves(robot, paper_problem.q_start, -3.0, velocity=1.0, acceleration=2.0, jerk=10.0)
    assert lower_bound(problem) == pytest.approx(3.0 / 1.0 + 1.0 / 2.0 + 2.0 / 10.0, rel=1e-9)


def test_bound_is_the_closed_form_when_neither_limit_is_reached(robot, paper_problem):
    # T = 4 (d / 2j)^(1/3) = 2 s; peaks j T / 4 = 0.5 rad/s^2 < a and j (T / 4)^2 = 0.25 rad/s < v
    problem = _joint_1_moves(robot, paper_problem.q_start, 0.25, velocity=1.0, acceleration=1.0, jerk=1.0)
    assert lower_bound(problem) == pytest.approx(4 * (0.25 / 2) ** (1 / 3), rel=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_bound_never_exceeds_ruckig_on_random_tasks(random_problem, seed):
    problem = random_problem(seed)
    plan = RuckigPlanner().plan(problem)
    assert lower_bound(problem) <= plan.trajectory.duration + 1e-12


def test_a_limit_ruckig_cannot_handle_is_a_value_error(robot, paper_problem):
    jerk = paper_problem.jerk.copy()
    jerk[0] = 1e-300
    problem = Problem(robot, paper_problem.q_start, paper_problem.q_goal, jerk=jerk)
    with pytest.raises(ValueError, match="Ruckig found no per-joint profile"):
        lower_bound(problem)
