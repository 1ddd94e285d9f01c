"""The judge, on trajectories made for the purpose: each fails for the right reason."""

from __future__ import annotations

import importlib
import json

import numpy as np
import pytest

from bench import Verdict, judge
from bench.judge import BREAKPOINT_OFFSET_S, CONSTRAINTS, MAX_STEP_S, MIN_SPACING_S, sample_times
from methods import PiecewisePolynomial, Problem
from methods.ruckig_planner import RuckigPlanner
from methods.trajectory import TimeScaled


class Altered:
    """``trajectory`` with ``change(t, (q, qd, qdd, qddd))`` applied to what it returns."""

    def __init__(self, trajectory, change):
        self.duration = trajectory.duration
        self.breakpoints = trajectory.breakpoints
        self._trajectory = trajectory
        self._change = change

    def evaluate(self, t):
        return self._change(t, self._trajectory.evaluate(t))


def ruckig(problem: Problem):
    return RuckigPlanner().plan(problem).trajectory


def rest_to_rest_cubic(problem: Problem) -> PiecewisePolynomial:
    """The cubic ``q0 + D (3 s^2 - 2 s^3)``, s = t / T, in the shortest T its velocity and
    acceleration allow; it starts and ends with a non-zero acceleration."""
    D = problem.displacement
    T = float(np.max(np.maximum(1.5 * np.abs(D) / problem.velocity, np.sqrt(6 * np.abs(D) / problem.acceleration))))
    coefficients = np.stack([problem.q_start, 0 * D, 3 * D / T**2, -2 * D / T**3])
    return PiecewisePolynomial([0.0, T], coefficients[None])


@pytest.fixture(scope="module")
def paper_ruckig(paper_problem):
    return ruckig(paper_problem)


@pytest.fixture(scope="module")
def paper_verdict(paper_problem, paper_ruckig):
    return judge(paper_problem, paper_ruckig)


def test_ruckig_on_the_paper_task_is_feasible(paper_verdict):
    assert isinstance(paper_verdict, Verdict)
    assert paper_verdict.feasible
    assert paper_verdict.violated == ()
    assert paper_verdict.reasons == []
    assert paper_verdict.duration_s == pytest.approx(3.4853, abs=1e-4)
    # Ruckig saturates acceleration and jerk; its velocity stays well below the limit
    assert paper_verdict.max_ratio["jerk"] == pytest.approx(1.0, abs=1e-6)
    assert paper_verdict.max_ratio["acceleration"] == pytest.approx(1.0, abs=1e-6)
    assert paper_verdict.max_ratio["velocity"] < 0.5
    assert paper_verdict.boundary_error["position"] < 1e-9


def test_verdict_is_json_serialisable(paper_verdict):
    row = json.loads(json.dumps(paper_verdict.to_dict(), allow_nan=False))
    assert set(row) == {"feasible", "duration_s", "max_ratio", "boundary_error", "reasons", "violated",
                        "min_clearance_m"}
    assert row["min_clearance_m"] is None  # no obstacles
    assert set(row["max_ratio"]) == {"velocity", "acceleration", "jerk"}
    assert set(row["boundary_error"]) == {"position", "velocity", "acceleration"}


def test_exceeding_the_velocity_limit_by_one_percent_is_infeasible(robot, paper_problem):
    # A velocity-bound version of the paper's task: planned within (v, a / 1.01^2, j / 1.01^3),
    # then played 1 % faster, so only the velocity exceeds its limit, by exactly 1 %.
    limits = robot.limits
    slow = Problem(robot, paper_problem.q_start, paper_problem.q_goal, velocity=0.3 * limits.velocity)
    planned = ruckig(Problem(robot, slow.q_start, slow.q_goal, velocity=slow.velocity,
                             acceleration=slow.acceleration / 1.01**2, jerk=slow.jerk / 1.01**3))
    verdict = judge(slow, TimeScaled(planned, 1 / 1.01))
    assert not verdict.feasible
    assert verdict.violated == ("velocity",)
    assert verdict.max_ratio["velocity"] == pytest.approx(1.01, rel=1e-8)
    assert verdict.max_ratio["acceleration"] <= 1 + 1e-8
    assert verdict.max_ratio["jerk"] <= 1 + 1e-8
    assert len(verdict.reasons) == 1
    assert verdict.reasons[0].startswith("velocity limit exceeded on joint 4 at t = ")
    assert "1.01 x limit (0.9519 rad/s > 0.9425 rad/s)" in verdict.reasons[0]


