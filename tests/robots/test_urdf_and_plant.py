"""The generated URDF and the Drake plant built from it, against the numpy model."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from robots.transforms import from_xyz_rpy, rot_z, rpy_of

pytest.importorskip("pydrake")


@pytest.fixture(scope="module")
def plant(robot):
    return robot.plant()


def test_urdf_lists_links_joints_and_limits(robot):
    root = ET.fromstring(robot.urdf())
    assert [link.get("name") for link in root.iter("link")] == [
        "base_link", "link1", "link2", "link3", "link4", "link5", "link6", "flange",
    ]
    joints = [joint for joint in root.iter("joint") if joint.get("type") == "revolute"]
    assert [joint.get("name") for joint in joints] == [f"joint{j}" for j in range(1, 7)]
    limits = robot.limits
    for j, joint in enumerate(joints):
        limit = joint.find("limit")
        assert float(limit.get("lower")) == limits.position_lower[j]
        assert float(limit.get("upper")) == limits.position_upper[j]
        assert float(limit.get("velocity")) == limits.velocity[j]
        assert float(limit.get("effort")) == limits.torque[j]
    assert root.find("joint[@name='flange_joint']").get("type") == "fixed"


def test_urdf_joint_origins_rebuild_the_dh_chain(robot, random_configurations):
    """Chaining the URDF origins (and Rot(z, q)) by hand gives the DH frames."""
    root = ET.fromstring(robot.urdf())
    origins = [joint.find("origin") for joint in root.iter("joint") if joint.get("type") == "revolute"]
    q = random_configurations(1, seed=0)[0]
    T = np.eye(4)
    for origin, angle in zip(origins, q):
        xyz = [float(x) for x in origin.get("xyz").split()]
        rpy = [float(x) for x in origin.get("rpy").split()]
        T = T @ from_xyz_rpy(xyz, rpy) @ rot_z(angle)
    np.testing.assert_allclose(T, robot.fk(q), atol=1e-12)


@pytest.mark.parametrize(
    "rpy", [(0.3, -0.7, 2.9), (0.0, np.pi / 2, 0.4), (1.0, -np.pi / 2, -2.0), (np.pi, 0.0, np.pi)]
)
def test_rpy_round_trip(rpy):
    T = from_xyz_rpy((0, 0, 0), rpy)
    np.testing.assert_allclose(from_xyz_rpy((0, 0, 0), rpy_of(T)), T, atol=1e-15)


def test_drake_flange_pose_matches_fk(robot, plant, random_configurations):
    context = plant.CreateDefaultContext()
    flange = plant.GetFrameByName(robot.flange_frame_name)
    worst = 0.0
    for q in random_configurations(50, seed=1):
        plant.SetPositions(context, q)
        X = plant.CalcRelativeTransform(context, plant.world_frame(), flange).GetAsMatrix4()
        worst = max(worst, np.max(np.abs(X - robot.fk(q))))
    assert worst < 1e-9


def test_drake_joint_order_is_the_dh_order(robot, plant):
    assert plant.num_positions() == robot.dof
    for j in range(robot.dof):
        joint = plant.GetJointByName(f"joint{j + 1}")
        assert joint.position_start() == j
        assert joint.velocity_start() == j


def test_drake_limits_are_the_models(robot, plant):
    limits = robot.limits
    np.testing.assert_array_equal(plant.GetPositionLowerLimits(), limits.position_lower)
    np.testing.assert_array_equal(plant.GetPositionUpperLimits(), limits.position_upper)
    np.testing.assert_array_equal(plant.GetVelocityUpperLimits(), limits.velocity)
    np.testing.assert_array_equal(plant.GetEffortUpperLimits(), limits.torque)
    actuated = [plant.get_joint_actuator(index).joint().name() for index in plant.GetJointActuatorIndices()]
    assert actuated == [f"joint{j}" for j in range(1, 7)]


def test_drake_bodies_carry_the_models_inertials(robot, plant):
    for j, inertial in enumerate(robot.chain.inertials):
        body = plant.GetBodyByName("base_link" if j == 0 else f"link{j}")
        spatial = body.default_spatial_inertia()
        assert spatial.get_mass() == pytest.approx(inertial.mass, abs=1e-15)
        np.testing.assert_allclose(spatial.get_com(), inertial.com, atol=1e-15)
        about_com = spatial.Shift(spatial.get_com()).CalcRotationalInertia().CopyToFullMatrix3()
        np.testing.assert_allclose(about_com, inertial.inertia, atol=1e-15)


def test_drake_dynamics_agree_with_the_numpy_model(
    robot, plant, composite_inertial, random_configurations
):
    """Centre of mass, and the mass-matrix entries of joints 1 and 6, from the numpy frames."""
    context = plant.CreateDefaultContext()
    for q in random_configurations(10, seed=2):
        plant.SetPositions(context, q)
        frames = np.concatenate([np.eye(4)[None], robot.chain.frames(q[None])[0]])
        _, com, _ = composite_inertial(robot.chain.inertials, frames)
        np.testing.assert_allclose(plant.CalcCenterOfMassPositionInWorld(context), com, atol=1e-12)
        mass_matrix = plant.CalcMassMatrix(context)
        # joint 1 turns the arm about the base z axis through the origin
        _, _, arm_inertia = composite_inertial(robot.chain.inertials[1:], frames[1:])
        assert mass_matrix[0, 0] == pytest.approx(arm_inertia[2, 2], abs=1e-12)
        # joint 6 turns link 6 about its own z axis
        _, _, link6 = composite_inertial(robot.chain.inertials[-1:], np.eye(4)[None])
        assert mass_matrix[5, 5] == pytest.approx(link6[2, 2], abs=1e-15)


def test_every_plant_is_a_new_object(robot, plant):
    assert robot.plant() is not plant
