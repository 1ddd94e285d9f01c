"""bspline-nlp under torque limits: the CasADi torque rows are the robot's inverse dynamics, the
solution holds the torques on the judge's samples, and the free path beats the straight line."""

from __future__ import annotations

import casadi
import numpy as np
import pytest

from bench import judge, lower_bound
from methods import PlanStatus, Problem
from methods.bspline_nlp import BsplineNlpPlanner
from methods.nlp_formulation import SplineVariables, NlpShape
from methods.nlp_torque import torque_limits, torque_samples

#: a small configuration of the dynamics task's NLPs (fewer samples: the builds stay short)
SMALL = {"segments": 7, "samples": 8, "torque_samples": 4}


def test_the_torque_rows_are_the_robots_torques_over_the_limits(dynamics_problem):
    shape = NlpShape(dynamics_problem.dof, 5, 8, True)
    variables = SplineVariables.of(shape)
    block = torque_limits(dynamics_problem.inverse_dynamics(), 4)(variables)
    rng = np.random.default_rng(2)
    increments, ratios = rng.uniform(0.2, 0.3, shape.increments), rng.uniform(0.0, 1.0, (shape.free, shape.dof))
    data = np.concatenate([dynamics_problem.q_start, dynamics_problem.q_goal, dynamics_problem.velocity,
                           dynamics_problem.acceleration, dynamics_problem.jerk])
    rows = casadi.Function("rows", [variables.increments, variables.ratios, variables.data, block.parameters],
                           [block.rows, block.static_rows])
    values, static = (np.asarray(x).ravel() for x in rows(increments, ratios, data, dynamics_problem.torque))
    # the same states from the NumPy spline
    from methods import bspline

    T = bspline.time_control_points(increments)
    Q = bspline.clamped_control_points(dynamics_problem.q_start, dynamics_problem.q_goal,
                                       dynamics_problem.q_start + ratios * dynamics_problem.displacement)
    coefficients = bspline.segment_coefficients(T)
    times = [np.array([u ** 3, u ** 2, u, 1.0]) @ coefficients[i] - bspline.knot_times(T)[0]
             for i, sampled in enumerate(torque_samples(5, 4)) for u in sampled]
    q, qd, qdd, _ = bspline.ParametricBSplineTrajectory(T, Q).evaluate(np.array(times))
    tau = dynamics_problem.robot.tau(q, qd, qdd, dynamics_problem.payload)
    gravity = dynamics_problem.robot.tau(q, 0 * q, 0 * q, dynamics_problem.payload)
    np.testing.assert_allclose(values, (tau / dynamics_problem.torque).ravel(), atol=1e-9)
    np.testing.assert_allclose(static, (gravity / dynamics_problem.torque).ravel(), atol=1e-9)


@pytest.fixture(scope="module")
def plans(dynamics_problem):
    return {per_joint: BsplineNlpPlanner(per_joint=per_joint, **SMALL).plan(dynamics_problem)
            for per_joint in (False, True)}


def test_the_free_path_beats_the_straight_line_on_the_dynamics_task(dynamics_problem, plans):
    verdicts = {}
    for per_joint, plan in plans.items():
        assert plan.status is PlanStatus.OK, plan.message
        assert plan.stats["solver"] == "ipopt"  # auto: IPOPT alone under torque limits
        verdicts[per_joint] = judge(dynamics_problem, plan.trajectory)
        assert verdicts[per_joint].feasible, verdicts[per_joint].reasons
        assert verdicts[per_joint].duration_s >= lower_bound(dynamics_problem)
    assert verdicts[True].duration_s < verdicts[False].duration_s
    # the straight line is torque-bound on joint 4; the free path finds room
    assert verdicts[False].max_ratio["torque"] == pytest.approx(1.0, abs=2e-3)


def test_the_torques_are_rechecked_densely(plans):
    check = plans[True].stats["torque_check"]
    assert check["samples"] == 256 and check["ratio"] <= 1.0 + 1e-3 and check["time_rescale"] >= 1.0


def test_gravity_over_a_limit_at_rest_is_a_failed_plan_in_words(robot, dynamics_problem):
    weak = Problem(robot, dynamics_problem.q_start, dynamics_problem.q_goal, torque=[133.0, 1.0, 133.0, 13.5, 13.5, 13.5])
    plan = BsplineNlpPlanner(**SMALL).plan(weak)
    assert plan.status is PlanStatus.FAILED and "gravity alone exceeds the torque limit of joint 2 at the start" in plan.message