@pytest.mark.parametrize("k", [1.5, 2.0, 4.0, 0.99])
def test_time_scaling_scales_the_ratios(paper_problem, paper_ruckig, paper_verdict, k):
    verdict = judge(paper_problem, TimeScaled(paper_ruckig, k))
    for order, name in enumerate(("velocity", "acceleration", "jerk"), start=1):
        assert verdict.max_ratio[name] == pytest.approx(paper_verdict.max_ratio[name] / k**order, rel=1e-8)
    assert verdict.duration_s == pytest.approx(k * paper_verdict.duration_s, rel=1e-12)
    if k > 1:
        assert verdict.feasible
    else:  # 1 % faster: Ruckig's saturated acceleration and jerk now exceed their limits
        assert verdict.violated == ("acceleration", "jerk")


def test_cubic_rest_to_rest_jumps_in_acceleration_at_both_ends(paper_problem):
    cubic = rest_to_rest_cubic(paper_problem)
    verdict = judge(paper_problem, cubic)
    assert verdict.violated == ("boundary",)
    assert verdict.max_ratio["velocity"] <= 1 + 1e-9 and verdict.max_ratio["acceleration"] <= 1 + 1e-9
    assert verdict.boundary_error["position"] < 1e-12 and verdict.boundary_error["velocity"] < 1e-12
    assert verdict.boundary_error["acceleration"] > 0.5
    moving = np.flatnonzero(paper_problem.displacement)
    assert len(verdict.reasons) == 2 * len(moving)  # every moving joint, at both ends
    assert all("acceleration" in r and "unbounded jerk" in r for r in verdict.reasons)
    assert sum(" starts with acceleration " in r for r in verdict.reasons) == len(moving)
    assert sum(" ends with acceleration " in r for r in verdict.reasons) == len(moving)


def test_a_qddd_that_says_half_the_jerk_is_inconsistent(paper_problem, paper_ruckig):
    lying = Altered(paper_ruckig, lambda t, x: (x[0], x[1], x[2], x[3] / 2))
    verdict = judge(paper_problem, lying)
    assert verdict.violated == ("consistency",)
    assert verdict.max_ratio["jerk"] == pytest.approx(1.0, abs=1e-6)  # the judge's own view
    assert all(r.startswith("consistency: qddd disagrees with qdd on joint ") for r in verdict.reasons)
    assert len(verdict.reasons) == paper_problem.dof  # every joint reaches its jerk limit


def test_a_velocity_that_lies_is_inconsistent(paper_problem, paper_ruckig):
    lying = Altered(paper_ruckig, lambda t, x: (x[0], 0.9 * x[1], x[2], x[3]))
    verdict = judge(paper_problem, lying)
    assert "consistency" in verdict.violated
    assert any(r.startswith("consistency: qd disagrees with q on joint 4") for r in verdict.reasons)


def test_ending_a_milliradian_short_of_the_goal_is_a_boundary_failure(robot, paper_problem):
    short_goal = paper_problem.q_goal - 1e-3 * np.sign(paper_problem.displacement) * (np.arange(6) == 3)
    short = ruckig(Problem(robot, paper_problem.q_start, short_goal))
    verdict = judge(paper_problem, short)
    assert verdict.violated == ("boundary",)
    assert verdict.boundary_error["position"] == pytest.approx(1e-3, rel=1e-9)
    assert verdict.reasons == [
        "boundary: joint 4 ends at -1.569800 rad, 0.001 rad from the goal -1.570800 rad (tolerance 1e-06 rad)"]


