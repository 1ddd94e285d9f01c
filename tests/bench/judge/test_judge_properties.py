"""Property tests of the judge under time scaling (t -> k t, methods.trajectory.TimeScaled).

Played k times slower, the n-th derivative of a motion is divided by k^n: a feasible motion
stays feasible with its velocity, acceleration and jerk ratios divided by k, k^2, k^3; played
fast enough that a limit's ratio r / k^n exceeds 1 (+ the judge's tolerance), it is infeasible
for that limit. The motions: Ruckig's plans of random tasks, and random rest-to-rest B-splines
timed to just meet the limits.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bench import judge
from bench.judge import RELATIVE_TOLERANCE
from methods import REGISTRY, Problem, bspline
from methods.bspline import ParametricBSplineTrajectory
from methods.trajectory import TimeScaled

#: derandomized (the same examples on every run), no deadline, few examples: a few seconds
PROPERTY_SETTINGS = settings(derandomize=True, max_examples=25, deadline=None, database=None)
#: the B-spline motions take longer to judge (longer, and evaluated by Newton's method)
BSPLINE_SETTINGS = settings(PROPERTY_SETTINGS, max_examples=15)

#: limit name -> the order n of its derivative
ORDERS = {"velocity": 1, "acceleration": 2, "jerk": 3}

TASK_SEEDS = st.integers(0, 2**16)
#: slow-down factors k
SLOWER = st.floats(1.0, 3.0, exclude_min=True)
#: fractions of the speed-up factor at which a limit binds
FASTER = st.floats(0.5, 0.99)


#: the largest ratio of the B-spline motions, below 1 by more than the judge's sampling error
BSPLINE_PEAK_RATIO = 0.99


def ruckig_motion(problem: Problem):
    """Ruckig's time-optimal plan of ``problem`` (feasible, with acceleration and jerk binding)."""
    return REGISTRY["ruckig"]().plan(problem).trajectory


@st.composite
def bspline_motions(draw, random_problem):
    """(problem, trajectory): a random clamped B-spline from the task's start to its goal, timed
    so that its largest ratio (in the judge's view) is about :data:`BSPLINE_PEAK_RATIO`.

    The interior ratios are sorted per joint in [0, 1], so each joint moves monotonically
    (the variation-diminishing property) between start and goal (the convex hull property),
    hence inside the joint range; time increments within a factor 2 of each other keep the
    motion smooth and short (6 to 13 s), so the judge has few samples to take.
    """
    problem = random_problem(draw(TASK_SEEDS, label="task seed"))
    n = draw(st.integers(7, 12), label="control points")
    increments = draw(arrays(float, n - 1, elements=st.floats(0.5, 1.0)), label="increments")
    ratios = np.sort(draw(arrays(float, (n - 6, problem.dof), elements=st.floats(0.0, 1.0)), label="ratios"), axis=0)
    T = bspline.time_control_points(increments)
    Q = bspline.clamped_control_points(problem.q_start, problem.q_goal,
                                       problem.q_start + ratios * problem.displacement)
    T = T * (2.0 / ParametricBSplineTrajectory(T, Q).duration)  # 2 s: 2000 samples to measure it
    ratio = judge(problem, ParametricBSplineTrajectory(T, Q)).max_ratio
    # played s times slower the ratios are r_n / s^n: the s that brings the largest to the target
    stretch = max((ratio[name] / BSPLINE_PEAK_RATIO) ** (1 / order) for name, order in ORDERS.items())
    return problem, ParametricBSplineTrajectory(stretch * T, Q)


def judged(problem: Problem, trajectory):
    """The verdict on ``trajectory``, which must be feasible (the properties start from one)."""
    verdict = judge(problem, trajectory)
    assert verdict.feasible, verdict.reasons
    return verdict


def assert_slowing_down_keeps_it_feasible(problem: Problem, trajectory, factor: float):
    original = judged(problem, trajectory).max_ratio
    slowed = judge(problem, TimeScaled(trajectory, factor))
    assert slowed.feasible, slowed.reasons
    assert slowed.duration_s == pytest.approx(factor * trajectory.duration, rel=1e-12)
    for name, order in ORDERS.items():
        assert slowed.max_ratio[name] == pytest.approx(original[name] / factor**order, rel=1e-4), name


def assert_speeding_up_past_each_limit_violates_it(problem: Problem, trajectory, shortfall: float):
    """Played at ``shortfall`` (< 1) times the speed-up that makes limit n binding, r_n / k^n is
    1 / shortfall^n times the tolerated ratio: infeasible for that limit.

    (The judge's ratio of the fast motion is not compared with r_n / k^n: its 1 ms samples are
    k times sparser on the motion, so it may miss a smooth peak by more than the original did.)"""
    original = judged(problem, trajectory).max_ratio
    for name, order in ORDERS.items():
        factor = shortfall * (original[name] / (1 + RELATIVE_TOLERANCE)) ** (1 / order)
        fast = judge(problem, TimeScaled(trajectory, factor))
        assert not fast.feasible
        assert name in fast.violated, (name, fast.violated)


@PROPERTY_SETTINGS
@given(TASK_SEEDS, SLOWER)
def test_a_slower_ruckig_motion_stays_feasible_with_ratios_over_k_powers(random_problem, task_seed, factor):
    problem = random_problem(task_seed)
    assert_slowing_down_keeps_it_feasible(problem, ruckig_motion(problem), factor)


@PROPERTY_SETTINGS
@given(TASK_SEEDS, FASTER)
def test_a_faster_ruckig_motion_violates_the_limit_it_passes(random_problem, task_seed, shortfall):
    problem = random_problem(task_seed)
    assert_speeding_up_past_each_limit_violates_it(problem, ruckig_motion(problem), shortfall)


@BSPLINE_SETTINGS
@given(st.data(), SLOWER)
def test_a_slower_bspline_motion_stays_feasible_with_ratios_over_k_powers(random_problem, data, factor):
    problem, trajectory = data.draw(bspline_motions(random_problem))
    assert_slowing_down_keeps_it_feasible(problem, trajectory, factor)


@BSPLINE_SETTINGS
@given(st.data(), FASTER)
def test_a_faster_bspline_motion_violates_the_limit_it_passes(random_problem, data, shortfall):
    problem, trajectory = data.draw(bspline_motions(random_problem))
    assert_speeding_up_past_each_limit_violates_it(problem, trajectory, shortfall)
