"""The closed-form torque time factor: tau(c) = g + h / c^2 meets the limits at c and not below."""

from __future__ import annotations

import numpy as np
import pytest

from methods import bspline
from methods.torque_scaling import PopulationTorque, rest_violation, torque_time_scale


def test_the_factor_is_the_smallest_that_fits_every_sample():
    rng = np.random.default_rng(0)
    limit = np.array([10.0, 5.0, 2.0])
    gravity = rng.uniform(-0.9, 0.9, size=(4, 50, 3)) * limit  # gravity alone inside the limits
    inertial = rng.normal(scale=3.0, size=(4, 50, 3)) * limit
    c = torque_time_scale(gravity, inertial, limit)
    for k in range(4):
        fits = np.abs(gravity[k] + inertial[k] / c[k] ** 2) <= limit * (1 + 1e-12)
        assert fits.all()
        slightly_faster = np.abs(gravity[k] + inertial[k] / (c[k] * (1 - 1e-6)) ** 2) <= limit
        assert not slightly_faster.all()


def test_no_factor_where_gravity_alone_is_too_much_and_none_needed_at_rest():
    limit = np.array([1.0])
    assert torque_time_scale(np.array([[[1.5]]]), np.array([[[0.1]]]), limit)[()] == np.inf
    assert torque_time_scale(np.array([[[0.5]]]), np.array([[[0.0]]]), limit)[()] == 0.0
    # gravity at the limit and the inertial torque pushing further: no slow-down helps
    assert torque_time_scale(np.array([[[1.0]]]), np.array([[[0.2]]]), limit)[()] == np.inf


def test_population_torques_are_the_robots_on_the_spline(dynamics_problem):
    """PopulationTorque reads q, qd, qdd of the spline as the trajectory does, and its factor puts
    the largest torque ratio on 1."""
    rng = np.random.default_rng(1)
    T = bspline.time_control_points(np.full(9, 0.25) * rng.uniform(0.9, 1.1, 9))[None]
    R = bspline.clamped_control_points(np.zeros(1), np.ones(1), bspline.uniform_ratios(4)[:, None])[None]
    torque = PopulationTorque(dynamics_problem, margin=0.0)
    factor = torque.factors(T, R, 16)[0]
    assert factor > 1.0  # this quick motion needs slowing
    assert torque.ratio(T * factor, R, 16)[0] == pytest.approx(1.0, abs=1e-9)
    trajectory = bspline.ParametricBSplineTrajectory(T[0], dynamics_problem.q_start + R[0] * dynamics_problem.displacement)
    t = np.linspace(0.0, trajectory.duration, 400)
    q, qd, qdd, _ = trajectory.evaluate(t)
    dense = np.max(np.abs(dynamics_problem.robot.tau(q, qd, qdd, dynamics_problem.payload)) / dynamics_problem.torque)
    assert torque.ratio(T, R, 64)[0] == pytest.approx(dense, rel=2e-3)


def test_rest_violation_names_the_end_and_joint(robot, dynamics_problem):
    from methods import Problem

    assert rest_violation(dynamics_problem) == ""
    weak = Problem(robot, dynamics_problem.q_start, dynamics_problem.q_goal, torque=[133.0, 1.0, 133.0, 13.5, 13.5, 13.5])
    assert rest_violation(weak).startswith("gravity alone exceeds the torque limit of joint 2 at the start")
