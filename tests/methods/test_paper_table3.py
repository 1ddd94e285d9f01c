"""The paper's published solution (Table 3) rebuilt and judged (methods/paper_table3.py)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.judge import judge
from methods import REGISTRY, Problem
from methods.paper_table3 import PATH_POINTS, PATH_TIMES


def test_builds_through_the_published_points_and_the_judge_rejects_it(paper_problem):
    plan = REGISTRY["paper-table3"]().plan(paper_problem)
    assert plan.status.value == "ok"
    trajectory = plan.trajectory
    assert trajectory.duration == pytest.approx(3.73)
    q = trajectory.evaluate(PATH_TIMES)[0]
    np.testing.assert_allclose(q[1:-1], PATH_POINTS[1:-1], atol=1e-9)
    np.testing.assert_allclose(q[[0, -1]], [paper_problem.q_start, paper_problem.q_goal], atol=1e-9)
    verdict = judge(paper_problem, trajectory)
    assert not verdict.feasible
    assert "boundary" in verdict.violated  # eq. (9)'s boundary rows leave a velocity jump from rest
    assert "jerk" in verdict.violated  # the rounded published points exceed the jerk limit
    assert verdict.max_ratio["velocity"] < 1 and verdict.max_ratio["acceleration"] < 1


def test_other_tasks_get_a_failed_plan(robot):
    problem = Problem(robot, np.zeros(6), np.full(6, 0.5))
    plan = REGISTRY["paper-table3"]().plan(problem)
    assert plan.status.value == "failed" and plan.trajectory is None
    assert "paper's task" in plan.message


def test_not_in_default_suites_and_not_stochastic():
    planner = REGISTRY["paper-table3"]
    assert planner.default_in_suites is False
    assert planner.stochastic is False
