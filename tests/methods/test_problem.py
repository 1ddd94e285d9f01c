"""Problem validation: each bad input raises a ValueError naming the field."""

from __future__ import annotations

import numpy as np
import pytest

from methods import Problem


def test_limits_default_to_the_robot_and_are_read_only(robot, paper_problem):
    assert paper_problem.dof == 6
    for name in ("velocity", "acceleration", "jerk"):
        np.testing.assert_array_equal(getattr(paper_problem, name), getattr(robot.limits, name))
    np.testing.assert_allclose(paper_problem.displacement, paper_problem.q_goal - paper_problem.q_start)
    with pytest.raises(ValueError):
        paper_problem.q_start[0] = 1.0


def test_given_limits_are_used(robot, paper_problem):
    problem = Problem(robot, paper_problem.q_start, paper_problem.q_goal, jerk=[1.0] * 6)
    np.testing.assert_array_equal(problem.jerk, np.ones(6))
    np.testing.assert_array_equal(problem.velocity, robot.limits.velocity)


GOOD = {"q_start": [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472], "q_goal": [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]}


def _with(field, value, index=None):
    arguments = dict(GOOD)
    if index is None:
        arguments[field] = value
    else:
        vector = list(arguments.get(field, [1.0] * 6))
        vector[index] = value
        arguments[field] = vector
    return arguments


@pytest.mark.parametrize("field, arguments, words", [
    ("q_start", _with("q_start", [0.0] * 5), "length 6"),
    ("q_goal", _with("q_goal", [0.0] * 7), "length 6"),
    ("q_goal", _with("q_goal", [[0.0] * 6]), "length 6"),
    ("q_start", _with("q_start", "home"), "expected 6 numbers"),
    ("q_start", _with("q_start", np.nan, index=2), "finite"),
    ("q_goal", _with("q_goal", np.inf, index=0), "finite"),
    ("velocity", _with("velocity", 0.0, index=3), "positive"),
    ("acceleration", _with("acceleration", -1.0, index=0), "positive"),
    ("jerk", _with("jerk", np.nan, index=5), "finite"),
    ("jerk", _with("jerk", [1.0] * 3), "length 6"),
    ("q_start", _with("q_start", 3.1, index=1), "joint 2 = 3.1 rad is outside the joint range"),
    ("q_goal", _with("q_goal", -3.1, index=5), "joint 6 = -3.1 rad is outside the joint range"),
    ("torque", _with("torque", 0.0, index=3), "positive"),
    ("torque", _with("torque", [1.0] * 7), "length 6"),
    ("payload", _with("payload", {"mass": 5.0, "com": [0.0, 0.0]}), "com"),
    ("payload", _with("payload", {"com": [0.0, 0.0, 0.1]}), "missing mass"),
    ("payload", _with("payload", {"mass": 5.0, "spin": 1.0}), "unknown key 'spin'"),
    ("payload", _with("payload", 5.0), "expected {mass"),
])
def test_bad_input_names_the_field(robot, field, arguments, words):
    with pytest.raises(ValueError, match=f"^{field}: ") as error:
        Problem(robot, **arguments)
    assert words in str(error.value)


def test_the_ends_of_the_joint_range_are_allowed(robot):
    upper = robot.limits.position_upper
    problem = Problem(robot, upper, robot.limits.position_lower)
    np.testing.assert_array_equal(problem.q_start, upper)


def test_torque_limits_and_payload_are_optional(robot, paper_problem):
    assert paper_problem.torque is None and paper_problem.payload is None
    problem = Problem(robot, GOOD["q_start"], GOOD["q_goal"], torque=robot.limits.torque,
                      payload={"mass": 5.0, "com": [0.0, 0.0, 0.1]})
    np.testing.assert_array_equal(problem.torque, [133.0, 133.0, 133.0, 13.5, 13.5, 13.5])
    assert problem.payload.mass == 5.0 and not problem.payload.inertia.any()
    q = np.array([GOOD["q_goal"]])
    np.testing.assert_allclose(problem.inverse_dynamics()(q, None, None),
                               robot.tau(q, 0 * q, 0 * q, problem.payload), atol=1e-12)