def bang_bang(problem: Problem, declare_breakpoint: bool) -> PiecewisePolynomial:
    """Acceleration +a then -a (no jerk limit): qdd jumps by 2a at T/2 while qddd says 0."""
    D = problem.displacement
    T = 2.0 * np.sqrt(np.max(np.abs(D) / problem.acceleration))
    a = 4 * D / T**2
    half = T / 2
    pieces = np.stack([
        [problem.q_start, 0 * D, a / 2],
        [problem.q_start + D / 2, a * half, -a / 2],
    ])
    trajectory = PiecewisePolynomial([0.0, half, T], pieces)
    if not declare_breakpoint:
        trajectory.breakpoints = np.empty(0)
    return trajectory


@pytest.mark.parametrize("declare_breakpoint", [True, False])
def test_an_acceleration_jump_is_an_unbounded_jerk(paper_problem, declare_breakpoint):
    trajectory = bang_bang(paper_problem, declare_breakpoint)
    verdict = judge(paper_problem, trajectory)
    assert np.all(trajectory.evaluate(sample_times(trajectory.duration, np.empty(0)))[3] == 0)
    assert verdict.violated == ("boundary", "jerk")
    assert verdict.max_ratio["jerk"] > 1e3
    assert verdict.max_ratio["acceleration"] == pytest.approx(1.0, rel=1e-12)
    jerk_reasons = [r for r in verdict.reasons if r.startswith("jerk limit exceeded")]
    assert len(jerk_reasons) == 6
    middle = f"at t = {trajectory.duration / 2:.4f} s" if declare_breakpoint else "at t = "
    assert all(middle in r and "qdd changes by" in r and "own qddd is at most 0 rad/s^3" in r
               for r in jerk_reasons)


