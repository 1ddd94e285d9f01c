"""Obstacles (boxes and spheres) and exact signed distances from capsules to them, vectorised.

A capsule is a segment ``a``-``b`` swept by a ball of ``radius`` (a sphere is a capsule with
``a = b``). Signed distances follow Drake's convention: the distance between the shapes when
they are apart, minus the penetration depth (the shortest translation that separates them) when
they overlap. Both are exact: a segment's distance to a box minimises a convex piecewise
quadratic in closed form, and its penetration depth is the smallest overlap over the face
normals of box ⊕ segment (the box's axes and ``axis_i x (b - a)``). Why exact, and how it
compares with Drake: ``docs/collision.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: below this |axis x segment| a cross-product axis is skipped (the segment is parallel to a box axis)
_PARALLEL = 1e-12


@dataclass(frozen=True)
class Box:
    """An obstacle box.

    Attributes
    ----------
    size : (3,) full side lengths along its own x, y, z, m (positive)
    pose : (4, 4) its frame in the robot's base frame (centre at the origin)
    name : how reasons and reports call it
    """

    size: np.ndarray
    pose: np.ndarray
    name: str = "box"

    def __post_init__(self):
        size = np.array(self.size, dtype=float)
        pose = np.array(self.pose, dtype=float)
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise ValueError(f"box: size must be 3 positive side lengths (m), got {self.size!r}")
        if pose.shape != (4, 4) or not np.all(np.isfinite(pose)):
            raise ValueError("box: pose must be a finite (4, 4) transform")
        for name, value in (("size", size), ("pose", pose)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def half(self) -> np.ndarray:
        """(3,) half side lengths, m."""
        return self.size / 2

    def describe(self) -> str:
        x, y, z = self.pose[:3, 3]
        return f"box {self.size[0]:.3g} x {self.size[1]:.3g} x {self.size[2]:.3g} m at ({x:.3g}, {y:.3g}, {z:.3g}) m"


@dataclass(frozen=True)
class Sphere:
    """An obstacle sphere.

    Attributes
    ----------
    radius : m, positive
    center : (3,) in the robot's base frame, m
    name : how reasons and reports call it
    """

    radius: float
    center: np.ndarray
    name: str = "sphere"

    def __post_init__(self):
        center = np.array(self.center, dtype=float)
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise ValueError(f"sphere: radius must be positive (m), got {self.radius!r}")
        if center.shape != (3,) or not np.all(np.isfinite(center)):
            raise ValueError(f"sphere: center must be 3 finite numbers (m), got {self.center!r}")
        center.setflags(write=False)
        object.__setattr__(self, "radius", float(self.radius))
        object.__setattr__(self, "center", center)

    def describe(self) -> str:
        x, y, z = self.center
        return f"sphere r = {self.radius:.3g} m at ({x:.3g}, {y:.3g}, {z:.3g}) m"


@dataclass(frozen=True)
class Obstacles:
    """Obstacles packed for vectorised distance queries, boxes first, then spheres.

    Attributes
    ----------
    items : tuple of Box and Sphere in the user's order
    order : (K,) index into ``items`` of packed obstacle k (boxes first)
    """

    items: tuple
    order: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        items = tuple(self.items)
        for item in items:
            if not isinstance(item, (Box, Sphere)):
                raise ValueError(f"obstacles: expected Box or Sphere, got {type(item).__name__}")
        boxes = [k for k, item in enumerate(items) if isinstance(item, Box)]
        spheres = [k for k, item in enumerate(items) if isinstance(item, Sphere)]
        object.__setattr__(self, "items", items)
        object.__setattr__(self, "order", np.array(boxes + spheres, dtype=int))
        box_items = [items[k] for k in boxes]
        rotation = np.array([b.pose[:3, :3] for b in box_items]).reshape(-1, 3, 3)
        object.__setattr__(self, "_box_rotation_t", np.swapaxes(rotation, 1, 2).copy())
        object.__setattr__(self, "_box_center", np.array([b.pose[:3, 3] for b in box_items]).reshape(-1, 3))
        object.__setattr__(self, "_box_half", np.array([b.half for b in box_items]).reshape(-1, 3))
        # a point p in box k's frame: R_k^T p - offset_k, (B, 3)
        object.__setattr__(self, "_box_offset", np.einsum("kji,kj->ki", rotation, self._box_center))
        object.__setattr__(self, "_sphere_center",
                           np.array([items[k].center for k in spheres]).reshape(-1, 3))
        object.__setattr__(self, "_sphere_radius", np.array([items[k].radius for k in spheres]))

    def __len__(self) -> int:
        return len(self.items)

    @property
    def boxes(self) -> int:
        return len(self._box_half)

    def name(self, packed: int) -> str:
        """The name of packed obstacle ``packed``."""
        return self.items[self.order[packed]].name

    def distances(self, a: np.ndarray, b: np.ndarray, radius: np.ndarray) -> np.ndarray:
        """Signed distances of capsules to every obstacle, exact.

        Parameters
        ----------
        a, b : (..., C, 3) segment ends, m, base frame
        radius : (C,) m

        Returns
        -------
        (..., C, K) m, packed obstacle order (:attr:`order`)
        """
        return self.distances_between(a, b, radius, np.ones(a.shape[:-1] + (len(self),), dtype=bool))

    def distances_between(self, a, b, radius, wanted: np.ndarray) -> np.ndarray:
        """:meth:`distances` computed only where ``wanted`` (..., C, K) is True, +inf elsewhere."""
        out = np.full(wanted.shape, np.inf)
        nb = self.boxes
        if nb:
            index = np.nonzero(wanted[..., :nb])
            if index[0].size:
                k = index[-1]
                capsule = index[:-1]
                center, rotation_t = self._box_center[k], self._box_rotation_t[k]
                a_box = np.einsum("mij,mj->mi", rotation_t, a[capsule] - center)
                b_box = np.einsum("mij,mj->mi", rotation_t, b[capsule] - center)
                out[index] = segment_box(a_box, b_box, self._box_half[k]) - radius[index[-2]]
        if len(self) > nb:
            index = np.nonzero(wanted[..., nb:])
            if index[0].size:
                k = index[-1]
                capsule = index[:-1]
                gap = segment_point(a[capsule], b[capsule], self._sphere_center[k])
                out[index[:-1] + (k + nb,)] = gap - radius[index[-2]] - self._sphere_radius[k]
        return out

    def bounds(self, center: np.ndarray, reach: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cheap lower and upper bounds of the capsules' signed distances to every obstacle.

        Parameters
        ----------
        center : (..., C, 3) segment midpoints, m
        reach : (C,) half segment lengths, m: a ball of that radius about the midpoint holds the
            segment (lower bound); the midpoint itself is a point of it (upper bound)
        radius : (C,) m

        Returns
        -------
        lower, upper : (..., C, K) m, packed obstacle order
        """
        shape = center.shape[:-1]
        point = center.reshape(-1, 3)
        parts = []
        x, y, z = point[:, :1], point[:, 1:2], point[:, 2:]  # (M, 1) each: (M, K) results below
        if self.boxes:  # every point in every box's frame, coordinate by coordinate (a reduction
            # over an axis of length 3 is slow in NumPy)
            R, offset, half = self._box_rotation_t, self._box_offset, self._box_half
            local = [x * R[:, i, 0] + y * R[:, i, 1] + z * R[:, i, 2] - offset[:, i] for i in range(3)]
            excess = [np.abs(local[i]) - half[:, i] for i in range(3)]
            outside = np.sqrt(sum(np.maximum(e, 0.0) ** 2 for e in excess))
            parts.append(outside + np.minimum(np.maximum(np.maximum(excess[0], excess[1]), excess[2]), 0.0))
        if len(self) > self.boxes:
            c = self._sphere_center
            parts.append(np.sqrt((x - c[:, 0]) ** 2 + (y - c[:, 1]) ** 2 + (z - c[:, 2]) ** 2) - self._sphere_radius)
        upper = (parts[0] if len(parts) == 1 else np.concatenate(parts, axis=-1)).reshape(shape + (len(self),))
        upper = upper - radius[:, None]
        return upper - reach[:, None], upper


