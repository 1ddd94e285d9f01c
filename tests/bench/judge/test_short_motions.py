"""The judge on very short motions: no feasible verdict for a motion whose jump from rest is
small in absolute terms, that hides a violation between its ends, or that never gets where it
should; and the consistency check is exact for smooth trajectories (a correct one never fails
it, however short) while a ``qddd`` that is half the truth is caught."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench import judge, lower_bound
from bench.judge.bound import below_bound
from methods import REGISTRY, PiecewisePolynomial, Problem
from methods.trajectory import at_rest

Q_START = np.array([0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472])
#: rest-to-rest profiles p(s) on [0, 1]: p(0) = 0, p(1) = 1, zero p' and p'' at both ends
QUINTIC = np.polynomial.Polynomial([0, 0, 0, 10, -15, 6])
BUMP = np.polynomial.Polynomial([0, 0, 0, 1, -3, 3, -1])  # s^3 (1 - s)^3: zero value, p', p'' at both ends
SETTINGS = settings(derandomize=True, max_examples=30, deadline=None, database=None)


def _move(robot, distance: float, joint: int = 0) -> Problem:
    goal = Q_START.copy()
    goal[joint] += distance
    return Problem(robot, Q_START, goal)


@pytest.mark.parametrize("distance", [1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-2])
def test_poly3_s_jump_from_rest_is_seen_however_short_the_move(robot, distance):
    """Its acceleration jumps to 6 d / T^2 at t = 0: a tiny number for a tiny move, but still a
    jump (an unbounded jerk), seen over the judge's resolution, which scales with the motion."""
    problem = _move(robot, distance)
    verdict = judge(problem, REGISTRY["poly3"]().plan(problem).trajectory)
    assert verdict.violated == ("boundary",), verdict.reasons
    assert all("a jump from rest, i.e. an unbounded jerk" in r or "a jump to rest" in r for r in verdict.reasons)


class _Excursion:
    """0.5 ms that claim to stand still at ``q``, while joint 1 makes a 10 urad excursion and back
    in between: nothing is wrong at the two ends, the only samples a 1 ms grid would take."""

    duration, breakpoints = 5e-4, np.zeros(0)

    def __init__(self, q):
        self._q = np.asarray(q)

    def evaluate(self, t):
        q = np.tile(self._q, (len(t), 1))
        q[:, 0] += 1e-5 * np.sin(np.pi * np.asarray(t) / self.duration) ** 2
        return q, np.zeros_like(q), np.zeros_like(q), np.zeros_like(q)


def test_what_happens_inside_a_motion_shorter_than_a_millisecond_is_seen(robot):
    problem = Problem(robot, Q_START, Q_START)
    verdict = judge(problem, _Excursion(Q_START))
    assert verdict.violated == ("consistency",), verdict.reasons
    assert verdict.reasons[0].startswith("consistency: qd disagrees with q on joint 1")


@pytest.mark.parametrize("distance", [1e-10, 1e-7, 1e-5])
def test_standing_still_never_reaches_a_tiny_goal(robot, distance):
    """The end positions' tolerance is a fraction of the move (here far below the 1e-6 rad of
    larger moves): a motion that does not move is not a zero-second solution."""
    problem = _move(robot, distance, joint=3)
    verdict = judge(problem, at_rest(problem.q_start))
    assert verdict.violated == ("boundary",) and " ends at " in verdict.reasons[0], verdict.reasons
    assert below_bound(0.0, lower_bound(problem))  # what the harness would have had to refuse


@pytest.mark.parametrize("distance", [1e-10, 1e-8, 1e-6, 1e-4, 1e-2, 1.0])
def test_poly5_and_ruckig_are_feasible_on_short_moves_and_never_below_the_bound(robot, distance):
    for name in ("poly5", "ruckig") if distance >= 1e-6 else ("poly5",):  # below 1e-6 rad Ruckig ends off its goal
        problem = _move(robot, distance, joint=4)
        verdict = judge(problem, REGISTRY[name]().plan(problem).trajectory)
        assert verdict.feasible, (name, verdict.reasons)
        assert not below_bound(verdict.duration_s, lower_bound(problem))


@st.composite
def smooth_motions(draw, robot):
    """(problem, trajectory): a random smooth rest-to-rest polynomial (the quintic plus a bump,
    different per joint), from 1 ms to 3 s long, timed so that its largest ratio is 0.9."""
    T = 10 ** draw(st.floats(-3.0, 0.5), label="log10 duration")
    shapes = draw(st.lists(st.floats(-2.0, 2.0), min_size=6, max_size=6), label="bump weights")
    directions = np.array(draw(st.lists(st.floats(0.1, 1.0), min_size=6, max_size=6), label="directions"))
    signs = np.array(draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=6, max_size=6), label="signs"))
    s = np.linspace(0.0, 1.0, 20001)
    profiles = [QUINTIC + w * BUMP for w in shapes]
    peaks = np.array([[np.abs(p.deriv(k)(s)).max() / T**k for k in (1, 2, 3)] for p in profiles])  # (6, 3)
    limits = np.stack([robot.limits.velocity, robot.limits.acceleration, robot.limits.jerk], axis=1)
    scale = 0.9 / np.max(directions[:, None] * peaks / limits)
    displacement = signs * directions * scale
    coefficients = np.zeros((1, 7, 6))
    for j, profile in enumerate(profiles):
        coefficients[0, :, j] = np.pad(profile.coef, (0, 7 - len(profile.coef))) / T ** np.arange(7) * displacement[j]
    coefficients[0, 0] += Q_START
    return Problem(robot, Q_START, Q_START + displacement), PiecewisePolynomial([0.0, T], coefficients)


class Lying:
    """``trajectory`` whose ``qddd`` is half the truth."""

    def __init__(self, trajectory):
        self._trajectory, self.duration, self.breakpoints = trajectory, trajectory.duration, trajectory.breakpoints

    def evaluate(self, t):
        q, qd, qdd, qddd = self._trajectory.evaluate(t)
        return q, qd, qdd, qddd / 2


def test_the_consistency_check_is_exact_for_smooth_motions_and_catches_half_a_jerk(robot):
    @SETTINGS
    @given(smooth_motions(robot))
    def check(motion):
        problem, trajectory = motion
        verdict = judge(problem, trajectory)
        assert verdict.feasible, verdict.reasons
        assert 0.89 < max(verdict.max_ratio.values()) < 0.9 + 1e-6
        lying = judge(problem, Lying(trajectory))
        assert "consistency" in lying.violated and all(
            r.startswith("consistency: qddd disagrees with qdd") for r in lying.reasons), lying.reasons

    check()
