"""The certified lower bound: Ruckig's per-joint minimum durations."""

from __future__ import annotations

import numpy as np
import pytest

from bench import lower_bound
from bench.lower_bound import per_joint_minimum_durations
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


@pytest.mark.parametrize("seed", range(5))
def test_bound_never_exceeds_ruckig_on_random_tasks(random_problem, seed):
    problem = random_problem(seed)
    plan = RuckigPlanner().plan(problem)
    assert lower_bound(problem) <= plan.trajectory.duration + 1e-12
    assert lower_bound(problem) == pytest.approx(max(plan.stats["independent_min_durations_s"]), rel=1e-12)
