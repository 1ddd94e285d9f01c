"""A serial chain of revolute joints: the per-joint data every robot model exposes the same way.

Joint j (0-based) turns link j+1 relative to link j (link 0 is the base). Its ``origin`` is the
pose of link j+1's frame in link j's frame at q_j = 0 and it turns about ``axis`` (a unit vector
in link j+1's frame), so ``T_j(q) = origin_j Rot(axis_j, q_j)``. ``inertial`` is the rigid body
that joint j moves (link j+1 and everything welded to it) in link j+1's frame. The same layout
serves the AUBO-i5 (DH frames) and any URDF arm (URDF link frames), so forward kinematics,
inverse dynamics and collision code read every robot alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots.inertial import Inertial
from robots.transforms import chain as chain_product


def _frozen(value, shape: tuple) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.shape != shape:
        raise ValueError(f"expected shape {shape}, got {array.shape}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Joint:
    """One revolute joint and the body it moves.

    Attributes
    ----------
    name : the joint's name (as in the URDF and the Drake plant)
    link : the name of the link it moves (its child link)
    origin : (4, 4) pose of that link's frame in the parent link's frame at zero angle (m)
    axis : (3,) unit rotation axis in that link's frame
    inertial : Inertial of that link and everything welded to it, in that link's frame
    """

    name: str
    link: str
    origin: np.ndarray
    axis: np.ndarray
    inertial: Inertial

    def __post_init__(self):
        object.__setattr__(self, "origin", _frozen(self.origin, (4, 4)))
        axis = np.asarray(self.axis, dtype=float)
        norm = np.linalg.norm(axis)
        if axis.shape != (3,) or not np.isfinite(norm) or norm < 1e-9:
            raise ValueError(f"joint {self.name!r}: axis must be a non-zero 3-vector, got {self.axis!r}")
        object.__setattr__(self, "axis", _frozen(axis / norm, (3,)))


@dataclass(frozen=True)
class SerialChain:
    """Base link, revolute joints in order, flange.

    Attributes
    ----------
    base_link : name of the base link (fixed to the world)
    joints : tuple of :class:`Joint`, base to flange
    flange_link : name of the flange link
    flange : (4, 4) pose of the flange frame in the last joint's link frame
    base_inertial : Inertial of the base link (and what is welded to it), in its frame; it never
        moves, so it matters only to a model that includes the base
    welded : names of joints off the chain that the model holds at zero (e.g. gripper fingers):
        their links are part of the ``inertial`` of the chain link they hang from
    """

    base_link: str
    joints: tuple
    flange_link: str
    flange: np.ndarray
    base_inertial: Inertial = field(default_factory=lambda: Inertial(0.0, np.zeros(3), np.zeros((3, 3))))
    welded: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "flange", _frozen(self.flange, (4, 4)))
        object.__setattr__(self, "welded", tuple(self.welded))
        if not self.joints:
            raise ValueError("a serial chain needs at least one joint")
        object.__setattr__(self, "_origins", _frozen(np.stack([j.origin for j in self.joints]),
                                                     (len(self.joints), 4, 4)))
        object.__setattr__(self, "_axes", _frozen(np.stack([j.axis for j in self.joints]), (len(self.joints), 3)))

    @property
    def dof(self) -> int:
        return len(self.joints)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(joint.name for joint in self.joints)

    @property
    def link_names(self) -> tuple[str, ...]:
        """The base link, then the link each joint moves."""
        return (self.base_link,) + tuple(joint.link for joint in self.joints)

    @property
    def inertials(self) -> tuple[Inertial, ...]:
        """The base's inertial, then each joint's body, each in its link frame."""
        return (self.base_inertial,) + tuple(joint.inertial for joint in self.joints)

    def link_transforms(self, q) -> np.ndarray:
        """``origin_j Rot(axis_j, q_j)``: each joint's link frame in its parent's.

        Parameters
        ----------
        q : (N, dof) rad

        Returns
        -------
        (N, dof, 4, 4)
        """
        q = np.asarray(q, dtype=float)
        rotation = np.zeros(q.shape + (4, 4))
        rotation[..., :3, :3] = axis_rotations(self._axes, q)
        rotation[..., 3, 3] = 1.0
        return self._origins @ rotation

    def frames(self, q) -> np.ndarray:
        """Each joint's link frame in the base frame.

        Parameters
        ----------
        q : (N, dof) rad

        Returns
        -------
        (N, dof, 4, 4), entry j is the frame of the link joint j moves
        """
        return chain_product(self.link_transforms(q))

    def fk(self, q) -> np.ndarray:
        """Base-to-flange transforms, (N, dof) rad -> (N, 4, 4) (translation in m)."""
        return self.frames(q)[:, -1] @ self.flange


    def jacobian(self, q) -> np.ndarray:
        """The flange's geometric Jacobian in the base frame.

        Parameters
        ----------
        q : (N, dof) rad

        Returns
        -------
        (N, 6, dof): rows 0-2 the flange origin's linear velocity (m/s), rows 3-5 the angular
        velocity (rad/s), per unit joint rate
        """
        frames = self.frames(q)
        axes = np.einsum("njab,jb->nja", frames[..., :3, :3], self._axes)  # (N, dof, 3) in the base frame
        flange = (frames[:, -1] @ self.flange)[:, None, :3, 3]
        linear = np.cross(axes, flange - frames[..., :3, 3])
        return np.concatenate([np.swapaxes(linear, 1, 2), np.swapaxes(axes, 1, 2)], axis=1)


def axis_rotations(axes: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotations by ``q`` about ``axes`` (Rodrigues), vectorised.

    Parameters
    ----------
    axes : (dof, 3) unit vectors
    q : (N, dof) rad

    Returns
    -------
    (N, dof, 3, 3)
    """
    x, y, z = axes.T
    zero = np.zeros_like(x)
    K = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1), np.stack([-y, x, zero], -1)], -2)
    s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)
