"""AUBO's own description (link frames, controller convention, d1 = 0.122 m) against the DH model."""

from __future__ import annotations

import numpy as np

from robots import aubo_i5
from robots.transforms import rot_x, rot_z


def test_vendor_chain_equals_the_dh_chain_link_by_link(robot, random_configurations):
    """The fixed frame maps are right for every q, not only at q = 0 where they are derived."""
    X = aubo_i5.vendor_to_dh_frames()
    q = random_configurations(30, seed=0)
    vendor = aubo_i5.vendor_frames(robot.to_controller(q))
    np.testing.assert_allclose(vendor @ X, aubo_i5.VENDOR_DH.frames(q), atol=1e-12)


def test_frame_maps_are_the_expected_quarter_turns():
    X = aubo_i5.vendor_to_dh_frames()
    np.testing.assert_allclose(X[:, :3, 3], 0.0, atol=0.0)  # same origins
    np.testing.assert_allclose(X[0], rot_z(np.pi), atol=1e-15)  # shoulder: AUBO's rpy (0, 0, pi)
    np.testing.assert_allclose(X[2], rot_x(np.pi), atol=1e-15)  # forearm: joint 3 turns the other way
    for j in (1, 3, 4, 5):
        np.testing.assert_allclose(X[j], np.eye(4), atol=1e-15)


def test_vendor_flange_equals_dh_flange_with_vendor_d1(robot, random_configurations):
    q = random_configurations(50, seed=1)
    vendor_flange = aubo_i5.vendor_frames(robot.to_controller(q))[:, -1]
    np.testing.assert_allclose(vendor_flange[:, :3, 3], aubo_i5.VENDOR_DH.frames(q)[:, -1, :3, 3], atol=1e-12)


def test_papers_d1_puts_the_flange_half_a_millimetre_lower(robot, random_configurations):
    q = random_configurations(50, seed=2)
    vendor_flange = aubo_i5.vendor_frames(robot.to_controller(q))[:, -1]
    paper_flange = robot.fk(q)
    np.testing.assert_allclose(vendor_flange[:, :3, :3], paper_flange[:, :3, :3], atol=1e-12)
    offset = vendor_flange[:, :3, 3] - paper_flange[:, :3, 3]
    np.testing.assert_allclose(offset, np.broadcast_to([0.0, 0.0, 0.0005], offset.shape), atol=1e-12)


def test_controller_convention_flips_joint_3_only(robot, random_configurations):
    q = random_configurations(5, seed=3)
    q_controller = robot.to_controller(q)
    np.testing.assert_array_equal(q_controller[:, 2], -q[:, 2])
    np.testing.assert_array_equal(np.delete(q_controller, 2, axis=1), np.delete(q, 2, axis=1))
    np.testing.assert_array_equal(robot.from_controller(q_controller), q)
    assert robot.to_controller(q[0]).shape == (6,)


def test_mass_properties_agree_between_the_two_descriptions(
    robot, composite_inertial, random_configurations
):
    """Whole-arm mass, centre of mass and inertia about the base origin, in the base frame."""
    base = np.eye(4)[None]
    for q in random_configurations(10, seed=4):
        vendor = composite_inertial(
            aubo_i5.VENDOR_INERTIALS,
            np.concatenate([base, aubo_i5.vendor_frames(robot.to_controller(q[None]))[0]]),
        )
        model = composite_inertial(
            aubo_i5.dh_inertials(), np.concatenate([base, aubo_i5.VENDOR_DH.frames(q[None])[0]])
        )
        assert model[0] == vendor[0]
        np.testing.assert_allclose(model[1], vendor[1], atol=1e-12)
        np.testing.assert_allclose(model[2], vendor[2], atol=1e-12)


def test_model_carries_every_link_of_the_table(robot):
    masses = [inertial.mass for inertial in robot.chain.inertials]
    assert masses == [1.53902, 4.848581, 10.836261, 2.849168, 1.628022, 1.628022, 0.1978]
