"""The parametric cubic uniform B-spline (methods/bspline.py)."""

from __future__ import annotations

import casadi
import numpy as np
import pytest

from methods import bspline


def random_spline(seed: int, dof: int = 3, clamped: bool = True):
    """T (10,), Q (10, dof) of a random 7-segment spline."""
    rng = np.random.default_rng(seed)
    T = bspline.time_control_points(rng.uniform(0.3, 0.7, 9))
    if clamped:
        Q = bspline.clamped_control_points(rng.uniform(-1, 1, dof), rng.uniform(-1, 1, dof), rng.uniform(-1, 1, (4, dof)))
    else:
        Q = rng.uniform(-1, 1, (10, dof))
    return T, Q


def test_basis_rows_are_the_power_basis_of_eq_8():
    u = np.linspace(0, 1, 7)
    powers = np.stack([u**3, u**2, u, np.ones_like(u)], axis=1)
    expected = np.stack([(1 - u) ** 3, 3 * u**3 - 6 * u**2 + 4, -3 * u**3 + 3 * u**2 + 3 * u + 1, u**3], axis=1) / 6
    np.testing.assert_allclose(powers @ bspline.BASIS, expected, atol=1e-15)


def test_segment_coefficients_agree_with_the_backend_agnostic_list():
    _, Q = random_spline(0, clamped=False)
    listed = np.stack(bspline.segment_coefficient_list(Q))
    np.testing.assert_allclose(bspline.segment_coefficients(Q), listed, atol=1e-15)


def test_parametric_derivatives_match_the_literal_equations_12_to_14():
    rng = np.random.default_rng(1)
    t1, t2, t3, q1, q2, q3 = rng.uniform(-1, 1, (6, 50))
    t1 = np.abs(t1) + 0.1
    V, A, J = bspline.parametric_derivatives(t1, t2, t3, q1, q2, q3)
    np.testing.assert_allclose(V, q1 / t1)
    np.testing.assert_allclose(A, (q2 * t1 - q1 * t2) / t1**3)
    np.testing.assert_allclose(J, (q3 * t1**2 - q1 * t1 * t3 + 3 * q1 * t2**2 - 3 * q2 * t1 * t2) / t1**5)


@pytest.mark.parametrize("clamped", [True, False])
def test_derivatives_agree_with_finite_differences(clamped):
    T, Q = random_spline(2, clamped=clamped)
    trajectory = bspline.ParametricBSplineTrajectory(T, Q)
    knots = np.concatenate([[0.0], trajectory.breakpoints, [trajectory.duration]])
    t = np.concatenate([np.linspace(a, b, 9)[1:-1] for a, b in zip(knots[:-1], knots[1:])])  # inside segments
    h = 1e-5
    x = trajectory.evaluate(t)
    plus, minus = trajectory.evaluate(t + h), trajectory.evaluate(t - h)
    for order in range(3):
        difference = (plus[order] - minus[order]) / (2 * h)
        scale = np.max(np.abs(x[order + 1]))
        np.testing.assert_allclose(difference, x[order + 1], atol=1e-6 * scale)


def test_clamped_ends_are_at_rest():
    T, Q = random_spline(3)
    trajectory = bspline.ParametricBSplineTrajectory(T, Q)
    q, qd, qdd, _ = trajectory.evaluate(np.array([0.0, trajectory.duration]))
    np.testing.assert_allclose(q, Q[[0, -1]], atol=1e-12)
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


def test_time_control_points_start_at_zero_and_give_the_weighted_duration():
    increments = np.arange(1.0, 10.0)
    T = bspline.time_control_points(increments)
    np.testing.assert_allclose(T[0] + 4 * T[1] + T[2], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.diff(T), increments)
    weights = np.array([1 / 6, 5 / 6, 1, 1, 1, 1, 1, 5 / 6, 1 / 6])
    knots = bspline.knot_times(T)
    assert knots[0] == pytest.approx(0.0, abs=1e-12)
    assert knots[-1] == pytest.approx(increments @ weights)
    np.testing.assert_allclose(bspline.time_control_points(np.stack([increments, 2 * increments])), np.stack([T, 2 * T]))


