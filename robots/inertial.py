"""Mass properties of a rigid link, and their change of frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Inertial:
    """Mass, centre of mass and rotational inertia of one link, in that link's frame.

    Attributes
    ----------
    mass : kg
    com : (3,) m, centre of mass in the link frame
    inertia : (3, 3) kg m^2, inertia tensor about the centre of mass, link-frame axes
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        for name in ("com", "inertia"):
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        object.__setattr__(self, "mass", float(self.mass))

    @classmethod
    def from_urdf_values(cls, mass, com, ixx, iyy, izz, ixy, ixz, iyz) -> "Inertial":
        """From the six tensor entries as URDF lists them (kg m^2; ``ixy`` is entry (0, 1))."""
        inertia = [[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]
        return cls(mass=mass, com=com, inertia=inertia)

    def transformed(self, X) -> "Inertial":
        """The same body described in another frame.

        Parameters
        ----------
        X : (4, 4), pose of this inertial's frame in the new frame

        Returns
        -------
        Inertial with ``com' = R com + p`` and ``inertia' = R inertia R^T``.
        """
        X = np.asarray(X, dtype=float)
        R = X[:3, :3]
        return Inertial(mass=self.mass, com=R @ self.com + X[:3, 3], inertia=R @ self.inertia @ R.T)



def combine(inertials) -> Inertial:
    """The mass properties of rigidly joined bodies, all described in one frame.

    Parameters
    ----------
    inertials : iterable of Inertial, in the same frame

    Returns
    -------
    Inertial, total mass, common centre of mass, and the inertia about it (parallel-axis
    theorem); mass 0 with a zero centre of mass and inertia when every mass is 0
    """
    inertials = list(inertials)
    mass = sum(inertial.mass for inertial in inertials)
    if mass <= 0.0:
        return Inertial(0.0, np.zeros(3), np.zeros((3, 3)))
    com = sum(inertial.mass * inertial.com for inertial in inertials) / mass
    inertia = np.zeros((3, 3))
    for inertial in inertials:
        offset = inertial.com - com
        inertia += inertial.inertia + inertial.mass * (offset @ offset * np.eye(3) - np.outer(offset, offset))
    return Inertial(mass, com, inertia)
