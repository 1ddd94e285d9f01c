"""A robot's collision model: capsules (and spheres) fixed to the links of its serial chain.

Read from a URDF's ``<collision>`` elements (``read_collision_model``): on each link, a
``<cylinder>`` with a ``<sphere>`` of its radius on each end is one capsule (the segment between
the two sphere centres), a ``<sphere>`` on its own a capsule of zero length; any other shape is
refused. Every link of the base's subtree counts: a link on the chain carries its own shapes,
a link welded to it (held at zero, like the Panda's hand and closed fingers) adds its shapes to
that chain link. The URDF's joints must match the chain's (the collision URDF describes the same
arm). Self-collision is not modelled: only capsules against obstacles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.chain import SerialChain
from robots.urdf_reader import UrdfError, _Tree, read_urdf

#: a sphere "caps" a cylinder end when its centre lies this close to it and its radius matches, m
CAP_TOLERANCE = 1e-3
#: the collision URDF's chain joints must match the model's to this, m or rad
KINEMATICS_TOLERANCE = 1e-9


@dataclass(frozen=True)
class CollisionModel:
    """Capsules fixed to chain links.

    Attributes
    ----------
    names : (C,) tuple of str, ``link/index`` of each capsule
    links : (C,) int, the chain link each capsule is fixed to: 0 the base, j the link joint j-1
        moves (``SerialChain.link_names`` order)
    a, b : (C, 3) segment ends in that link's frame, m
    radius : (C,) m
    source : where the model was read from
    """

    names: tuple
    links: np.ndarray
    a: np.ndarray
    b: np.ndarray
    radius: np.ndarray
    source: str = ""

    def __post_init__(self):
        for name in ("links", "a", "b", "radius"):
            value = np.array(getattr(self, name))
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        return len(self.names)

    def link_name(self, chain: SerialChain, capsule: int) -> str:
        return chain.link_names[self.links[capsule]]

    def segments(self, chain: SerialChain, q) -> tuple[np.ndarray, np.ndarray]:
        """Segment ends in the base frame.

        Parameters
        ----------
        chain : the chain the model belongs to
        q : (N, dof) rad

        Returns
        -------
        a, b : each (N, C, 3) m
        """
        frames = chain.frames(np.asarray(q, dtype=float))[:, :, :3, :]  # (N, dof, 3, 4)
        n = len(frames)
        base = np.broadcast_to(np.eye(4)[:3], (n, 1, 3, 4))
        placed = np.concatenate([base, frames], axis=1)[:, self.links]  # (N, C, 3, 4)
        # elementwise, not matmul: multithreaded BLAS on tiny products is slow on a busy machine
        rotation, origin = placed[..., :3], placed[..., 3]
        a = origin + rotation[..., 0] * self.a[:, None, 0] + rotation[..., 1] * self.a[:, None, 1] \
            + rotation[..., 2] * self.a[:, None, 2]
        b = origin + rotation[..., 0] * self.b[:, None, 0] + rotation[..., 1] * self.b[:, None, 1] \
            + rotation[..., 2] * self.b[:, None, 2]
        return a, b

    def lever_arms(self, chain: SerialChain) -> np.ndarray:
        """(C, dof) m: a bound, over every configuration, of the distance from joint j's axis to
        any point of capsule c's segment (0 for joints that do not move it).

        A rotation dq_j then moves every point of the segment by at most ``lever[c, j] |dq_j|``.
        Joint j's axis passes through the frame origin of the link it moves, so the distance is
        bounded by the lengths of the joint origins in between plus the segment end's distance
        from its own link's origin; for the capsule's own joint it is exact.
        """
        lengths = np.linalg.norm(np.stack([joint.origin[:3, 3] for joint in chain.joints]), axis=1)
        ends = np.stack([self.a, self.b], axis=1)  # (C, 2, 3)
        lever = np.zeros((len(self), chain.dof))
        for c, link in enumerate(self.links):
            for j in range(link):  # joints 0 .. link-1 move link `link`
                if j == link - 1:
                    axis = chain.joints[j].axis
                    lever[c, j] = np.max(np.linalg.norm(ends[c] - np.outer(ends[c] @ axis, axis), axis=1))
                else:
                    lever[c, j] = lengths[j + 1:link].sum() + np.max(np.linalg.norm(ends[c], axis=1))
        return lever


def read_collision_model(text: str, chain: SerialChain, source: str = "<urdf>") -> CollisionModel:
    """The capsules of the URDF ``text`` on ``chain``'s links (see the module docstring).

    Raises
    ------
    UrdfError
        naming ``source``: a shape other than a capped cylinder or a sphere, a cylinder without a
        sphere of its radius on both ends, a chain link missing, joints that differ from the chain's.
    """
    tree = _Tree(text, source)
    _check_kinematics(text, chain, source)
    chain_links = {name: index for index, name in enumerate(chain.link_names)}
    names, links, ends_a, ends_b, radii = [], [], [], [], []
    for link_name, (index, X) in _attached_links(tree, chain, chain_links).items():
        for count, (a, b, radius) in enumerate(_link_capsules(tree, link_name)):
            names.append(f"{link_name}/{count}")
            links.append(index)
            ends_a.append(X[:3, :3] @ a + X[:3, 3])
            ends_b.append(X[:3, :3] @ b + X[:3, 3])
            radii.append(radius)
    if not names:
        raise UrdfError(f"{source}: no <collision> geometry on the links from {chain.base_link!r} down")
    return CollisionModel(tuple(names), np.array(links), np.array(ends_a), np.array(ends_b), np.array(radii),
                          source)


def _check_kinematics(text: str, chain: SerialChain, source: str) -> None:
    """The collision URDF's chain joints (origins and axes) must be the model's."""
    other = read_urdf(text, chain.base_link, chain.flange_link, source).chain
    if other.joint_names != chain.joint_names:
        raise UrdfError(f"{source}: its joints {other.joint_names} differ from the robot's {chain.joint_names}")
    for mine, theirs in zip(chain.joints, other.joints):
        if (np.max(np.abs(mine.origin - theirs.origin)) > KINEMATICS_TOLERANCE
                or np.max(np.abs(mine.axis - theirs.axis)) > KINEMATICS_TOLERANCE):
            raise UrdfError(f"{source}: joint {mine.name!r} has another origin or axis than the robot's URDF")


def _attached_links(tree: _Tree, chain: SerialChain, chain_links: dict) -> dict:
    """URDF link name -> (chain link index, (4, 4) its frame in that chain link's frame), for every
    link of the base's subtree."""
    attached = {}
    for name in tree.links:
        if not tree.link_in_subtree(name, chain.base_link):
            continue
        X, link = np.eye(4), name
        while link not in chain_links:
            joint = tree.parent_joint[link]
            X = tree.origin(joint) @ X
            link = joint.find("parent").get("link")
        attached[name] = (chain_links[link], X)
    return attached


def _link_capsules(tree: _Tree, link_name: str) -> list:
    """(a, b, radius) of each capsule of one URDF link, in its frame."""
    cylinders, spheres = [], []
    for number, element in enumerate(tree.links[link_name].findall("collision"), start=1):
        geometry = element.find("geometry")
        shapes = list(geometry) if geometry is not None else []
        what = f"{tree.source}: link {link_name!r}, collision {number}"
        if len(shapes) != 1 or shapes[0].tag not in ("cylinder", "sphere"):
            tags = ", ".join(f"<{shape.tag}>" for shape in shapes) or "nothing"
            raise UrdfError(f"{what}: holds {tags}; a trajbench collision model has capped cylinders "
                            "(capsules) and spheres only")
        origin = tree._origin(element.find("origin"), what)
        shape = shapes[0]
        radius = tree.number(shape.get("radius", ""), f"link {link_name!r}: <{shape.tag}> radius")
        if shape.tag == "sphere":
            spheres.append((origin[:3, 3], radius))
        else:
            half = tree.number(shape.get("length", ""), f"link {link_name!r}: <cylinder> length") / 2
            axis = origin[:3, 2]
            cylinders.append((origin[:3, 3] - half * axis, origin[:3, 3] + half * axis, radius, what))
        if radius <= 0:
            raise UrdfError(f"{what}: <{shape.tag}> needs a positive radius")
    capsules, used = [], set()
    for a, b, radius, what in cylinders:
        caps = []
        for end in (a, b):
            match = [k for k, (center, r) in enumerate(spheres) if k not in used
                     and abs(r - radius) <= CAP_TOLERANCE and np.linalg.norm(center - end) <= CAP_TOLERANCE]
            if not match:
                raise UrdfError(f"{what}: a <cylinder> needs a <sphere> of its radius on each end (a capsule); "
                                f"none at {np.round(end, 4).tolist()} m")
            used.add(match[0])
            caps.append(spheres[match[0]][0])
        capsules.append((caps[0], caps[1], radius))  # the sphere centres define the segment
    capsules += [(center, center, r) for k, (center, r) in enumerate(spheres) if k not in used]
    return capsules
