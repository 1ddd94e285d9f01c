"""PiecewisePolynomial and TimeScaled: derivatives agree with finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from methods import PiecewisePolynomial, Trajectory
from methods.trajectory import TimeScaled


def random_polynomial(seed: int = 0) -> PiecewisePolynomial:
    """3 pieces of order 5 on 2 joints, discontinuous at the knots (the class does not care)."""
    rng = np.random.default_rng(seed)
    knots = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 3))])
    return PiecewisePolynomial(knots, rng.normal(size=(3, 6, 2)))


def interior_times(trajectory, count: int = 200, margin: float = 1e-3) -> np.ndarray:
    """Times at least ``margin`` away from every breakpoint and both ends."""
    knots = np.concatenate([[0.0], trajectory.breakpoints, [trajectory.duration]])
    t = np.linspace(0.0, trajectory.duration, count)
    return t[np.min(np.abs(t[:, None] - knots[None]), axis=1) > margin]


def assert_derivatives_match_central_differences(trajectory, step: float = 1e-5):
    t = interior_times(trajectory)
    before, after = trajectory.evaluate(t - step), trajectory.evaluate(t + step)
    now = trajectory.evaluate(t)
    for order in range(1, 4):
        central = (after[order - 1] - before[order - 1]) / (2 * step)
        np.testing.assert_allclose(central, now[order], rtol=1e-6, atol=1e-6)


def test_piecewise_polynomial_derivatives_agree_with_finite_differences():
    assert_derivatives_match_central_differences(random_polynomial())


def test_piecewise_polynomial_layout():
    trajectory = random_polynomial()
    assert isinstance(trajectory, Trajectory)
    assert trajectory.dof == 2
    knots = trajectory.breakpoints
    assert knots.shape == (2,)
    assert trajectory.duration > knots[-1] > knots[0] > 0
    values = trajectory.evaluate(np.array([0.0, knots[0], trajectory.duration]))
    assert len(values) == 4 and all(v.shape == (3, 2) for v in values)


def test_piecewise_polynomial_evaluates_each_piece_in_its_own_time():
    # two pieces, q = 1 + 2 tau on the first and 10 + 3 tau^2 on the second (tau from the knot)
    coefficients = np.zeros((2, 3, 1))
    coefficients[0, :, 0] = [1.0, 2.0, 0.0]
    coefficients[1, :, 0] = [10.0, 0.0, 3.0]
    trajectory = PiecewisePolynomial([0.0, 1.0, 3.0], coefficients)
    q, qd, qdd, qddd = trajectory.evaluate(np.array([0.5, 1.0, 2.0, 3.0]))
    np.testing.assert_allclose(q[:, 0], [2.0, 10.0, 13.0, 22.0])
    np.testing.assert_allclose(qd[:, 0], [2.0, 0.0, 6.0, 12.0])
    np.testing.assert_allclose(qdd[:, 0], [0.0, 6.0, 6.0, 6.0])
    np.testing.assert_array_equal(qddd[:, 0], 0.0)


def test_low_order_pieces_have_zero_higher_derivatives():
    constant = PiecewisePolynomial([0.0, 2.0], np.full((1, 1, 3), 0.7))
    q, qd, qdd, qddd = constant.evaluate(np.linspace(0, 2, 5))
    np.testing.assert_array_equal(q, 0.7)
    for derivative in (qd, qdd, qddd):
        assert derivative.shape == (5, 3)
        np.testing.assert_array_equal(derivative, 0.0)


@pytest.mark.parametrize("breakpoints, coefficients, words", [
    ([0.0, 1.0], np.zeros((2, 4, 6)), "one entry more"),
    ([0.0, 2.0, 1.0], np.zeros((2, 4, 6)), "non-decreasing"),
    ([1.0, 2.0], np.zeros((1, 4, 6)), "start at 0"),
    ([0.0, 1.0], np.zeros((4, 6)), "shape"),
])
def test_piecewise_polynomial_rejects_a_bad_layout(breakpoints, coefficients, words):
    with pytest.raises(ValueError, match=words):
        PiecewisePolynomial(breakpoints, coefficients)


@pytest.mark.parametrize("k", [0.5, 3.0])
def test_time_scaled_is_the_same_motion_slower_or_faster(k):
    original = random_polynomial(1)
    scaled = TimeScaled(original, k)
    assert scaled.duration == pytest.approx(k * original.duration)
    np.testing.assert_allclose(scaled.breakpoints, k * original.breakpoints)
    t = interior_times(original)
    for order, (mine, theirs) in enumerate(zip(scaled.evaluate(k * t), original.evaluate(t))):
        np.testing.assert_allclose(mine, theirs / k**order, rtol=1e-12)
    assert_derivatives_match_central_differences(scaled)


@pytest.mark.parametrize("k", [0.0, -1.0, float("nan")])
def test_time_scaled_needs_a_positive_factor(k):
    with pytest.raises(ValueError, match="factor"):
        TimeScaled(random_polynomial(), k)
