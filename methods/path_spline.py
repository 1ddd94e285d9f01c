"""A collision-free clamped cubic B-spline path q(u) through a joint polyline (the OMPL path).

The paper's joint spline (``methods.bspline``): uniform in u, control points ``Q`` with three
copies of each end (at rest there). The interior control points are the polyline resampled at
most ``spacing`` apart (joint-space distance), every vertex kept, so the curve follows each edge
and cuts each corner by a fraction of the spacing. Its clearance is certified along u by the
same bound as the judge's (``robots.clearance``; q''' is constant on each segment, so its bound
is exact); while it is below the threshold, the spacing is halved. The curve is then the fixed
path a time law is found for (``ompl-nlp``, ``ompl-toppra``), or the start of a coupled search.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from methods import bspline
from methods.problem import Problem

#: the first spacing gives about this many segments
FIRST_SEGMENTS = 16
#: the spacing is halved at most until the spline has this many segments
MOST_SEGMENTS = 128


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


def smooth_path(problem: Problem, waypoints: np.ndarray, threshold: float) -> SplinePath:
    """The coarsest spline through ``waypoints`` whose certified clearance is >= ``threshold``.

    Parameters
    ----------
    problem : Problem (without obstacles the first spline is returned)
    waypoints : (m, dof) rad, a collision-free polyline from q_start to q_goal
    threshold : m

    Raises
    ------
    SplineFailure
        if even MOST_SEGMENTS segments do not keep the clearance.
    """
    lengths = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    spacing = max(lengths.sum(), 1e-9) / FIRST_SEGMENTS
    while True:
        Q = control_points(waypoints, spacing)
        if problem.clearance is None:  # nothing to keep clear of
            return SplinePath(Q, None)
        coefficients = bspline.segment_coefficients(Q)  # (S, 4, dof)
        segments = len(coefficients)
        u = np.linspace(0.0, segments, 8 * segments + 1)
        third = np.max(np.abs(6 * coefficients[:, 0]), axis=0)  # |q'''| per joint, exact
        result = problem.clearance.certify(u, evaluate(coefficients, u)[:3], lambda v: evaluate(coefficients, v)[:3],
                                           third, threshold=threshold, resolution=1e-9, first_failure=True)
        if not result.stopped and result.lower_bound >= threshold:
            return SplinePath(Q, result)
        if segments >= MOST_SEGMENTS:
            raise SplineFailure(f"no B-spline of up to {MOST_SEGMENTS} segments through the path keeps "
                                f"{threshold} m of clearance (closest {result.minimum:.4g} m)")
        spacing /= 2


def control_points(waypoints: np.ndarray, spacing: float) -> np.ndarray:
    """The clamped control points of the polyline resampled at most ``spacing`` apart.

    Returns
    -------
    (n, dof) rad: q_start three times, the points on the edges (vertices included), q_goal three times
    """
    inner = []
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        pieces = max(1, int(np.ceil(np.linalg.norm(b - a) / spacing)))
        inner.append(a + np.arange(1, pieces + 1)[:, None] / pieces * (b - a))
    inner = np.concatenate(inner)[:-1]  # the goal is added three times below
    if len(inner) == 0:  # a single short edge: one point half-way
        inner = 0.5 * (waypoints[:1] + waypoints[-1:])
    return bspline.clamped_control_points(waypoints[0], waypoints[-1], inner)


def evaluate(coefficients: np.ndarray, u) -> np.ndarray:
    """(4, K, dof): q and its first three u-derivatives of the spline with ``coefficients``
    (S, 4, dof) (``bspline.segment_coefficients``) at ``u`` (K,) in [0, S]."""
    u = np.asarray(u, dtype=float)
    segment = np.clip(np.floor(u).astype(int), 0, len(coefficients) - 1)
    local = (u - segment)[:, None]
    c = coefficients[segment]  # (K, 4, dof)
    return np.stack(bspline.power_derivatives(np.moveaxis(c, 1, 0), local))
