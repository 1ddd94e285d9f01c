"""A modified (Craig) Denavit-Hartenberg table, its frames, and the serial chain it describes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.chain import Joint, SerialChain
from robots.inertial import Inertial
from robots.transforms import chain


@dataclass(frozen=True)
class DHTable:
    """Modified DH parameters, one row per joint j.

    Each link transform is ``Rot(x, alpha[j-1]) Trans(x, a[j-1]) Rot(z, q_j + theta_offset[j])
    Trans(z, d[j])`` (paper eq. 1).

    Attributes
    ----------
    alpha : (dof,) rad, twist alpha_{j-1}
    a : (dof,) m, length a_{j-1}
    d : (dof,) m, offset d_j
    theta_offset : (dof,) rad, added to the joint angle
    """

    alpha: np.ndarray
    a: np.ndarray
    d: np.ndarray
    theta_offset: np.ndarray

    @property
    def dof(self) -> int:
        return len(self.alpha)

    def link_transforms(self, q: np.ndarray) -> np.ndarray:
        """Transforms of frame j in frame j-1.

        Parameters
        ----------
        q : (N, dof) rad

        Returns
        -------
        (N, dof, 4, 4)
        """
        theta = q + self.theta_offset
        ct, st = np.cos(theta), np.sin(theta)
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        T = np.zeros(q.shape + (4, 4))
        T[..., 0, 0] = ct
        T[..., 0, 1] = -st
        T[..., 0, 3] = self.a
        T[..., 1, 0] = ca * st
        T[..., 1, 1] = ca * ct
        T[..., 1, 2] = -sa
        T[..., 1, 3] = -sa * self.d
        T[..., 2, 0] = sa * st
        T[..., 2, 1] = sa * ct
        T[..., 2, 2] = ca
        T[..., 2, 3] = ca * self.d
        T[..., 3, 3] = 1.0
        return T

    def frames(self, q: np.ndarray) -> np.ndarray:
        """Base-to-frame-j transforms for every joint.

        Parameters
        ----------
        q : (N, dof) rad

        Returns
        -------
        (N, dof, 4, 4), entry j is frame j+1 in the base frame.
        """
        return chain(self.link_transforms(q))

    def serial_chain(self, inertials: tuple[Inertial, ...], base_link: str = "base_link",
                     flange_link: str = "flange") -> SerialChain:
        """The chain of this table: link ``link{j}``'s frame is DH frame j, joint ``joint{j}``
        turns it about its z axis.

        Joint j's origin is DH link j's transform at zero angle, ``Rot(x, alpha_{j-1})
        Trans(x, a_{j-1}) Rot(z, theta_offset_j) Trans(z, d_j)`` (``Rot(z, q)`` commutes with
        ``Trans(z, d)``, so ``origin_j Rot(z, q_j)`` is the DH transform); the flange is DH frame
        ``dof``.

        Parameters
        ----------
        inertials : dof + 1 Inertial: the base link, then link j in DH frame j
        base_link, flange_link : names of the base and flange links
        """
        if len(inertials) != self.dof + 1:
            raise ValueError(f"inertials: expected {self.dof + 1} (base and each link), got {len(inertials)}")
        origins = self.link_transforms(np.zeros((1, self.dof)))[0]
        joints = tuple(Joint(f"joint{j + 1}", f"link{j + 1}", origin, (0.0, 0.0, 1.0), inertial)
                       for j, (origin, inertial) in enumerate(zip(origins, inertials[1:])))
        return SerialChain(base_link, joints, flange_link, np.eye(4), inertials[0])
