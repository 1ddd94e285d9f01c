"""The robot model: kinematic table, limits, forward and inverse kinematics, URDF, Drake plant."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots.dh import DHTable
from robots.ik import IKResult, nearest, solve
from robots.inertial import Inertial
from robots.limits import Limits
from robots.plant import build_plant
from robots.urdf import FLANGE_LINK, build_urdf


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
    inertials : () or dof + 1 Inertial: the base link, then link j in DH frame j
    """

    name: str
    dh: DHTable
    limits: Limits
    controller_sign: np.ndarray
    inertials: tuple[Inertial, ...] = field(default=(), repr=False)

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

    def ik(self, T) -> np.ndarray:
        """Every closed-form inverse-kinematics solution inside the joint range.

        Parameters
        ----------
        T : (4, 4) base-to-flange pose, translation in m

        Returns
        -------
        (n, dof) rad, up to 8 rows (shoulder, wrist, elbow branches), each inside the joint
        range (a joint value is tried as q + 2 pi k); n = 0 when the pose is out of reach. See
        :meth:`ik_report` for why, and whether the pose is singular.
        """
        return self.ik_report(T).solutions

    def ik_report(self, T, wrist_singular_q6: float = 0.0) -> IKResult:
        """The solutions of :meth:`ik` with whether the pose is singular, and why the set is special.

        Parameters
        ----------
        T : (4, 4) base-to-flange pose, translation in m
        wrist_singular_q6 : rad, q6 to use where sin q5 is numerically 0 (there only
            q2 + q3 + q4 + q6 is determined), or the nearest value for which the elbow reaches

        Returns
        -------
        IKResult (``solutions``, ``singular``, ``reason``, ``residual``)
        """
        return solve(self.dh, self.limits, T, wrist_singular_q6=wrist_singular_q6)

    def ik_nearest(self, T, q_ref) -> np.ndarray:
        """The inverse-kinematics solution closest to ``q_ref`` (Euclidean distance in rad).

        At a wrist singularity q6 is kept at ``q_ref[5]`` (where the elbow reaches).

        Parameters
        ----------
        T : (4, 4) base-to-flange pose, translation in m
        q_ref : (dof,) rad

        Returns
        -------
        (dof,) rad

        Raises
        ------
        ValueError
            when the pose has no solution in the joint range (the message says why).
        """
        q_ref = np.asarray(q_ref, dtype=float)
        report = self.ik_report(T, wrist_singular_q6=float(q_ref[-1]))
        best = nearest(report.solutions, q_ref)
        if best is None:
            raise ValueError(f"no inverse-kinematics solution: {report.reason}")
        return best

    def urdf(self) -> str:
        """URDF of this model: links ``base_link``, ``link1``.. (DH frames), a ``flange`` frame."""
        return build_urdf(self.name, self.dh, self.limits, self.inertials)

    def plant(self):
        """A new finalized Drake ``MultibodyPlant`` of :meth:`urdf`, base welded to the world.

        Every call builds a fresh plant (about 3 ms, plus some 0.3 s for the first import of
        pydrake), so the caller owns it and may, for instance, hand it to a ``DiagramBuilder``.
        Its positions are the DH joints in order (rad), one actuator per joint.
        """
        return build_plant(self.urdf())

    @property
    def flange_frame_name(self) -> str:
        """Name of the flange frame in :meth:`urdf` and :meth:`plant`."""
        return FLANGE_LINK

    def to_controller(self, q) -> np.ndarray:
        """Joint angles in the vendor controller's convention, same shape as ``q`` (rad)."""
        return np.asarray(q, dtype=float) * self.controller_sign

    def from_controller(self, q_controller) -> np.ndarray:
        """Inverse of :meth:`to_controller` (rad)."""
        return np.asarray(q_controller, dtype=float) * self.controller_sign
