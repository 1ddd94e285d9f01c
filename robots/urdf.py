"""URDF text written from a serial-chain model (the AUBO-i5's DH frames): links, joints, flange."""

from __future__ import annotations

import xml.etree.ElementTree as ET

from robots.chain import SerialChain
from robots.inertial import Inertial
from robots.limits import Limits
from robots.transforms import rpy_of


def build_urdf(name: str, chain: SerialChain, limits: Limits) -> str:
    """URDF of a serial-chain model: its links, revolute joints and a fixed flange, no geometry.

    Each joint's origin and axis are the chain's (``origin_j Rot(axis_j, q)``), each link carries
    its inertial where it has mass, and the flange link is fixed to the last link at
    ``chain.flange``.

    Parameters
    ----------
    name : robot name
    chain : SerialChain
    limits : Limits, position range (rad), velocity (rad/s) and, if known, torque (N m): then
        each joint gets an effort limit and a direct-drive transmission (a Drake actuator)

    Returns
    -------
    str, the URDF document
    """
    robot = ET.Element("robot", name=name)
    for link_name, inertial in zip(chain.link_names, chain.inertials):
        link = ET.SubElement(robot, "link", name=link_name)
        if inertial.mass > 0.0:
            _add_inertial(link, inertial)
    ET.SubElement(robot, "link", name=chain.flange_link)
    for j, (parent, joint) in enumerate(zip(chain.link_names, chain.joints)):
        element = ET.SubElement(robot, "joint", name=joint.name, type="revolute")
        ET.SubElement(element, "parent", link=parent)
        ET.SubElement(element, "child", link=joint.link)
        _add_origin(element, joint.origin)
        ET.SubElement(element, "axis", xyz=_numbers(joint.axis))
        ET.SubElement(element, "limit", joint_limit(limits, j))
    flange = ET.SubElement(robot, "joint", name=f"{chain.flange_link}_joint", type="fixed")
    ET.SubElement(flange, "parent", link=chain.joints[-1].link)
    ET.SubElement(flange, "child", link=chain.flange_link)
    _add_origin(flange, chain.flange)
    if limits.torque is not None:
        for joint in chain.joints:
            add_transmission(robot, joint.name)
    return document(robot)


def joint_limit(limits: Limits, j: int) -> dict:
    """The attributes of joint ``j``'s URDF ``<limit>``: range, velocity and, if known, effort."""
    limit = {
        "lower": _numbers([limits.position_lower[j]]),
        "upper": _numbers([limits.position_upper[j]]),
        "velocity": _numbers([limits.velocity[j]]),
    }
    if limits.torque is not None:
        limit["effort"] = _numbers([limits.torque[j]])
    return limit


def document(robot: ET.Element) -> str:
    """The text of a URDF whose root element is ``robot``."""
    ET.indent(robot)
    return '<?xml version="1.0"?>\n' + ET.tostring(robot, encoding="unicode") + "\n"


def add_transmission(robot: ET.Element, joint: str) -> None:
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


def _add_origin(element: ET.Element, X) -> None:
    ET.SubElement(element, "origin", xyz=_numbers(X[:3, 3]), rpy=_numbers(rpy_of(X)))


def _numbers(values) -> str:
    """Space-separated shortest round-trip decimal form of each float."""
    return " ".join(repr(float(value)) for value in values)
