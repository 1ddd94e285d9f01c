"""The planning problem: rest-to-rest motion of one robot between two joint configurations."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots import Inertial, Robot
from robots.clearance import Clearance
from robots.dynamics import InverseDynamics, payload_inertial

#: the keys of a payload given as a mapping, and their defaults (a point mass at the flange)
PAYLOAD_KEYS = {"mass": None, "com": (0.0, 0.0, 0.0), "inertia": (0.0,) * 6}


def _vector(name: str, value, dof: int) -> np.ndarray:
    """``value`` as a finite float vector of length ``dof``; ValueError naming ``name`` if not."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {dof} numbers, got {value!r}") from None
    if array.shape != (dof,):
        raise ValueError(f"{name}: expected a vector of length {dof}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: every entry must be finite, got {array.tolist()}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, init=False)
class Problem:
    """Rest-to-rest, time-optimal motion from ``q_start`` to ``q_goal``.

    Parameters
    ----------
    robot : Robot
    q_start, q_goal : (dof,) rad, inside the robot's joint range
    velocity, acceleration, jerk : (dof,) rad/s, rad/s^2, rad/s^3, positive; default the robot's
    torque : (dof,) N m, positive, or None (the default): no torque limit, a kinematic problem
    payload : None, a mapping ``{"mass": kg, "com": (3,) m, "inertia": (Ixx, Iyy, Izz, Ixy, Ixz,
        Iyz) kg m^2}`` (centre of mass in the flange frame, inertia about it in flange axes; com
        and inertia default to zero: a point mass at the flange), or an :class:`robots.Inertial`
        in the flange frame. It is welded to the flange and counts wherever torques do.
    obstacles : iterable of ``robots.geometry.Box`` / ``Sphere`` in the robot's base frame
        (default none); the robot must then have a collision model

    Attributes
    ----------
    torque : (dof,) N m or None
    payload : robots.Inertial in the flange frame, or None

    Raises
    ------
    ValueError
        naming the field, for a wrong length, a non-finite entry, a limit <= 0, a start or
        goal outside the joint range, a payload no rigid body has, obstacles for a robot without
        a collision model, or a start or goal in collision.
    """

    robot: Robot
    q_start: np.ndarray
    q_goal: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    torque: np.ndarray | None
    payload: Inertial | None
    obstacles: tuple

    def __init__(self, robot: Robot, q_start, q_goal, velocity=None, acceleration=None, jerk=None,
                 torque=None, payload=None, obstacles=()):
        dof = robot.dof
        limits = robot.limits
        fields = {
            "q_start": _vector("q_start", q_start, dof),
            "q_goal": _vector("q_goal", q_goal, dof),
        }
        for name, given in (("velocity", velocity), ("acceleration", acceleration), ("jerk", jerk)):
            value = _vector(name, getattr(limits, name) if given is None else given, dof)
            if np.any(value <= 0):
                raise ValueError(f"{name}: every limit must be positive, got {value.tolist()}")
            fields[name] = value
        fields["torque"] = None if torque is None else _vector("torque", torque, dof)
        if fields["torque"] is not None and np.any(fields["torque"] <= 0):
            raise ValueError(f"torque: every limit must be positive, got {fields['torque'].tolist()}")
        fields["payload"] = _payload(payload)
        for name in ("q_start", "q_goal"):
            q = fields[name]
            outside = np.flatnonzero((q < limits.position_lower) | (q > limits.position_upper))
            if outside.size:
                j = int(outside[0])
                raise ValueError(
                    f"{name}: joint {j + 1} = {q[j]:.6g} rad is outside the joint range "
                    f"[{limits.position_lower[j]:.6g}, {limits.position_upper[j]:.6g}] rad"
                )
        object.__setattr__(self, "robot", robot)
        for name, value in fields.items():
            object.__setattr__(self, name, value)
        object.__setattr__(self, "obstacles", tuple(obstacles))
        object.__setattr__(self, "_clearance", None)
        if self.obstacles:
            self._check_ends_free()

    @property
    def clearance(self) -> Clearance | None:
        """The robot's collision model among the obstacles (None without obstacles)."""
        if self.obstacles and self._clearance is None:
            if self.robot.collision is None:
                raise ValueError(f"obstacles: robot {self.robot.name!r} has no collision model (capsules and "
                                 "spheres), so it cannot plan around obstacles; a robot file names one with "
                                 "collision_urdf = \"...\" (the Panda has one)")
            object.__setattr__(self, "_clearance", Clearance(self.robot, self.obstacles))
        return self._clearance

    def _check_ends_free(self) -> None:
        for name in ("q_start", "q_goal"):
            distance, nearest = self.clearance.distances(getattr(self, name)[None])
            capsule = int(distance[0].argmin())
            if distance[0, capsule] < 0:
                obstacle = self.clearance.obstacles.name(nearest[0, capsule])
                raise ValueError(f"{name}: in collision: {self.robot.collision.names[capsule]} penetrates obstacle "
                                 f"{obstacle!r} by {-1000 * distance[0, capsule]:.3g} mm")

    @property
    def dof(self) -> int:
        return self.robot.dof

    @property
    def displacement(self) -> np.ndarray:
        """``q_goal - q_start``, (dof,) rad."""
        return self.q_goal - self.q_start

    def inverse_dynamics(self) -> InverseDynamics:
        """The robot's inverse dynamics with this problem's payload (``(q, qd, qdd) -> tau``)."""
        return InverseDynamics(self.robot.chain, self.payload)

    @property
    def is_stationary(self) -> bool:
        """True when the goal is the start: the time-optimal motion is no motion at all."""
        return bool(np.array_equal(self.q_start, self.q_goal))


def _payload(payload) -> Inertial | None:
    """``payload`` (None, a mapping of :data:`PAYLOAD_KEYS` or an Inertial) as an Inertial or None."""
    if payload is None or isinstance(payload, Inertial):
        return payload
    if not hasattr(payload, "keys"):
        raise ValueError(f"payload: expected {{mass = kg, com = [x, y, z], inertia = [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]}}, "
                         f"got {payload!r}")
    unknown = sorted(set(payload) - set(PAYLOAD_KEYS))
    if unknown:
        raise ValueError(f"payload: unknown key {unknown[0]!r}; a payload has: {', '.join(PAYLOAD_KEYS)}")
    if "mass" not in payload:
        raise ValueError("payload: missing mass (kg)")
    return payload_inertial(**{key: payload.get(key, default) for key, default in PAYLOAD_KEYS.items()})
