"""URDF text generated from a modified-DH model: one link per DH frame, a flange frame."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np

from robots.dh import DHTable
from robots.inertial import Inertial
from robots.limits import Limits
from robots.transforms import rpy_of

BASE_LINK = "base_link"
FLANGE_LINK = "flange"


def link_name(j: int) -> str:
    """Name of the link that carries DH frame ``j`` (0 is the base)."""
    return BASE_LINK if j == 0 else f"link{j}"


def joint_name(j: int) -> str:
    """Name of joint ``j`` (1-based, as in the DH table)."""
    return f"joint{j}"


def build_urdf(name: str, dh: DHTable, limits: Limits, inertials: tuple[Inertial, ...] = ()) -> str:
    """URDF of the DH model.

    Link ``link{j}``'s frame is DH frame j: joint j's origin is DH link j's transform at zero
    angle, ``Rot(x, alpha_{j-1}) Trans(x, a_{j-1}) Rot(z, theta_offset_j) Trans(z, d_j)``, and it
    turns about its z axis (``Rot(z, q)`` commutes with ``Trans(z, d)``). ``flange`` is fixed to
    ``link6`` at identity, so it is DH frame 6. No geometry.

    Parameters
    ----------
    name : robot name
    dh : DHTable
    limits : Limits, position range (rad), velocity (rad/s) and, if known, torque (N m): then
        each joint gets an effort limit and a direct-drive transmission (a Drake actuator)
    inertials : () or dof + 1 Inertial (base link first), each in its link's DH frame

    Returns
    -------
    str, the URDF document
    """
    if inertials and len(inertials) != dh.dof + 1:
        raise ValueError(f"inertials: expected {dh.dof + 1} (base and each link), got {len(inertials)}")
    robot = ET.Element("robot", name=name)
    for j in range(dh.dof + 1):
        link = ET.SubElement(robot, "link", name=link_name(j))
        if inertials:
            _add_inertial(link, inertials[j])
    ET.SubElement(robot, "link", name=FLANGE_LINK)

    origins = dh.link_transforms(np.zeros((1, dh.dof)))[0]
    for j in range(1, dh.dof + 1):
        joint = ET.SubElement(robot, "joint", name=joint_name(j), type="revolute")
        ET.SubElement(joint, "parent", link=link_name(j - 1))
        ET.SubElement(joint, "child", link=link_name(j))
        origin = origins[j - 1]
        ET.SubElement(joint, "origin", xyz=_numbers(origin[:3, 3]), rpy=_numbers(rpy_of(origin)))
        ET.SubElement(joint, "axis", xyz="0 0 1")
        limit = {
            "lower": _numbers([limits.position_lower[j - 1]]),
            "upper": _numbers([limits.position_upper[j - 1]]),
            "velocity": _numbers([limits.velocity[j - 1]]),
        }
        if limits.torque is not None:
            limit["effort"] = _numbers([limits.torque[j - 1]])
        ET.SubElement(joint, "limit", limit)
    flange = ET.SubElement(robot, "joint", name=f"{FLANGE_LINK}_joint", type="fixed")
    ET.SubElement(flange, "parent", link=link_name(dh.dof))
    ET.SubElement(flange, "child", link=FLANGE_LINK)
    ET.SubElement(flange, "origin", xyz="0 0 0", rpy="0 0 0")
    if limits.torque is not None:
        for j in range(1, dh.dof + 1):
            _add_transmission(robot, joint_name(j))
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def _add_transmission(robot: ET.Element, joint: str) -> None:
    """A direct-drive actuator on ``joint`` (Drake takes its effort limit from the joint)."""
    transmission = ET.SubElement(robot, "transmission", name=f"{joint}_transmission")
    ET.SubElement(transmission, "type").text = "transmission_interface/SimpleTransmission"
    interface = ET.SubElement(ET.SubElement(transmission, "joint", name=joint), "hardwareInterface")
    interface.text = "EffortJointInterface"
    actuator = ET.SubElement(transmission, "actuator", name=f"{joint}_motor")
    ET.SubElement(actuator, "mechanicalReduction").text = "1"


def _add_inertial(link: ET.Element, inertial: Inertial) -> None:
    element = ET.SubElement(link, "inertial")
    ET.SubElement(element, "origin", xyz=_numbers(inertial.com), rpy="0 0 0")
    ET.SubElement(element, "mass", value=_numbers([inertial.mass]))
    I = inertial.inertia
    entries = {"ixx": I[0, 0], "ixy": I[0, 1], "ixz": I[0, 2], "iyy": I[1, 1], "iyz": I[1, 2], "izz": I[2, 2]}
    ET.SubElement(element, "inertia", {key: _numbers([value]) for key, value in entries.items()})


def _numbers(values) -> str:
    """Space-separated shortest round-trip decimal form of each float."""
    return " ".join(repr(float(value)) for value in values)
