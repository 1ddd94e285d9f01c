"""Clearance of a robot among obstacles, at configurations and certified along whole curves.

``Clearance(robot, obstacles).distances(q)`` is each capsule's smallest signed distance to the
obstacles (exact, with a cheap bounding-ball cull of pairs that cannot be the smallest).
``certify`` bounds the clearance along a curve q(s) between its samples: over half a sample step
tau from an end, joint j moves at most ``|q'_j| tau + |q''_j| tau^2/2 + third_j tau^3/6`` (with
``third`` a bound of |q'''_j| on the curve), and a point of capsule c at most ``lever[c] . that``
(``CollisionModel.lever_arms``); distance being 1-Lipschitz in that motion, the clearance between
two samples is at least the smaller end's distance less that displacement. Intervals whose bound
is below the threshold (or far below the smallest sample) are bisected until they are not, or
reach the resolution. The judge certifies a trajectory in time with it, the planners an OMPL
edge or a path in its parameter. The reasoning and measurements: ``docs/collision.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.geometry import Obstacles

#: pairs whose cheap lower bound exceeds this (and the batch's smallest distance) are not
#: computed exactly: the bound stands for them, m
NEAR_M = 0.05
#: an interval that needs a closer look is cut into this many
SPLIT = 4


@dataclass(frozen=True)
class CurveClearance:
    """What :meth:`Clearance.certify` found along a curve.

    Attributes
    ----------
    minimum : m, the smallest signed distance at a sample (attained: an upper bound of the true
        minimum over the curve)
    at : the curve parameter of that sample
    capsule : index of the capsule (collision-model order) at that sample
    obstacle : index of the obstacle (user order) at that sample
    lower_bound : m, certified: no point of the curve has a smaller clearance
    samples : number of configurations whose distances were computed
    stopped : True when ``first_failure`` ended the search at a sample below the threshold
    """

    minimum: float
    at: float
    capsule: int
    obstacle: int
    lower_bound: float
    samples: int
    stopped: bool = False


class Clearance:
    """A robot's collision model among obstacles.

    Parameters
    ----------
    robot : Robot with a ``collision`` model
    obstacles : iterable of ``robots.geometry.Box`` / ``Sphere`` (base frame), at least one
    """

    def __init__(self, robot, obstacles):
        if robot.collision is None:
            raise ValueError(f"robot {robot.name!r} has no collision model: it cannot be checked against obstacles")
        self.chain = robot.chain
        self.model = robot.collision
        self.obstacles = obstacles if isinstance(obstacles, Obstacles) else Obstacles(tuple(obstacles))
        if not len(self.obstacles):
            raise ValueError("no obstacles")
        self.lever = self.model.lever_arms(self.chain)  # (C, dof) m
        self._reach = np.linalg.norm(self.model.b - self.model.a, axis=1) / 2

    def distances(self, q, exact_below: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
        """Each capsule's smallest signed distance to the obstacles.

        Exact where it is below ``NEAR_M`` (or is the batch's smallest); elsewhere a lower bound,
        as it is for every pair whose bounding-ball bound exceeds ``exact_below`` (m).

        Parameters
        ----------
        q : (N, dof) rad
        exact_below : m

        Returns
        -------
        distance : (N, C) m
        obstacle : (N, C) int, the packed index of the nearest obstacle (``Obstacles.order``)
        """
        a, b = self.model.segments(self.chain, q)
        lower, upper = self.obstacles.bounds(0.5 * (a + b), self._reach, self.model.radius)
        # exact where a pair can be its capsule's nearest and is near enough to matter; elsewhere
        # the lower bound, which is then above the smallest distance of the batch (exact) and
        # above NEAR_M
        cutoff = min(max(float(upper.min()), NEAR_M), exact_below)
        wanted = (lower <= upper.min(axis=-1, keepdims=True)) & (lower <= cutoff)
        exact = self.obstacles.distances_between(a, b, self.model.radius, wanted)  # (N, C, K)
        distance = np.where(wanted, exact, lower)
        nearest = distance.argmin(axis=-1)
        return np.take_along_axis(distance, nearest[..., None], axis=-1)[..., 0], nearest

    def minimum(self, q) -> np.ndarray:
        """(N,) m, the smallest signed distance of any capsule to any obstacle."""
        return self.distances(q)[0].min(axis=1)

    def certify(self, parameters, values, evaluate, third, *, threshold: float = 0.0,
                tolerance: float = np.inf, relative_tolerance: float = 0.0, resolution: float = 0.0,
                stride: int = 1, first_failure: bool = False, exact_below: float = np.inf) -> CurveClearance:
        """The clearance along a curve, certified between samples (see the module docstring).

        Parameters
        ----------
        parameters : (M,) increasing curve parameters (time, or a path parameter), M >= 1
        values : (3, M, dof) q, dq/ds, d2q/ds2 at ``parameters``
        evaluate : callable (K,) parameters -> (3, K, dof) the same, anywhere on the curve
        third : (dof,) a bound of |d3q/ds3| on the whole curve
        threshold : m, the clearance to certify
        tolerance, relative_tolerance : refine until the smallest sample is within
            max(tolerance, relative_tolerance x |smallest sample|) of the true minimum, m
        resolution : intervals no wider than this are not split (their bound is what it is)
        stride : start from every ``stride``-th of ``parameters`` (and the last); the others
            are used, without calling ``evaluate``, as the bisection reaches them
        first_failure : stop at the first sample below ``threshold``
        exact_below : distances whose cheap bound exceeds this are not computed exactly
            (:meth:`distances`): where only ``threshold`` matters, not the minimum, m

        Returns
        -------
        CurveClearance
        """
        parameters = np.asarray(parameters, dtype=float)
        third = np.asarray(third, dtype=float)
        start = np.unique(np.concatenate([np.arange(0, len(parameters), max(int(stride), 1)), [len(parameters) - 1]]))
        points = _Points(self, parameters[start], values[:, start], exact_below)
        lo, hi = np.arange(len(start) - 1), np.arange(1, len(start))  # point numbers of each interval
        index_lo, index_hi = start[:-1], start[1:]  # their indices into `parameters`, -1 off them
        dropped = np.inf
        while True:
            minimum = points.distance.min()
            if first_failure and minimum < threshold:
                return points.result(dropped, stopped=True)
            if not len(lo):
                return points.result(dropped)
            bound = self._interval_bounds(points, lo, hi, third)
            need = ((bound < minimum - max(tolerance, relative_tolerance * abs(minimum)))
                    | ((minimum >= threshold) & (bound < threshold)))
            final = ~need | (points.parameter[hi] - points.parameter[lo] <= resolution)
            if final.any():
                dropped = min(dropped, float(bound[final].min()))
            keep = ~final
            lo, hi, index_lo, index_hi = lo[keep], hi[keep], index_lo[keep], index_hi[keep]
            if len(lo):
                lo, hi, index_lo, index_hi = self._split(points, parameters, values, evaluate, lo, hi,
                                                         index_lo, index_hi)

    def _split(self, points, parameters, values, evaluate, lo, hi, index_lo, index_hi):
        """Cut each interval into SPLIT: at given samples where SPLIT - 1 of them lie inside, else
        at new parameters (evaluated)."""
        fractions = np.arange(1, SPLIT) / SPLIT
        known = (index_lo >= 0) & (index_hi - index_lo >= SPLIT)
        inner_index = np.where(known[:, None], index_lo[:, None] + ((index_hi - index_lo)[:, None] * np.arange(1, SPLIT)) // SPLIT, -1)
        inner = np.where(known[:, None], parameters[np.maximum(inner_index, 0)],
                         points.parameter[lo][:, None] + fractions * (points.parameter[hi] - points.parameter[lo])[:, None])
        inner_values = np.empty((3,) + inner.shape + (len(self.chain.joints),))
        inner_values[:, known] = values[:, inner_index[known]]
        if (~known).any():
            inner_values[:, ~known] = evaluate(inner[~known].ravel()).reshape((3, -1, SPLIT - 1, inner_values.shape[-1]))
        new = points.add(inner.ravel(), inner_values.reshape(3, -1, inner_values.shape[-1])).reshape(inner.shape)
        ends = np.concatenate([lo[:, None], new, hi[:, None]], axis=1)  # (I, SPLIT + 1) point numbers
        indices = np.concatenate([index_lo[:, None], inner_index, np.where(known, index_hi, -1)[:, None]], axis=1)
        return ends[:, :-1].ravel(), ends[:, 1:].ravel(), indices[:, :-1].ravel(), indices[:, 1:].ravel()

    def _interval_bounds(self, points: _Points, lo: np.ndarray, hi: np.ndarray, third: np.ndarray) -> np.ndarray:
        """(I,) m: certified lower bounds of the clearance on the intervals between points lo and hi."""
        tau = (0.5 * (points.parameter[hi] - points.parameter[lo]))[:, None]
        bounds = []
        for end in (lo, hi):
            travel = (points.speed[end] * tau + points.curvature[end] * tau**2 / 2 + third * tau**3 / 6)  # (I, dof)
            bounds.append(np.min(points.distance[end] - np.einsum("ij,cj->ic", travel, self.lever), axis=1))
        return np.minimum(*bounds)


class _Points:
    """The samples a certification has computed: parameters, |q'|, |q''| and distances."""

    def __init__(self, clearance: Clearance, parameter: np.ndarray, values: np.ndarray, exact_below: float):
        self.clearance = clearance
        self.exact_below = exact_below
        self.parameter = np.empty(0)
        self.speed = np.empty((0, values.shape[-1]))
        self.curvature = np.empty((0, values.shape[-1]))
        self.distance = np.empty((0, len(clearance.model)))
        self.nearest = np.empty((0, len(clearance.model)), dtype=int)
        self.add(parameter, values)

    def add(self, parameter: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Append samples; returns their point numbers."""
        distance, nearest = self.clearance.distances(values[0], self.exact_below)
        first = len(self.parameter)
        self.parameter = np.concatenate([self.parameter, parameter])
        self.speed = np.concatenate([self.speed, np.abs(values[1])])
        self.curvature = np.concatenate([self.curvature, np.abs(values[2])])
        self.distance = np.concatenate([self.distance, distance])
        self.nearest = np.concatenate([self.nearest, nearest])
        return np.arange(first, len(self.parameter))

    def result(self, dropped: float, stopped: bool = False) -> CurveClearance:
        point, capsule = np.unravel_index(np.argmin(self.distance), self.distance.shape)
        minimum = float(self.distance[point, capsule])
        packed = int(self.nearest[point, capsule])
        return CurveClearance(minimum, float(self.parameter[point]), int(capsule),
                              int(self.clearance.obstacles.order[packed]), min(dropped, minimum),
                              len(self.parameter), stopped)
