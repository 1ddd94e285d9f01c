"""The robot model: kinematic table, limits, forward kinematics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots.dh import DHTable
from robots.limits import Limits


@dataclass(frozen=True)
class Robot:
    """A serial manipulator with revolute joints.

    Attributes
    ----------
    name : str
    dh : DHTable, the kinematics (modified DH)
    limits : Limits
    controller_sign : (dof,) +-1, joint direction of the vendor's controller relative to the
        DH convention (``q_controller = controller_sign * q``)
    inertials : per-link mass properties for the URDF / Drake model
    """

    name: str
    dh: DHTable
    limits: Limits
    controller_sign: np.ndarray
    inertials: tuple = field(default=(), repr=False)

    @property
    def dof(self) -> int:
        return self.dh.dof

    def fk(self, q) -> np.ndarray:
        """Base-to-flange transform.

        Parameters
        ----------
        q : (dof,) or (N, dof) rad

        Returns
        -------
        (4, 4) or (N, 4, 4), translation in m
        """
        q = np.asarray(q, dtype=float)
        single = q.ndim == 1
        frames = self.dh.frames(np.atleast_2d(q))
        flange = frames[:, -1]
        return flange[0] if single else flange

    def to_controller(self, q) -> np.ndarray:
        """Joint angles in the vendor controller's convention, same shape as ``q`` (rad)."""
        return np.asarray(q, dtype=float) * self.controller_sign

    def from_controller(self, q_controller) -> np.ndarray:
        """Inverse of :meth:`to_controller` (rad)."""
        return np.asarray(q_controller, dtype=float) * self.controller_sign
