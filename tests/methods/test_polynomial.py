"""The rest-to-rest polynomial planners poly3 and poly5 (methods/polynomial.py)."""

from __future__ import annotations

import numpy as np
import pytest

from bench.judge import judge
from methods import REGISTRY, PiecewisePolynomial, Problem
from methods.polynomial import CubicPlanner, QuinticPlanner, peak_derivatives


def test_peak_factors_of_the_normalised_profiles():
    np.testing.assert_allclose(peak_derivatives(CubicPlanner.profile), [1.5, 6.0, 12.0])
    np.testing.assert_allclose(peak_derivatives(QuinticPlanner.profile), [15 / 8, 10 / np.sqrt(3), 60.0])


def test_poly5_meets_the_limits_exactly_on_the_paper_task(paper_problem):
    plan = REGISTRY["poly5"]().plan(paper_problem)
    verdict = judge(paper_problem, plan.trajectory)
    assert plan.trajectory.duration == pytest.approx(4.2172, abs=1e-4)
    assert verdict.feasible, verdict.reasons
    assert verdict.max_ratio["jerk"] == pytest.approx(1.0, abs=1e-6)  # the jerk limit is what binds


def test_poly5_is_the_shortest_quintic(paper_problem):
    duration = REGISTRY["poly5"]().plan(paper_problem).trajectory.duration
    verdict = judge(paper_problem, quintic(paper_problem, 0.995 * duration))
    assert not verdict.feasible and verdict.violated == ("jerk",)


def test_poly3_jumps_in_acceleration_at_both_ends(paper_problem):
    plan = REGISTRY["poly3"]().plan(paper_problem)
    verdict = judge(paper_problem, plan.trajectory)
    assert plan.trajectory.duration == pytest.approx(3.3541, abs=1e-4)
    assert not verdict.feasible and "boundary" in verdict.violated
    assert verdict.max_ratio["acceleration"] == pytest.approx(1.0, abs=1e-6)
    assert verdict.max_ratio["velocity"] < 1 and verdict.max_ratio["jerk"] < 1


def test_no_motion_gives_a_zero_duration(robot):
    q = np.zeros(robot.dof)
    plan = REGISTRY["poly5"]().plan(Problem(robot, q, q))
    assert plan.trajectory.duration == 0.0
    assert judge(Problem(robot, q, q), plan.trajectory).feasible


def quintic(problem: Problem, duration: float) -> PiecewisePolynomial:
    """The rest-to-rest quintic of ``problem`` with the given duration, s."""
    coefficients = (QuinticPlanner.profile / duration ** np.arange(6))[:, None] * problem.displacement
    coefficients[0] += problem.q_start
    return PiecewisePolynomial([0.0, duration], coefficients[None])
