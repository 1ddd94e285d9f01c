"""A collision-free clamped cubic B-spline path q(u) through a joint polyline (the OMPL path).

The paper's joint spline (``methods.bspline``): uniform in u, control points ``Q`` with three
copies of each end (at rest there). The interior control points lie on the polyline: every
inner vertex, and on each edge points shared out by the edges' lengths, cos-spaced (closer
towards both ends of the edge), so the curve follows each edge and cuts each corner by a small
fraction of the spacing there. Its clearance is certified along u by the same bound as the
judge's (``robots.clearance``; the third u-derivative is constant on each segment, so its bound
is exact); while it is below the threshold, the segment count doubles. The curve is then the
fixed path a time law is found for (``ompl-nlp``, ``ompl-toppra``), or the start of a coupled
search (``bspline-nlp`` with ``init = "ompl"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from methods import bspline
from methods.problem import Problem

#: the segment count tried first by default
FIRST_SEGMENTS = 20
#: the segment count doubles at most up to this
MOST_SEGMENTS = 160


class SplineFailure(Exception):
    """No spline through the polyline kept the clearance; the message says why."""


@dataclass(frozen=True)
class SplinePath:
    """A clamped cubic B-spline in joint space.

    Attributes
    ----------
    control_points : (n, dof) rad, three copies of q_start first and of q_goal last
    clearance : robots.clearance.CurveClearance along the curve (parameter u in [0, n - 3]); None
        without obstacles
    """

    control_points: np.ndarray
    clearance: object

    @property
    def segments(self) -> int:
        return len(self.control_points) - 3

    def evaluate(self, u) -> np.ndarray:
        """(3, K, dof): q, dq/du, d2q/du2 at ``u`` (K,) in [0, segments]."""
        return evaluate(bspline.segment_coefficients(self.control_points), u)[:3]

    def points(self, per_segment: int) -> np.ndarray:
        """(segments * per_segment + 1, dof) rad: q at u = 0, 1/per_segment, ..., segments."""
        return self.evaluate(np.linspace(0.0, self.segments, self.segments * per_segment + 1))[0]


def smooth_path(problem: Problem, waypoints: np.ndarray, threshold: float, segments: int = FIRST_SEGMENTS,
                most: int = MOST_SEGMENTS) -> SplinePath:
    """The spline of ``segments`` segments through ``waypoints`` (or 2, 4, ... times as many, up to
    ``most``) whose certified clearance is >= ``threshold``.

    Parameters
    ----------
    problem : Problem (without obstacles the first spline is returned)
    waypoints : (m, dof) rad, a collision-free polyline from q_start to q_goal
    threshold : m
    segments : the first segment count tried (raised to m + 2 where the polyline has more
        vertices: every vertex is a control point)

    Raises
    ------
    SplineFailure
        if no segment count up to ``most`` keeps the clearance.
    """
    segments = max(segments, len(waypoints) + 2, 4)
    while True:
        Q = control_points(waypoints, segments)
        if problem.clearance is None:  # nothing to keep clear of
            return SplinePath(Q, None)
        result = certified_clearance(problem, Q, threshold)
        if not result.stopped and result.lower_bound >= threshold:
            return SplinePath(Q, result)
        if 2 * segments > most:
            raise SplineFailure(f"no B-spline of up to {most} segments through the path keeps "
                                f"{threshold} m of clearance (closest {result.minimum:.4g} m)")
        segments *= 2


def certified_clearance(problem: Problem, Q: np.ndarray, threshold: float):
    """The clearance along the B-spline path with control points ``Q`` (n, dof), certified between
    its samples (8 per segment to start with) until it is known to be >= ``threshold`` or a
    sample is below it (``robots.clearance.CurveClearance``, parameter u in [0, n - 3])."""
    coefficients = bspline.segment_coefficients(Q)  # (S, 4, dof)
    segments = len(coefficients)
    u = np.linspace(0.0, segments, 8 * segments + 1)
    third = np.max(np.abs(6 * coefficients[:, 0]), axis=0)  # the third u-derivative per joint, exact
    return problem.clearance.certify(u, evaluate(coefficients, u)[:3], lambda v: evaluate(coefficients, v)[:3],
                                     third, threshold=threshold, resolution=1e-9, first_failure=True)


def control_points(waypoints: np.ndarray, segments: int) -> np.ndarray:
    """The clamped control points of ``segments`` segments on the polyline ``waypoints``.

    The ``segments - 3`` interior points are the inner vertices and points on the edges, shared
    out in proportion to the edges' lengths (the largest remainders get the ones left over),
    cos-spaced along each edge.

    Returns
    -------
    (segments + 3, dof) rad: q_start three times, the interior points, q_goal three times
    """
    lengths = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    edges = len(lengths)
    spare = segments - 3 - (edges - 1)  # points besides the inner vertices
    ideal = spare * lengths / max(lengths.sum(), 1e-300)
    share = np.floor(ideal).astype(int)
    share[np.argsort(share - ideal)[:spare - share.sum()]] += 1
    inner = []
    for k, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:])):
        fractions = 0.5 - 0.5 * np.cos(np.pi * np.arange(1, share[k] + 1) / (share[k] + 1))
        inner.append(a + fractions[:, None] * (b - a))
        if k < edges - 1:
            inner.append(b[None])
    return bspline.clamped_control_points(waypoints[0], waypoints[-1], np.concatenate(inner))


def evaluate(coefficients: np.ndarray, u) -> np.ndarray:
    """(4, K, dof): q and its first three u-derivatives of the spline with ``coefficients``
    (S, 4, dof) (``bspline.segment_coefficients``) at ``u`` (K,) in [0, S]."""
    u = np.asarray(u, dtype=float)
    segment = np.clip(np.floor(u).astype(int), 0, len(coefficients) - 1)
    local = (u - segment)[:, None]
    c = coefficients[segment]  # (K, 4, dof)
    return np.stack(bspline.power_derivatives(np.moveaxis(c, 1, 0), local))
