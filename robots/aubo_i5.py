"""AUBO-i5: the paper's modified DH table (Table 1), joint limits (Table 2), AUBO's inertials.

AUBO describes its arm with its own link frames (joint origins as xyz / rpy, every axis z,
joint 3 turning the other way) and gives the inertials in those frames. The model uses the
paper's DH frames, so :func:`dh_inertials` moves each inertial into the DH frame of its link;
the fixed map between the two frames is derived here from the two chains, not typed in.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from robots.dh import DHTable
from robots.inertial import Inertial
from robots.limits import Limits
from robots.robot import Robot
from robots.transforms import chain, from_xyz_rpy, invert, rot_z

_DEG = np.pi / 180.0

#: Modified DH, paper Table 1 (lengths converted to m, angles to rad).
DH = DHTable(
    alpha=np.array([0.0, 90.0, 0.0, 0.0, -90.0, 90.0]) * _DEG,
    a=np.array([0.0, 0.0, 408.0, 376.0, 0.0, 0.0]) * 1e-3,
    d=np.array([121.5, 121.5, 0.0, 0.0, 102.5, 94.0]) * 1e-3,
    theta_offset=np.array([0.0, 90.0, 0.0, -90.0, 0.0, 0.0]) * _DEG,
)

#: Paper Table 2 (deg-based there), the +-175 deg range of the standard arm, and the effort limits
#: of AUBO's i5 description file (URDF), 133 N m for joints 1-3 and 13.5 N m for 4-6, as the
#: project's robot facts record them (shared/robots/aubo_i5.md, "The real robot").
LIMITS = Limits(
    position_lower=np.full(6, -175.0 * _DEG),
    position_upper=np.full(6, 175.0 * _DEG),
    velocity=np.array([150.0, 150.0, 150.0, 180.0, 180.0, 180.0]) * _DEG,
    acceleration=np.array([70.0, 70.0, 70.0, 80.0, 80.0, 80.0]) * _DEG,
    jerk=np.array([100.0, 100.0, 100.0, 120.0, 120.0, 120.0]) * _DEG,
    torque=np.array([133.0, 133.0, 133.0, 13.5, 13.5, 13.5]),
)

#: AUBO's controller turns joint 3 the other way (no angle offsets).
CONTROLLER_SIGN = np.array([1.0, 1.0, -1.0, 1.0, 1.0, 1.0])

#: The paper's table with AUBO's own base height d1 = 0.122 m (the paper has 0.1215 m).
VENDOR_DH = dataclasses.replace(DH, d=np.concatenate([[0.122], DH.d[1:]]))

_PI = np.pi

#: AUBO's joint origins (xyz m, rpy rad) in the parent link frame, shoulder to wrist 3.
VENDOR_JOINT_ORIGINS = (
    ((0.0, 0.0, 0.122), (0.0, 0.0, _PI)),
    ((0.0, 0.1215, 0.0), (-_PI / 2, -_PI / 2, 0.0)),
    ((0.408, 0.0, 0.0), (-_PI, 0.0, 0.0)),
    ((0.376, 0.0, 0.0), (_PI, 0.0, _PI / 2)),
    ((0.0, 0.1025, 0.0), (-_PI / 2, 0.0, 0.0)),
    ((0.0, -0.094, 0.0), (_PI / 2, 0.0, 0.0)),
)

#: AUBO's inertials in its own link frames: base, shoulder, upper arm, forearm, wrist 1-3.
#: Columns: mass kg, CoM m, then ixx iyy izz ixy ixz iyz kg m^2 about the CoM.
VENDOR_INERTIALS = tuple(
    Inertial.from_urdf_values(mass, com, *tensor)
    for mass, com, tensor in (
        (1.53902, (0.000129, 0.001249, 0.016678), (0.003278, 0.003017, 0.005841, -1e-6, -1e-6, -4.8e-5)),
        (4.848581, (-0.00001, 0.001807, -0.013854), (0.011842, 0.0118, 0.008103, 0.0, 4e-6, -1.03e-4)),
        (10.836261, (0.2040, 0.0, 0.006603), (0.026024, 0.432805, 0.425155, 2e-5, 0.0, 0.0)),
        (2.849168, (0.264626, -0.00002, 0.093611), (0.003634, 0.065327, 0.064676, 7e-6, 1.68e-4, 2e-6)),
        (1.628022, (0.000038, 0.011278, -0.001539), (0.001951, 0.001154, 0.001931, 3e-6, 1e-6, -4.2e-5)),
        (1.628022, (-0.000038, -0.011278, -0.001539), (0.001951, 0.001154, 0.001931, 3e-6, -1e-6, 4.2e-5)),
        (0.1978, (0.000022, 0.0006, -0.017081), (0.000118, 0.000112, 0.000184, 0.0, 0.0, 1e-6)),
    )
)


def vendor_frames(q_controller) -> np.ndarray:
    """AUBO's link frames in the base frame, from its joint origins.

    Parameters
    ----------
    q_controller : (N, 6) rad, AUBO's controller convention

    Returns
    -------
    (N, 6, 4, 4), entry j is the frame of link j+1 (shoulder first)
    """
    origins = np.array([from_xyz_rpy(xyz, rpy) for xyz, rpy in VENDOR_JOINT_ORIGINS])
    return chain(origins @ rot_z(np.asarray(q_controller, dtype=float)))


def vendor_to_dh_frames() -> np.ndarray:
    """Fixed pose of each DH link frame in AUBO's frame of the same link.

    Compares the two chains at q = 0 (AUBO's chain against the DH table with AUBO's d1);
    ``vendor_frames(to_controller(q))[:, j] @ X[j] == VENDOR_DH.frames(q)[:, j]`` for every q
    (a test checks it for random q). The maps come out as quarter turns without translation;
    rounding to 1e-12 removes the 1e-16 noise of the chain products.

    Returns
    -------
    X : (6, 4, 4)
    """
    zero = np.zeros((1, DH.dof))
    return np.round(invert(vendor_frames(zero)[0]) @ VENDOR_DH.frames(zero)[0], 12) + 0.0


def dh_inertials() -> tuple[Inertial, ...]:
    """AUBO's inertials in the model's frames: the base frame, then DH frames 1-6."""
    base, *links = VENDOR_INERTIALS
    to_dh = invert(vendor_to_dh_frames())
    return (base,) + tuple(inertial.transformed(X) for inertial, X in zip(links, to_dh, strict=True))


#: where each limit comes from
SOURCES = {
    "position": "+-175 deg, the range of the standard AUBO-i5 (+-360 deg variants exist)",
    "velocity": "the paper's Table 2 (150 / 180 deg/s, as AUBO's data sheet)",
    "acceleration": "the paper's Table 2",
    "jerk": "the paper's Table 2",
    "torque": "AUBO's i5 description file (effort 133 / 13.5 N m)",
}


def build() -> Robot:
    """The AUBO-i5 model used throughout trajbench: the paper's DH frames, AUBO's inertials."""
    return Robot(name="aubo_i5", chain=DH.serial_chain(dh_inertials()), limits=LIMITS,
                 controller_sign=CONTROLLER_SIGN, dh=DH, sources=SOURCES)