def test_leaving_the_joint_range_is_a_position_failure(robot):
    q0 = np.array([3.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    problem = Problem(robot, q0, q0)
    T, height = 20.0, 0.1  # out to 3.1 rad and back; the range ends at 175 deg = 3.0543 rad
    bump = np.polynomial.Polynomial([0, 0, 0, 1]) * np.polynomial.Polynomial([1, -1]) ** 3 * 64 * height
    coefficients = np.zeros((1, 7, 6))
    coefficients[0, :, 0] = bump.coef / T ** np.arange(7)
    coefficients[0, 0] += q0
    verdict = judge(problem, PiecewisePolynomial([0.0, T], coefficients))
    assert verdict.violated == ("position",)
    assert verdict.reasons == ["position limit exceeded on joint 1 at t = 10.0000 s: 3.1 rad > upper limit 3.05433 rad"]


def nan_after_half(t, x):
    q, qd, qdd, qddd = (np.array(v) for v in x)
    qd[t > t[-1] / 2, 2] = np.nan
    return q, qd, qdd, qddd


@pytest.mark.parametrize("change, words", [
    (nan_after_half, "returned nan in qd on joint 3 at t = "),
    (lambda t, x: (x[0], x[1], x[2]), "returned 3 arrays, expected 4"),
    (lambda t, x: (x[0][:, :5], x[1], x[2], x[3]), "returned q of shape"),
    (lambda t, x: (x[0], x[1], x[2], np.full_like(x[3], np.inf)), "returned inf in qddd on joint 1 at t = 0.0000 s"),
    (lambda t, x: 1 / 0, "trajectory.evaluate raised ZeroDivisionError"),
    (lambda t, x: (x[0], x[1], x[2], "jerk"), "qddd that is not numeric"),
])
def test_a_broken_trajectory_is_infeasible_with_a_reason(paper_problem, paper_ruckig, change, words):
    verdict = judge(paper_problem, Altered(paper_ruckig, change))
    assert verdict.violated == ("evaluation",)
    assert not verdict.feasible
    assert len(verdict.reasons) == 1 and verdict.reasons[0].startswith("evaluation: ")
    assert words in verdict.reasons[0]
    assert verdict.max_ratio == {"velocity": None, "acceleration": None, "jerk": None}
    json.dumps(verdict.to_dict(), allow_nan=False)


@pytest.mark.parametrize("duration, words", [
    (float("nan"), "not a finite number"),
    (float("inf"), "not a finite number"),
    (-1.0, "negative"),
    (1e7, "longer than the judge accepts"),
    ("soon", "cannot read the duration"),
])
def test_a_bad_duration_is_infeasible_with_a_reason(paper_problem, paper_ruckig, duration, words):
    trajectory = Altered(paper_ruckig, lambda t, x: x)
    trajectory.duration = duration
    verdict = judge(paper_problem, trajectory)
    assert verdict.violated == ("evaluation",)
    assert words in verdict.reasons[0]
    json.dumps(verdict.to_dict(), allow_nan=False)


def test_bad_breakpoints_are_infeasible_with_a_reason(paper_problem, paper_ruckig):
    trajectory = Altered(paper_ruckig, lambda t, x: x)
    trajectory.breakpoints = [1.0, float("nan")]
    verdict = judge(paper_problem, trajectory)
    assert verdict.violated == ("evaluation",)
    assert "breakpoints" in verdict.reasons[0]


def test_zero_duration_is_feasible_when_start_and_goal_coincide(robot, paper_problem):
    q = paper_problem.q_start
    standing = PiecewisePolynomial([0.0, 0.0], np.stack([q, 0 * q])[None])
    verdict = judge(Problem(robot, q, q), standing)
    assert verdict.feasible
    assert verdict.duration_s == 0.0
    assert verdict.max_ratio == {"velocity": 0.0, "acceleration": 0.0, "jerk": 0.0}
    moving = judge(paper_problem, standing)
    assert moving.violated == ("boundary",)
    assert all(" ends at " in r for r in moving.reasons)


@pytest.mark.parametrize("make", [bang_bang, rest_to_rest_cubic, ruckig])
def test_judging_in_chunks_gives_the_same_verdict(monkeypatch, paper_problem, make):
    trajectory = make(paper_problem, True) if make is bang_bang else make(paper_problem)
    whole = judge(paper_problem, trajectory)
    monkeypatch.setattr(importlib.import_module("bench.judge.verdict"), "CHUNK_SAMPLES", 97)
    assert judge(paper_problem, trajectory) == whole


def test_violated_names_come_from_the_documented_set():
    assert set(CONSTRAINTS) == {"velocity", "acceleration", "jerk", "boundary", "consistency", "position",
                                "evaluation", "torque", "collision"}


def test_sample_times_are_dense_and_straddle_every_breakpoint():
    breakpoints = np.array([0.3, 1.0000004, 1.0000009, 2.5, 3.9999999])
    t = sample_times(4.0, breakpoints)
    assert t[0] == 0.0 and t[-1] == 4.0
    assert np.all(np.diff(t) <= MAX_STEP_S + 1e-15)
    assert np.all(np.diff(t) >= MIN_SPACING_S)
    for b in (0.3, 2.5):
        assert np.any(np.isclose(t, b - BREAKPOINT_OFFSET_S, rtol=0, atol=1e-15))
        assert np.any(np.isclose(t, b + BREAKPOINT_OFFSET_S, rtol=0, atol=1e-15))
    for b in breakpoints:  # samples on both sides, close by
        assert np.any((t < b) & (t > b - 2 * BREAKPOINT_OFFSET_S))
        assert np.any((t > b) & (t < b + 2 * BREAKPOINT_OFFSET_S))
    assert np.array_equal(sample_times(0.0, breakpoints), [0.0])
