"""Property tests of the closed-form inverse kinematics: FK(IK(FK(q))) = FK(q), q among IK(FK(q)).

Random joint angles anywhere in [-3 pi, 3 pi] whose representative in [-pi, pi) lies in the
joint range, away from the three singularities of the UR-like arm (where branches merge and the
solution is ill-conditioned or not unique).
"""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

#: derandomized (the same examples on every run), no deadline, a few seconds
PROPERTY_SETTINGS = settings(derandomize=True, max_examples=50, deadline=None, database=None)

#: how far from a singularity: |sin q5| (wrist), |sin q3| (elbow stretched or folded), and the
#: wrist centre's distance (m) from the plane of the base and shoulder axes (shoulder)
SINGULARITY_MARGIN = 0.05

ANGLES = arrays(float, 6, elements=st.floats(-3 * np.pi, 3 * np.pi))


def wrapped(q) -> np.ndarray:
    """``q`` (rad) wrapped into [-pi, pi)."""
    return np.mod(np.asarray(q) + np.pi, 2 * np.pi) - np.pi


def shoulder_clearance(robot, q) -> float:
    """Distance (m) of the wrist centre (frame-5 origin) from the plane of the base axis and the
    shoulder axis: sqrt(r^2 - lateral^2), r its distance from the base axis, lateral = d2 + d3 + d4."""
    centre = robot.dh.frames(np.asarray(q)[None])[0, 4, :3, 3]
    lateral = robot.dh.d[1] + robot.dh.d[2] + robot.dh.d[3]
    return float(np.sqrt(max(centre[0] ** 2 + centre[1] ** 2 - lateral**2, 0.0)))


def assume_regular_and_in_range(robot, q):
    limits = robot.limits
    assume(np.all((wrapped(q) >= limits.position_lower) & (wrapped(q) <= limits.position_upper)))
    assume(abs(np.sin(q[4])) > SINGULARITY_MARGIN)
    assume(abs(np.sin(q[2])) > SINGULARITY_MARGIN)
    assume(shoulder_clearance(robot, q) > SINGULARITY_MARGIN)


@PROPERTY_SETTINGS
@given(ANGLES)
def test_every_ik_solution_reproduces_the_pose(robot, q):
    assume_regular_and_in_range(robot, q)
    pose = robot.fk(q)
    solutions = robot.ik(pose)
    assert len(solutions) >= 1
    assert np.all((solutions >= robot.limits.position_lower) & (solutions <= robot.limits.position_upper))
    np.testing.assert_allclose(robot.fk(solutions), np.broadcast_to(pose, (len(solutions), 4, 4)), rtol=0, atol=1e-9)


@PROPERTY_SETTINGS
@given(ANGLES)
def test_q_is_among_the_ik_solutions_up_to_whole_turns(robot, q):
    assume_regular_and_in_range(robot, q)
    solutions = robot.ik(robot.fk(q))
    distance = np.max(np.abs(wrapped(solutions - q)), axis=1)  # (n,) rad, modulo 2 pi
    assert len(solutions) >= 1 and np.min(distance) < 1e-9, (solutions, distance)
