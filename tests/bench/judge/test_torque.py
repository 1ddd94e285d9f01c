"""The judge's torque check: its own inverse dynamics on its own samples, the right joint and time."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge
from bench.judge import CONSTRAINTS, sample_times
from methods import Problem
from methods.ruckig_planner import RuckigPlanner


def _kinematic(problem: Problem) -> Problem:
    return Problem(problem.robot, problem.q_start, problem.q_goal, problem.velocity, problem.acceleration,
                   problem.jerk)


def _with_torque(problem: Problem, torque) -> Problem:
    return Problem(problem.robot, problem.q_start, problem.q_goal, problem.velocity, problem.acceleration,
                   problem.jerk, torque=torque, payload=problem.payload)


@pytest.fixture(scope="module")
def motion(dynamics_problem):
    """Ruckig's kinematic optimum of the dynamics task, with the judge's samples and torques there."""
    trajectory = RuckigPlanner().plan(dynamics_problem).trajectory
    t = sample_times(trajectory.duration, trajectory.breakpoints)
    q, qd, qdd, _ = trajectory.evaluate(t)
    tau = dynamics_problem.robot.tau(q, qd, qdd, dynamics_problem.payload)
    return trajectory, t, tau


def test_a_torque_broken_on_one_joint_is_caught_at_that_joint_and_time(dynamics_problem, motion):
    trajectory, t, tau = motion
    peak = np.max(np.abs(tau), axis=0)
    limits = 1.5 * peak
    limits[2] = 0.8 * peak[2]  # only joint 3 is over its limit
    verdict = judge(_with_torque(dynamics_problem, limits), trajectory)
    assert not verdict.feasible and verdict.violated == ("torque",)
    assert verdict.max_ratio["torque"] == pytest.approx(1 / 0.8, rel=1e-12)
    (reason,) = verdict.reasons
    at = t[np.argmax(np.abs(tau[:, 2]))]
    assert reason.startswith(f"torque limit exceeded on joint 3 at t = {at:.4f} s: 1.25 x limit"), reason


def test_the_same_motion_within_the_limits_is_feasible_with_its_ratio(dynamics_problem, motion):
    trajectory, _, tau = motion
    limits = 1.01 * np.max(np.abs(tau), axis=0)
    verdict = judge(_with_torque(dynamics_problem, limits), trajectory)
    assert verdict.feasible and verdict.max_ratio["torque"] == pytest.approx(1 / 1.01, rel=1e-12)


def test_the_payload_counts(dynamics_problem, motion):
    trajectory, _, _ = motion
    without = Problem(dynamics_problem.robot, dynamics_problem.q_start, dynamics_problem.q_goal,
                      dynamics_problem.velocity, dynamics_problem.acceleration, dynamics_problem.jerk,
                      torque=dynamics_problem.torque)
    loaded, unloaded = judge(dynamics_problem, trajectory), judge(without, trajectory)
    assert loaded.max_ratio["torque"] > 1.0 > unloaded.max_ratio["torque"]
    assert "joint 4" in loaded.reasons[0]


def test_a_kinematic_problem_has_no_torque_ratio(dynamics_problem, motion):
    trajectory, _, _ = motion
    verdict = judge(_kinematic(dynamics_problem), trajectory)
    assert set(verdict.max_ratio) == {"velocity", "acceleration", "jerk"}
    assert "torque" in CONSTRAINTS and verdict.feasible


def test_an_unusable_trajectory_has_a_torque_ratio_of_none(dynamics_problem):
    class Broken:
        duration = float("nan")
        breakpoints = ()

        def evaluate(self, t):
            raise AssertionError("never called")

    verdict = judge(dynamics_problem, Broken())
    assert verdict.max_ratio == {"velocity": None, "acceleration": None, "jerk": None, "torque": None}
