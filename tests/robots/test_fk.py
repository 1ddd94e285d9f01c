"""Forward kinematics against poses derived by hand from the paper's Table 1."""

from __future__ import annotations

import numpy as np
import pytest

import robots

#: q = 0: the arm points straight up; flange x = base x, y = base z, z = -base y.
R_ZERO = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
#: Rotation by +90 deg about the shoulder / elbow axis, which points along -y at q1 = 0.
R_ABOUT_MINUS_Y = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
#: Rotation by +90 deg about z (joint 1; joint 5, whose axis is vertical at q = 0).
R_ABOUT_Z = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])

HAND_POSES = [
    # q (rad), flange position (m), flange rotation
    ((0, 0, 0, 0, 0, 0), (0.0, -0.2155, 1.008), R_ZERO),
    # joint 1 turns the upright arm about z
    ((np.pi / 2, 0, 0, 0, 0, 0), (0.2155, 0.0, 1.008), R_ABOUT_Z @ R_ZERO),
    # shoulder axis through (0, -0.1215, 0.1215): the 0.8865 m above it swing to -x
    ((0, np.pi / 2, 0, 0, 0, 0), (-0.8865, -0.2155, 0.1215), R_ABOUT_MINUS_Y @ R_ZERO),
    # elbow axis 0.408 m above the shoulder: the 0.4785 m above it swing to -x
    ((0, 0, np.pi / 2, 0, 0, 0), (-0.4785, -0.2155, 0.5295), R_ABOUT_MINUS_Y @ R_ZERO),
    # joint 5 axis vertical through (0, -0.1215, 1.008): the 0.094 m flange offset turns to +x
    ((0, 0, 0, 0, np.pi / 2, 0), (0.094, -0.1215, 1.008), R_ABOUT_Z @ R_ZERO),
]


@pytest.mark.parametrize("q, position, rotation", HAND_POSES)
def test_fk_matches_hand_derived_pose(robot, q, position, rotation):
    T = robot.fk(q)
    np.testing.assert_allclose(T[:3, 3], position, atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], rotation, atol=1e-12)
    np.testing.assert_array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


def test_fk_is_vectorised(robot):
    q = np.random.default_rng(0).uniform(-3.0, 3.0, size=(7, robot.dof))
    batch = robot.fk(q)
    assert batch.shape == (7, 4, 4)
    np.testing.assert_allclose(batch, [robot.fk(row) for row in q], atol=0.0)


def test_fk_rotation_is_orthonormal(robot):
    R = robot.fk(np.random.default_rng(1).uniform(-3.0, 3.0, size=(20, robot.dof)))[:, :3, :3]
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)


def test_load_unknown_robot_lists_the_known_ones():
    with pytest.raises(ValueError, match="unknown robot 'nope'.*aubo_i5"):
        robots.load("nope")


def test_limits_are_the_papers_in_rad(robot):
    limits = robot.limits
    np.testing.assert_allclose(np.rad2deg(limits.velocity), [150, 150, 150, 180, 180, 180])
    np.testing.assert_allclose(np.rad2deg(limits.acceleration), [70, 70, 70, 80, 80, 80])
    np.testing.assert_allclose(np.rad2deg(limits.jerk), [100, 100, 100, 120, 120, 120])
    np.testing.assert_allclose(np.rad2deg(limits.position_upper), 175.0)
    np.testing.assert_allclose(limits.position_lower, -limits.position_upper)
