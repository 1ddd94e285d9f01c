"""A serial chain read from any URDF, and the document Drake parses for the same model.

The chain is the path of joints from ``base_link`` to ``flange_link``: every joint on it must
be revolute (or continuous) or fixed; fixed joints fold into the next joint's origin (or into
the flange transform). Every link off that path hangs from one chain link: joints off the path
are held at zero, whatever their type (the Panda's two finger joints), so their links are part
of that chain link's body, and their inertials are combined into its ``Joint.inertial``.
Links above the base (a ``world`` link) are not part of the model.

:func:`model_urdf` writes the URDF Drake parses: the links and joints of the base's subtree with
their origins, axes and inertials copied from the file, the off-path joints fixed (the same
choice as the NumPy model), the chain joints' limits those of the model, no geometry.
"""

from __future__ import annotations

import copy
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from robots.chain import Joint, SerialChain
from robots.inertial import Inertial, combine
from robots.limits import Limits
from robots.transforms import from_xyz_rpy
from robots.urdf import add_transmission, document, joint_limit

#: joint types a chain may turn
REVOLUTE = ("revolute", "continuous")
#: the ``<limit>`` attributes read, and the Limits field each fills
LIMIT_ATTRIBUTES = {"lower": "position_lower", "upper": "position_upper", "velocity": "velocity",
                    "effort": "torque"}


class UrdfError(ValueError):
    """A URDF that cannot give the requested chain; ``key`` names the robot-file key to blame."""

    def __init__(self, message: str, key: str = "urdf"):
        super().__init__(message)
        self.key = key


@dataclass(frozen=True)
class UrdfArm:
    """What a URDF says about the chain from the base link to the flange link.

    Attributes
    ----------
    name : the URDF's robot name
    chain : SerialChain
    limits : Limits field name -> (dof,) list with None where the joint's ``<limit>`` lacks the
        attribute (a continuous joint has no position limits)
    """

    name: str
    chain: SerialChain
    limits: dict


def read_urdf(text: str, base_link: str, flange_link: str, source: str = "<urdf>") -> UrdfArm:
    """The chain from ``base_link`` to ``flange_link`` of the URDF ``text``.

    Raises
    ------
    UrdfError
        naming ``source``: not a URDF, an unknown link, a flange not below the base, a joint on
        the path that is neither revolute, continuous nor fixed (or is a mimic joint), a
        malformed number.
    """
    tree = _Tree(text, source)
    for key, name in (("base_link", base_link), ("flange_link", flange_link)):
        if name not in tree.links:
            raise UrdfError(f"{source}: no link {name!r} (links: {', '.join(tree.links)})", key)
    path = tree.path(base_link, flange_link)
    pending, joints, limits = np.eye(4), [], {field: [] for field in LIMIT_ATTRIBUTES.values()}
    on_path = {joint.get("name") for joint in path if joint.get("type") in REVOLUTE}
    for joint in path:
        name, kind = joint.get("name"), joint.get("type")
        if kind == "fixed":
            pending = pending @ tree.origin(joint)
            continue
        if kind not in REVOLUTE:
            raise UrdfError(f"{source}: joint {name!r} between {base_link!r} and {flange_link!r} is {kind}; "
                            "a trajbench chain has revolute (or continuous) and fixed joints only", "flange_link")
        if joint.find("mimic") is not None:
            raise UrdfError(f"{source}: joint {name!r} between {base_link!r} and {flange_link!r} mimics another "
                            "joint; a trajbench chain has independent joints only", "flange_link")
        child = joint.find("child").get("link")
        joints.append(Joint(name, child, pending @ tree.origin(joint), tree.axis(joint), tree.body(child, on_path)))
        for attribute, field in LIMIT_ATTRIBUTES.items():
            value = (joint.find("limit").get(attribute) if joint.find("limit") is not None else None)
            if kind == "continuous" and attribute in ("lower", "upper"):
                value = None
            limits[field].append(None if value is None else tree.number(value, f"joint {name!r}: limit {attribute}"))
        pending = np.eye(4)
    if not joints:
        raise UrdfError(f"{source}: no revolute joint between {base_link!r} and {flange_link!r}", "flange_link")
    welded = tuple(name for name in tree.joints if name not in on_path and tree.joints[name].get("type") != "fixed"
                   and tree.in_subtree(name, base_link))
    chain = SerialChain(base_link, tuple(joints), flange_link, pending, tree.body(base_link, on_path), welded)
    return UrdfArm(tree.root.get("name") or "robot", chain, limits)


def model_urdf(text: str, chain: SerialChain, limits: Limits, source: str = "<urdf>") -> str:
    """The URDF Drake parses for the model read from ``text`` (see the module docstring).

    Parameters
    ----------
    text : the URDF the chain was read from
    chain : the chain :func:`read_urdf` gave
    limits : the model's limits (the chain joints get them; torque gives transmissions)
    """
    tree = _Tree(text, source)
    chain_joints = {joint.name: j for j, joint in enumerate(chain.joints)}
    robot = ET.Element("robot", name=tree.root.get("name") or "robot")
    for name, link in tree.links.items():
        if tree.link_in_subtree(name, chain.base_link):
            element = ET.SubElement(robot, "link", name=name)
            if link.find("inertial") is not None:
                element.append(copy.deepcopy(link.find("inertial")))
    for name, joint in tree.joints.items():
        if not tree.in_subtree(name, chain.base_link):
            continue
        j = chain_joints.get(name)
        element = ET.SubElement(robot, "joint", name=name, type="fixed" if j is None else "revolute")
        for tag in ("origin", "parent", "child"):
            if joint.find(tag) is not None:
                element.append(copy.deepcopy(joint.find(tag)))
        if j is not None:
            ET.SubElement(element, "axis", xyz=" ".join(repr(float(x)) for x in tree.axis(joint)))
            ET.SubElement(element, "limit", joint_limit(limits, j))
    if limits.torque is not None:
        for joint in chain.joints:
            add_transmission(robot, joint.name)
    return document(robot)


