"""The robot model: serial chain, limits, forward and inverse kinematics, URDF, Drake plant."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots import ik, numeric_ik
from robots.chain import SerialChain
from robots.collision import CollisionModel
from robots.dh import DHTable
from robots.dynamics import InverseDynamics
from robots.ik import IKResult
from robots.inertial import Inertial
from robots.limits import Limits
from robots.plant import build_plant
from robots.urdf import build_urdf
from robots.urdf_reader import model_urdf


@dataclass(frozen=True)
class Robot:
    """A serial manipulator with revolute joints.

    Attributes
    ----------
    name : str
    chain : SerialChain, the kinematics and the mass properties (joint origins, axes, inertials)
    limits : Limits
    controller_sign : (dof,) +-1, joint direction of the vendor's controller relative to the
        model's (``q_controller = controller_sign * q``); default all +1
    dh : the modified-DH table when the arm has one of the UR-like geometry: then ``ik`` is
        closed form, else numeric (Drake)
    source_urdf : the text of the URDF file the chain was read from (None: the URDF is written
        from the chain)
    sources : limit name -> where its numbers come from (for reports)
    assumed : names of the limits that are assumptions, not published by the vendor
    collision : CollisionModel (capsules on the chain's links), or None: then the robot cannot
        plan around obstacles
    """

    name: str
    chain: SerialChain
    limits: Limits
    controller_sign: np.ndarray | None = None
    dh: DHTable | None = field(default=None, repr=False)
    source_urdf: str | None = field(default=None, repr=False)
    sources: dict = field(default_factory=dict, repr=False)
    assumed: tuple = ()
    collision: CollisionModel | None = field(default=None, repr=False)

    def __post_init__(self):
        sign = np.ones(self.chain.dof) if self.controller_sign is None else np.array(self.controller_sign, dtype=float)
        sign.setflags(write=False)
        object.__setattr__(self, "controller_sign", sign)

    @property
    def dof(self) -> int:
        return self.chain.dof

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
        flange = self.chain.fk(np.atleast_2d(q))
        return flange[0] if q.ndim == 1 else flange

    def ik(self, T) -> np.ndarray:
        """Inverse-kinematics solutions inside the joint range.

        Parameters
        ----------
        T : (4, 4) base-to-flange pose, translation in m

        Returns
        -------
        (n, dof) rad; n = 0 when the pose is out of reach. Closed form (every branch, up to 8)
        for a UR-like DH arm, else the distinct solutions numeric IK found from seeded starts
        (:mod:`robots.numeric_ik`). See :meth:`ik_report` for why a set is special.
        """
        return self.ik_report(T).solutions

    def ik_report(self, T, wrist_singular_q6: float = 0.0) -> IKResult:
        """The solutions of :meth:`ik` with whether the pose is singular, and why the set is special.

        Parameters
        ----------
        T : (4, 4) base-to-flange pose, translation in m
        wrist_singular_q6 : rad, closed form only: q6 to use where sin q5 is numerically 0
            (there only q2 + q3 + q4 + q6 is determined), or the nearest value for which the
            elbow reaches

        Returns
        -------
        IKResult (``solutions``, ``singular``, ``reason``, ``residual``)
        """
        if self.dh is None:
            return numeric_ik.solve(self, T)
        return ik.solve(self.dh, self.limits, T, wrist_singular_q6=wrist_singular_q6)

    def ik_nearest(self, T, q_ref) -> np.ndarray:
        """The inverse-kinematics solution closest to ``q_ref`` (Euclidean distance in rad).

        Closed form: the nearest branch (at a wrist singularity q6 is kept at ``q_ref[5]``, where
        the elbow reaches). Numeric: the nearest of the local solutions from ``q_ref`` and the
        seeded starts, each minimising the distance to ``q_ref``.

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
        if self.dh is None:
            report = numeric_ik.solve(self, T, q_ref)
        else:
            report = self.ik_report(T, wrist_singular_q6=float(q_ref[-1]))
        best = ik.nearest(report.solutions, q_ref)
        if best is None:
            raise ValueError(f"no inverse-kinematics solution: {report.reason}")
        return best

    def urdf(self) -> str:
        """The URDF Drake builds :meth:`plant` from: written from the chain, or the source URDF's
        base subtree with the model's choices (:func:`robots.urdf_reader.model_urdf`)."""
        if self.source_urdf is None:
            return build_urdf(self.name, self.chain, self.limits)
        return model_urdf(self.source_urdf, self.chain, self.limits)

    def plant(self, payload: Inertial | None = None):
        """A new finalized Drake ``MultibodyPlant`` of :meth:`urdf`, base welded to the world.

        Every call builds a fresh plant (a few ms, plus some 0.3 s for the first import of
        pydrake), so the caller owns it and may, for instance, hand it to a ``DiagramBuilder``.
        Its positions are the chain's joints in order (rad), one actuator per joint where the
        torque limits are known.

        Parameters
        ----------
        payload : Inertial in the flange frame, or None: a body welded to the flange (see
            :func:`robots.plant.build_plant`)
        """
        return build_plant(self.urdf(), self.chain.base_link, payload, self.chain.flange_link)

    def tau(self, q, qd, qdd, payload: Inertial | None = None) -> np.ndarray:
        """Inverse dynamics ``M(q) qdd + C(q, qd) qd + g(q)`` (recursive Newton-Euler, NumPy).

        Gravity 9.81 m/s^2 along the base's -z; no rotor inertia or friction.

        Parameters
        ----------
        q, qd, qdd : (N, dof) or (dof,) rad, rad/s, rad/s^2
        payload : Inertial in the flange frame (e.g. from :func:`robots.dynamics.payload_inertial`),
            welded to the flange; None for none

        Returns
        -------
        (N, dof) N m (one row for a single state)
        """
        return InverseDynamics(self.chain, payload)(q, qd, qdd)

    @property
    def flange_frame_name(self) -> str:
        """Name of the flange frame in :meth:`urdf` and :meth:`plant`."""
        return self.chain.flange_link

    def to_controller(self, q) -> np.ndarray:
        """Joint angles in the vendor controller's convention, same shape as ``q`` (rad)."""
        return np.asarray(q, dtype=float) * self.controller_sign

    def from_controller(self, q_controller) -> np.ndarray:
        """Inverse of :meth:`to_controller` (rad)."""
        return np.asarray(q_controller, dtype=float) * self.controller_sign
