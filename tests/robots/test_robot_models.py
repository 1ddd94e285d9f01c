"""Every bundled robot the same way: NumPy FK against Drake's plant of the same URDF, limits,
mass properties, Jacobian, inverse kinematics."""

from __future__ import annotations

import numpy as np
import pytest

import robots

pytest.importorskip("pydrake")

ROBOTS = ("aubo_i5", "panda", "ur5")


@pytest.fixture(scope="module", params=ROBOTS)
def model(request):
    robot = robots.load(request.param)
    return robot, robot.plant()


def _configurations(robot, n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(robot.limits.position_lower, robot.limits.position_upper,
                                               size=(n, robot.dof))


def test_fk_agrees_with_drake(model):
    robot, plant = model
    context = plant.CreateDefaultContext()
    flange = plant.GetFrameByName(robot.flange_frame_name)
    q = _configurations(robot, 50, seed=1)
    fk = robot.fk(q)
    worst = 0.0
    for qi, X in zip(q, fk):
        plant.SetPositions(context, qi)
        worst = max(worst, np.max(np.abs(plant.CalcRelativeTransform(context, plant.world_frame(), flange)
                                         .GetAsMatrix4() - X)))
    assert worst < 1e-9


def test_single_configuration_fk_is_the_batch_row(model):
    robot, _ = model
    q = _configurations(robot, 3, seed=2)
    np.testing.assert_array_equal(robot.fk(q[1]), robot.fk(q)[1])


def test_drake_positions_and_limits_are_the_chains(model):
    robot, plant = model
    assert plant.num_positions() == robot.dof
    for j, joint in enumerate(robot.chain.joints):
        assert plant.GetJointByName(joint.name).position_start() == j
    limits = robot.limits
    np.testing.assert_array_equal(plant.GetPositionLowerLimits(), limits.position_lower)
    np.testing.assert_array_equal(plant.GetPositionUpperLimits(), limits.position_upper)
    np.testing.assert_array_equal(plant.GetVelocityUpperLimits(), limits.velocity)
    np.testing.assert_array_equal(plant.GetEffortUpperLimits(), limits.torque)


def test_drake_centre_of_mass_is_the_chains(model, composite_inertial):
    """The bodies the model combines (the Panda's hand on link 7) are where Drake has them."""
    robot, plant = model
    context = plant.CreateDefaultContext()
    for q in _configurations(robot, 5, seed=3):
        plant.SetPositions(context, q)
        frames = np.concatenate([np.eye(4)[None], robot.chain.frames(q[None])[0]])
        mass, com, _ = composite_inertial(robot.chain.inertials, frames)
        assert plant.CalcTotalMass(context) == pytest.approx(mass, rel=1e-12)
        np.testing.assert_allclose(plant.CalcCenterOfMassPositionInWorld(context), com, atol=1e-12)


def test_jacobian_matches_finite_differences(model):
    robot, _ = model
    q = _configurations(robot, 1, seed=4)[0]
    J = robot.chain.jacobian(q[None])[0]
    h = 1e-6
    for j in range(robot.dof):
        step = np.zeros(robot.dof)
        step[j] = h
        plus, minus = robot.fk(q + step), robot.fk(q - step)
        np.testing.assert_allclose((plus[:3, 3] - minus[:3, 3]) / (2 * h), J[:3, j], atol=1e-8)
        dR = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ robot.fk(q)[:3, :3].T
        np.testing.assert_allclose([dR[2, 1], dR[0, 2], dR[1, 0]], J[3:, j], atol=1e-8)


def test_ik_round_trip_and_nearest(model):
    robot, _ = model
    for q in _configurations(robot, 3, seed=5):
        T = robot.fk(q)
        np.testing.assert_allclose(robot.ik_nearest(T, q), q, atol=1e-9)
        solutions = robot.ik(T)
        assert len(solutions) >= 1
        assert np.max(np.abs(robot.fk(solutions) - T)) < 1e-9


def test_unreachable_pose_is_said(model):
    robot, _ = model
    T = np.eye(4)
    T[:3, 3] = (3.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="no inverse-kinematics solution: (unreachable|out of reach)"):
        robot.ik_nearest(T, _configurations(robot, 1, seed=6)[0])


def test_panda_limits_and_hand():
    panda = robots.load("panda")
    assert panda.dof == 7
    np.testing.assert_array_equal(panda.limits.velocity, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_array_equal(panda.limits.acceleration, [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
    np.testing.assert_array_equal(panda.limits.jerk, [7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])
    np.testing.assert_array_equal(panda.limits.torque, [87.0] * 4 + [12.0] * 3)
    assert panda.chain.flange_link == "panda_link8"
    assert panda.chain.welded == ("panda_finger_joint1", "panda_finger_joint2")
    # link 7 (0.735522 kg) carries the hand (0.73 kg) and both fingers (0.015 kg each)
    assert panda.chain.joints[-1].inertial.mass == pytest.approx(0.735522 + 0.73 + 0.03, abs=1e-12)
    np.testing.assert_allclose(panda.chain.flange[:3, 3], [0.0, 0.0, 0.107])
    assert panda.assumed == ()


def test_ur5_limits_are_marked_assumed_where_they_are():
    ur5 = robots.load("ur5")
    assert ur5.dof == 6 and ur5.chain.flange_link == "tool0"
    assert ur5.assumed == ("acceleration", "jerk")
    np.testing.assert_array_equal(ur5.limits.velocity, [3.15] * 3 + [3.2] * 3)
    np.testing.assert_array_equal(ur5.limits.torque, [150.0] * 3 + [28.0] * 3)
    assert "assumed" in ur5.sources["acceleration"] and "assumed" in ur5.sources["jerk"]


def test_every_bundled_robot_says_where_each_limit_comes_from():
    for name in ROBOTS:
        assert set(robots.load(name).sources) == {"position", "velocity", "acceleration", "jerk", "torque"}


def test_unknown_robot_lists_the_known_ones():
    with pytest.raises(ValueError, match="known robots: aubo_i5, panda, ur5"):
        robots.load("kuka")