class _Tree:
    """The links and joints of a URDF document, and walks through them."""

    def __init__(self, text: str, source: str):
        self.source = source
        try:
            self.root = ET.fromstring(text)
        except ET.ParseError as error:
            raise UrdfError(f"{source}: not valid XML: {error}") from None
        if self.root.tag != "robot":
            raise UrdfError(f"{source}: not a URDF (the root element is <{self.root.tag}>, not <robot>)")
        self.links = {link.get("name"): link for link in self.root.findall("link")}
        self.joints, self.parent_joint = {}, {}
        for joint in self.root.findall("joint"):
            name = joint.get("name")
            parent, child = joint.find("parent"), joint.find("child")
            if parent is None or child is None or parent.get("link") not in self.links or child.get("link") not in self.links:
                raise UrdfError(f"{source}: joint {name!r} needs <parent link=...> and <child link=...> naming links")
            if name in self.joints:
                raise UrdfError(f"{source}: joint {name!r} appears twice")
            self.joints[name] = joint
            self.parent_joint[child.get("link")] = joint

    def path(self, base: str, flange: str) -> list:
        """The joints from ``base`` down to ``flange``, in order."""
        path, link = [], flange
        while link != base:
            joint = self.parent_joint.get(link)
            if joint is None:
                raise UrdfError(f"{self.source}: link {flange!r} is not below link {base!r} (going up from it "
                                f"ends at the root {link!r})", "flange_link")
            path.append(joint)
            link = joint.find("parent").get("link")
        return path[::-1]

    def body(self, link: str, chain_joints: set) -> Inertial:
        """The combined inertial of ``link`` and every link hanging from it through joints not in
        ``chain_joints`` (held at zero), in ``link``'s frame."""
        parts, todo = [], [(link, np.eye(4))]
        while todo:
            name, X = todo.pop()
            parts.append(self.inertial(name).transformed(X))
            for joint_name, joint in self.joints.items():
                if joint.find("parent").get("link") == name and joint_name not in chain_joints:
                    todo.append((joint.find("child").get("link"), X @ self.origin(joint)))
        return combine(parts)

    def in_subtree(self, joint: str, base: str) -> bool:
        """Whether joint ``joint`` lies below link ``base``."""
        return self.link_in_subtree(self.joints[joint].find("parent").get("link"), base)

    def link_in_subtree(self, link: str, base: str) -> bool:
        while link != base:
            joint = self.parent_joint.get(link)
            if joint is None:
                return False
            link = joint.find("parent").get("link")
        return True

    def origin(self, joint) -> np.ndarray:
        """(4, 4) the joint's ``<origin>`` (identity when absent)."""
        return self._origin(joint.find("origin"), f"joint {joint.get('name')!r}")

    def axis(self, joint) -> np.ndarray:
        element = joint.find("axis")
        what = f"joint {joint.get('name')!r}: axis"
        axis = np.array([1.0, 0.0, 0.0]) if element is None else self.numbers(element.get("xyz", "1 0 0"), 3, what)
        if np.linalg.norm(axis) < 1e-9:
            raise UrdfError(f"{self.source}: {what}: must not be zero")
        return axis

    def inertial(self, link: str) -> Inertial:
        """The link's ``<inertial>`` in the link frame (mass 0 when absent)."""
        element = self.links[link].find("inertial")
        if element is None:
            return Inertial(0.0, np.zeros(3), np.zeros((3, 3)))
        what = f"link {link!r}: inertial"
        mass_element, tensor = element.find("mass"), element.find("inertia")
        mass = 0.0 if mass_element is None else self.number(mass_element.get("value", "0"), f"{what} mass")
        if mass < 0:
            raise UrdfError(f"{self.source}: {what}: negative mass {mass}")
        entries = [0.0] * 6 if tensor is None else [
            self.number(tensor.get(key, "0"), f"{what} {key}") for key in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")]
        return Inertial.from_urdf_values(mass, np.zeros(3), *entries).transformed(
            self._origin(element.find("origin"), what))

    def _origin(self, element, what: str) -> np.ndarray:
        if element is None:
            return np.eye(4)
        return from_xyz_rpy(self.numbers(element.get("xyz", "0 0 0"), 3, f"{what} origin xyz"),
                            self.numbers(element.get("rpy", "0 0 0"), 3, f"{what} origin rpy"))

    def numbers(self, text: str, count: int, what: str) -> np.ndarray:
        try:
            values = np.array([float(x) for x in text.split()])
        except ValueError:
            values = np.zeros(0)
        if values.shape != (count,) or not np.all(np.isfinite(values)):
            raise UrdfError(f"{self.source}: {what}: expected {count} finite numbers, got {text!r}")
        return values

    def number(self, text: str, what: str) -> float:
        return float(self.numbers(text, 1, what)[0])
