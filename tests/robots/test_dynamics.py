"""Inverse dynamics of every bundled robot, NumPy and CasADi, against Drake's MultibodyPlant."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from robots.dynamics import GRAVITY, InverseDynamics, payload_inertial

pytest.importorskip("pydrake")

ROBOTS = ("aubo_i5", "panda", "ur5")
#: the dynamics suite's payload: 5 kg, 0.1 m along the flange's z axis
PAYLOAD = payload_inertial(5.0, [0.0, 0.0, 0.1], [0.01, 0.01, 0.01, 0.0, 0.0, 0.0])
#: an asymmetric payload: off-axis centre of mass, products of inertia
LOPSIDED = payload_inertial(2.5, [0.03, -0.02, 0.07], [0.02, 0.015, 0.01, 0.002, -0.001, 0.0015])


def _states(robot, n: int, seed: int):
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.limits.position_lower, robot.limits.position_upper, size=(n, robot.dof))
    return q, rng.normal(scale=2.0, size=(n, robot.dof)), rng.normal(scale=5.0, size=(n, robot.dof))


def _drake_torques(robot, payload, q, qd, qdd) -> np.ndarray:
    """tau by Drake: CalcInverseDynamics with the force elements' (gravity's) contribution, which
    CalcInverseDynamics alone leaves out."""
    from pydrake.multibody.tree import MultibodyForces

    plant = robot.plant(payload)
    context = plant.CreateDefaultContext()
    out = np.empty_like(q)
    for i in range(len(q)):
        plant.SetPositions(context, q[i])
        plant.SetVelocities(context, qd[i])
        forces = MultibodyForces(plant)
        plant.CalcForceElementsContribution(context, forces)
        out[i] = plant.CalcInverseDynamics(context, qdd[i], forces)
    return out


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("payload", [None, PAYLOAD, LOPSIDED], ids=["bare", "payload", "lopsided"])
def test_rnea_agrees_with_drake(name, payload):
    robot = robots.load(name)
    q, qd, qdd = _states(robot, 30, seed=3)
    expected = _drake_torques(robot, payload, q, qd, qdd)
    assert np.max(np.abs(expected)) > 10.0  # a real load, not a vacuous comparison
    np.testing.assert_allclose(robot.tau(q, qd, qdd, payload), expected, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ROBOTS)
def test_casadi_rnea_agrees_with_drake_and_numpy(name):
    """The NLP's torque rows are this CasADi form: checked against Drake directly."""
    robot = robots.load(name)
    dynamics = InverseDynamics(robot.chain, LOPSIDED)
    function = dynamics.casadi_function()
    q, qd, qdd = _states(robot, 10, seed=4)
    symbolic = np.array([np.asarray(function(*state)).ravel() for state in zip(q, qd, qdd)])
    np.testing.assert_allclose(symbolic, _drake_torques(robot, LOPSIDED, q, qd, qdd), rtol=0, atol=1e-9)
    np.testing.assert_allclose(symbolic, dynamics(q, qd, qdd), rtol=0, atol=1e-9)
    np.testing.assert_allclose(dynamics.at(q[0], qd[0], qdd[0]), symbolic[0], rtol=0, atol=1e-9)


def test_the_parts_add_up_and_a_payload_adds_its_weight():
    """tau = gravity part (qd = qdd = 0) + inertial part (no gravity); the payload's static
    torque on joint 2 of the AUBO, arm stretched out sideways, is its weight times its lever."""
    robot = robots.load("aubo_i5")
    dynamics = InverseDynamics(robot.chain, PAYLOAD)
    q, qd, qdd = _states(robot, 20, seed=5)
    np.testing.assert_allclose(dynamics(q, qd, qdd), dynamics(q, None, None) + dynamics(q, qd, qdd, gravity=False),
                               atol=1e-12)
    stretched = np.array([[0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0]])
    added = robot.tau(stretched, 0 * stretched, 0 * stretched, PAYLOAD) - robot.tau(stretched, 0 * stretched,
                                                                                      0 * stretched)
    flange = robot.fk(stretched[0])
    centre = flange[:3, 3] + flange[:3, :3] @ PAYLOAD.com
    axis_2 = robot.chain.frames(stretched)[0, 1]
    weight_moment = np.cross(centre - axis_2[:3, 3], [0.0, 0.0, -PAYLOAD.mass * GRAVITY]) @ axis_2[:3, 2]
    assert abs(weight_moment) > 0.5 * PAYLOAD.mass * GRAVITY * 0.5  # a lever of more than half a metre
    assert added[0, 1] == pytest.approx(-weight_moment, abs=1e-9)  # the motor holds the weight


@pytest.mark.parametrize("arguments, words", [
    ((-1.0, [0, 0, 0], [0] * 6), "mass"),
    ((np.nan, [0, 0, 0], [0] * 6), "mass"),
    ((1.0, [0, 0], [0] * 6), "com"),
    ((1.0, [0, 0, np.inf], [0] * 6), "com"),
    ((1.0, [0, 0, 0], [0] * 5), "inertia"),
    ((1.0, [0, 0, 0], [-0.1, 0.1, 0.1, 0, 0, 0]), "rigid body"),
    ((1.0, [0, 0, 0], [1.0, 0.1, 0.1, 0, 0, 0]), "rigid body"),
    (("heavy", [0, 0, 0], [0] * 6), "payload"),
])
def test_bad_payloads_are_refused_with_the_field(arguments, words):
    with pytest.raises(ValueError, match=words):
        payload_inertial(*arguments)