def test_evaluate_maps_time_back_to_the_parameter():
    T, Q = random_spline(4)
    trajectory = bspline.ParametricBSplineTrajectory(T, Q)
    t = np.linspace(0, trajectory.duration, 1001)
    segment, u = trajectory.parameter_at(t)
    coefficients = bspline.segment_coefficients(T)[segment]
    np.testing.assert_allclose(((coefficients[:, 0] * u + coefficients[:, 1]) * u + coefficients[:, 2]) * u
                               + coefficients[:, 3], t, atol=1e-12)
    assert np.all((u >= 0) & (u <= 1))


def test_non_monotone_time_is_rejected():
    T = np.array([0.0, 1.0, 0.0, 1.0, 2.0, 3.0, 4.0])
    assert not bspline.is_time_monotone(T)
    with pytest.raises(ValueError, match="strictly increasing"):
        bspline.ParametricBSplineTrajectory(T, np.zeros((7, 2)))


def test_monotone_t_of_u_is_accepted_even_with_a_decreasing_control_point():
    T = np.array([0.0, 1.0, 0.9, 2.0, 3.0])  # t'(u) > 0 although T[2] < T[1]
    assert bspline.is_time_monotone(T)
    np.testing.assert_array_equal(bspline.is_time_monotone(np.stack([T, T[::-1]])), [True, False])


def test_population_extrema_match_dense_evaluation():
    pop = 5
    splines = [random_spline(10 + i) for i in range(pop)]
    T = np.stack([s[0] for s in splines])
    Q = np.stack([s[1] for s in splines])
    extrema = bspline.population_extrema(T, Q, 16)
    for i, (Ti, Qi) in enumerate(splines):
        trajectory = bspline.ParametricBSplineTrajectory(Ti, Qi)
        t = np.concatenate([np.linspace(0, trajectory.duration, 20001), trajectory.breakpoints - 1e-9,
                            trajectory.breakpoints + 1e-9])
        dense = [np.max(np.abs(x), axis=0) for x in trajectory.evaluate(np.clip(t, 0, trajectory.duration))[1:]]
        for found, true in zip(extrema, dense):
            np.testing.assert_allclose(found[i], true, rtol=1e-3)


def test_population_extrema_flag_a_reversed_time_law():
    T, Q = random_spline(5)
    extrema = bspline.population_extrema(np.stack([T, T[::-1]]), np.stack([Q, Q]), 8)
    assert all(np.all(np.isfinite(x[0])) and np.all(np.isinf(x[1])) for x in extrema)


def test_core_functions_accept_casadi_symbols():
    increments = casadi.SX.sym("dt", 9)
    interior = casadi.SX.sym("q", 4, 2)
    T = bspline.time_control_points(increments)
    Q = bspline.clamped_control_points(np.zeros(2), np.ones(2), interior)
    u = 0.3
    (t_value, t1, t2, t3) = bspline.power_derivatives(bspline.segment_coefficient_list(T)[2], u)
    (_, q1, q2, q3) = bspline.power_derivatives(bspline.segment_coefficient_list(Q)[2], u)
    V, A, J = bspline.parametric_derivatives(t1, t2, t3, q1, q2, q3)
    function = casadi.Function("f", [increments, interior], [t_value, V, A, J])

    rng = np.random.default_rng(6)
    dt, q = rng.uniform(0.3, 0.7, 9), rng.uniform(0, 1, (4, 2))
    trajectory = bspline.ParametricBSplineTrajectory(bspline.time_control_points(dt),
                                                    bspline.clamped_control_points(np.zeros(2), np.ones(2), q))
    t_symbolic, *motion = (np.asarray(x).ravel() for x in function(dt, q))
    _, qd, qdd, qddd = trajectory.evaluate(t_symbolic)
    for symbolic, numeric in zip(motion, (qd[0], qdd[0], qddd[0])):
        np.testing.assert_allclose(symbolic, numeric, rtol=1e-9)


def test_increment_basis_gives_the_time_derivatives_from_local_increments():
    rng = np.random.default_rng(4)
    increments = rng.uniform(0.3, 0.7, 9)
    coefficients = bspline.segment_coefficients(bspline.time_control_points(increments))  # (7, 4)
    for segment in range(7):
        np.testing.assert_allclose(bspline.INCREMENT_BASIS @ increments[segment:segment + 3], coefficients[segment, :3])
