"""Property tests of the parametric B-spline (methods/bspline.py) and the GA's determinism.

Random splines: n control points (7..12), strictly increasing time control points from random
positive increments, joint control points clamped at random start and goal configurations with
random interior ratios (a ratio r puts a control point at q_start + r (q_goal - q_start)).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from methods import REGISTRY, bspline
from methods.bspline import ParametricBSplineTrajectory

#: derandomized (the same examples on every run), no deadline, few examples: a few seconds
PROPERTY_SETTINGS = settings(derandomize=True, max_examples=40, deadline=None, database=None)

#: time increments T[k+1] - T[k], s: a factor 20 between the shortest and the longest
INCREMENTS = st.floats(0.05, 1.0)
#: interior control-point ratios, the GA's default decoding range
RATIOS = st.floats(-0.25, 1.25)
#: joint angles, rad (about +-175 deg)
ANGLES = st.floats(-3.05, 3.05)


@st.composite
def clamped_splines(draw, population: int = 1):
    """``population`` clamped random splines sharing n and dof.

    Returns
    -------
    T : (population, n) s;  Q : (population, n, dof) rad
    """
    n = draw(st.integers(7, 12), label="control points")
    dof = draw(st.integers(1, 6), label="dof")
    increments = draw(arrays(float, (population, n - 1), elements=INCREMENTS), label="increments")
    ratios = draw(arrays(float, (population, n - 6, dof), elements=RATIOS), label="ratios")
    q_start = draw(arrays(float, dof, elements=ANGLES), label="q_start")
    q_goal = draw(arrays(float, dof, elements=ANGLES), label="q_goal")
    interior = q_start + ratios * (q_goal - q_start)
    return bspline.time_control_points(increments), bspline.clamped_control_points(q_start, q_goal, interior)


def knots_of(trajectory: ParametricBSplineTrajectory) -> np.ndarray:
    """(segments + 1,) s, 0, the breakpoints, the duration."""
    return np.concatenate([[0.0], trajectory.breakpoints, [trajectory.duration]])


def rounding_floor(trajectory: ParametricBSplineTrajectory, order: int) -> float:
    """A generous bound on the rounding noise of the order-n time derivative:
    1e-9 max(1, |Q|) / (shortest segment)^n (the noise is about 1e-16 |Q| / (t')^n, and
    the central differences below divide it by a step 1e-5 times the shortest segment).
    It matters only for joints (nearly) at rest, whose derivatives are that noise."""
    return 1e-9 * max(1.0, np.max(np.abs(trajectory.Q))) / np.min(np.diff(knots_of(trajectory))) ** order


@PROPERTY_SETTINGS
@given(clamped_splines())
def test_analytic_derivatives_agree_with_central_differences(spline):
    T, Q = spline
    trajectory = ParametricBSplineTrajectory(T[0], Q[0])
    knots = knots_of(trajectory)
    # three times inside every segment, where q(t) is smooth, and a step that stays inside
    fractions = np.array([0.25, 0.5, 0.75])
    t = (knots[:-1, None] + fractions * np.diff(knots)[:, None]).ravel()
    step = 1e-5 * np.min(np.diff(knots))
    before, now, after = (trajectory.evaluate(t + offset) for offset in (-step, 0.0, step))
    for order in (1, 2, 3):  # velocity, acceleration, jerk
        central = (after[order - 1] - before[order - 1]) / (2 * step)
        # relative to the size of that derivative on each joint
        tolerance = 1e-6 * np.max(np.abs(now[order]), axis=0) + rounding_floor(trajectory, order)
        error = np.max(np.abs(central - now[order]), axis=0)
        assert np.all(error <= tolerance), f"derivative {order}: errors {error} > {tolerance}"


@PROPERTY_SETTINGS
@given(clamped_splines())
def test_position_at_the_knots_is_the_b_spline_average_of_the_control_points(spline):
    # t(u) mapped back to u: at the join of segments i-1 and i, q = (Q[i] + 4 Q[i+1] + Q[i+2]) / 6
    T, Q = spline
    trajectory = ParametricBSplineTrajectory(T[0], Q[0])
    q = trajectory.evaluate(knots_of(trajectory))[0]
    expected = (Q[0, :-2] + 4 * Q[0, 1:-1] + Q[0, 2:]) / 6
    np.testing.assert_allclose(q, expected, rtol=0, atol=1e-9)


@PROPERTY_SETTINGS
@given(clamped_splines())
def test_clamped_ends_are_at_rest_at_start_and_goal(spline):
    T, Q = spline
    trajectory = ParametricBSplineTrajectory(T[0], Q[0])
    q, qd, qdd, _ = trajectory.evaluate(np.array([0.0, trajectory.duration]))
    np.testing.assert_allclose(q, Q[0, [0, -1]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=rounding_floor(trajectory, 1))
    np.testing.assert_allclose(qdd, 0.0, atol=rounding_floor(trajectory, 2))


def sampled_extrema(trajectory: ParametricBSplineTrajectory, samples_per_segment: int):
    """Max |qd|, |qdd|, |qddd| per joint through ``evaluate``, at ``samples_per_segment``
    equally spaced u on every segment, ends included.

    The ends are moved 1e-9 inside (u = 1e-9 and 1 - 1e-9), so that ``evaluate`` stays on the
    segment's own side of each knot, where the jerk jumps.

    Returns
    -------
    velocity, acceleration, jerk : each (dof,), rad/s, rad/s^2, rad/s^3
    """
    u = np.linspace(0.0, 1.0, samples_per_segment)
    u[[0, -1]] = 1e-9, 1.0 - 1e-9
    powers = np.stack([u**3, u**2, u, np.ones_like(u)])  # (4, m)
    start = bspline.knot_times(trajectory.T)[0]  # the trajectory's time 0
    t = (bspline.segment_coefficients(trajectory.T) @ powers).ravel() - start
    _, qd, qdd, qddd = trajectory.evaluate(np.clip(t, 0.0, trajectory.duration))
    return tuple(np.max(np.abs(x), axis=0) for x in (qd, qdd, qddd))


#: refinement of the dense u-grid over population_extrema's
REFINEMENT = 32
#: population_extrema refines each segment's largest sample by a parabola, so its error is
#: O(step^3), step = 1 / (samples - 1): |extremum / dense maximum - 1| <= C step^3. The worst
#: C seen on 1800 random splines with 20:1 jumps between increments: 11, 58, 163 (velocity,
#: acceleration, jerk) below the dense maximum, 13, 60, 96 above it.
SAMPLING_ERROR_CONSTANT = 300.0


@PROPERTY_SETTINGS
@given(clamped_splines(population=3), st.integers(16, 32))
def test_population_extrema_agree_with_sampling_each_trajectory(spline, samples_per_segment):
    T, Q = spline
    extrema = bspline.population_extrema(T, Q, samples_per_segment)  # 3 x (pop, dof)
    closeness = SAMPLING_ERROR_CONSTANT / (samples_per_segment - 1) ** 3
    for individual in range(len(T)):
        trajectory = ParametricBSplineTrajectory(T[individual], Q[individual])
        same = sampled_extrema(trajectory, samples_per_segment)
        dense = sampled_extrema(trajectory, (samples_per_segment - 1) * REFINEMENT + 1)
        for order, (name, extremum, sampled, fine) in enumerate(
                zip(("velocity", "acceleration", "jerk"), extrema, same, dense), start=1):
            extremum = extremum[individual]
            floor = rounding_floor(trajectory, order)
            # never below the samples it takes (up to the 1e-9 shift of the ends) ...
            assert np.all(extremum >= sampled * (1 - 1e-6) - floor), f"{name}: {extremum} < samples {sampled}"
            # ... and close to the dense maximum, from either side
            np.testing.assert_allclose(extremum, fine, rtol=closeness, atol=floor, err_msg=name)


def motion(plan, samples: int = 101) -> tuple:
    """The planned motion as plain arrays: duration (s), then q, qd, qdd, qddd at ``samples``
    equally spaced times."""
    trajectory = plan.trajectory
    return (trajectory.duration, *trajectory.evaluate(np.linspace(0.0, trajectory.duration, samples)))


@settings(PROPERTY_SETTINGS, max_examples=10)
@given(st.integers(0, 2**16), st.integers(0, 2**32 - 2))
def test_the_same_seed_gives_the_same_ga_result(random_problem, task_seed, seed):
    problem = random_problem(task_seed)
    planner = REGISTRY["bspline-ga"](population=10, generations=3)
    first, second = planner.plan(problem, seed=seed), planner.plan(problem, seed=seed)
    assert (first.status, first.message) == (second.status, second.message)
    for a, b in zip(motion(first), motion(second), strict=True):
        np.testing.assert_array_equal(a, b)
    # and the seed matters: another seed finds another motion
    other = motion(planner.plan(problem, seed=seed + 1))
    assert any(not np.array_equal(a, b) for a, b in zip(motion(first), other))