def box_point(p: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of points ``p`` (..., 3) in a box's frame to the box of ``half`` sides."""
    q = np.abs(p) - half
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=-1)
    inside = np.minimum(np.max(q, axis=-1), 0.0)
    return outside + inside


def segment_point(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` to segments ``a``-``b``, all (..., 3) m -> (...)."""
    d = b - a
    length_sq = np.einsum("...i,...i->...", d, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(length_sq > 0, np.einsum("...i,...i->...", p - a, d) / length_sq, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.linalg.norm(a + s[..., None] * d - p, axis=-1)


def segment_box(a: np.ndarray, b: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Signed distance of segments ``a``-``b`` to the box ``|x_i| <= half_i`` (its own frame).

    Parameters
    ----------
    a, b : (M, 3) m, in the box's frame
    half : (M, 3) or (3,) m

    Returns
    -------
    (M,) m: the distance when apart, minus the penetration depth when the segment meets the box
    """
    d = b - a
    half = np.broadcast_to(half, a.shape)
    # the squared distance to the box is convex and piecewise quadratic in the segment
    # parameter, with pieces ending where a coordinate crosses a face plane
    with np.errstate(divide="ignore", invalid="ignore"):
        crossings = np.concatenate([(-half - a) / d, (half - a) / d], axis=-1)
    crossings = np.clip(np.where(np.isfinite(crossings), crossings, 0.0), 0.0, 1.0)
    knots = np.sort(np.concatenate([np.zeros((len(a), 1)), crossings, np.ones((len(a), 1))], axis=-1), axis=-1)
    low, high = knots[:, :-1], knots[:, 1:]  # (M, 7)
    middle = a[:, None, :] + (0.5 * (low + high))[..., None] * d[:, None, :]  # (M, 7, 3)
    face = np.where(middle > 0, half[:, None, :], -half[:, None, :])
    active = np.abs(middle) > half[:, None, :]  # coordinates outside the slab on this piece
    c0 = np.where(active, a[:, None, :] - face, 0.0)
    c1 = np.where(active, d[:, None, :], 0.0)
    quadratic = np.einsum("mpi,mpi->mp", c1, c1)
    linear = np.einsum("mpi,mpi->mp", c0, c1)
    with np.errstate(divide="ignore", invalid="ignore"):
        best = np.where(quadratic > 0, -linear / quadratic, low)
    best = np.clip(best, low, high)
    excess = c0 + best[..., None] * c1
    distance = np.sqrt(np.min(np.einsum("mpi,mpi->mp", excess, excess), axis=-1))
    meets = distance == 0
    if meets.any():
        distance[meets] = -segment_box_depth(a[meets], b[meets], half[meets])
    return distance


def segment_box_depth(a: np.ndarray, b: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Penetration depth of segments meeting a box (its own frame), (M, 3) -> (M,) m.

    The smallest overlap of box and segment along the face normals of their Minkowski
    difference: the three box axes and ``e_i x (b - a)``.
    """
    d = b - a
    center = 0.5 * (a + b)
    overlaps = [half + 0.5 * np.abs(d) - np.abs(center)]  # (M, 3) along the box axes
    for i in range(3):
        normal = np.cross(np.eye(3)[i], d)  # (M, 3), orthogonal to the segment
        norm = np.linalg.norm(normal, axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            overlap = (np.abs(normal) * half).sum(-1) - np.abs(np.einsum("mi,mi->m", normal, center))
            overlap = np.where(norm > _PARALLEL, overlap / norm, np.inf)
        overlaps.append(overlap[:, None])
    return np.min(np.concatenate(overlaps, axis=-1), axis=-1)
