"""TOPP-RA: the time-optimal velocity- and acceleration-limited timing of one fixed joint path.

TOPP-RA (Pham & Pham 2018, the ``toppra`` package) finds the fastest timing ``s(t)`` of a given
geometric path ``q(s)`` under joint velocity and acceleration limits, and torque limits where the
problem has them (toppra's ``JointTorqueConstraint`` on the problem's inverse dynamics,
:mod:`methods.toppra_torque`). It has no jerk limit, so this planner ignores the problem's jerk
limit and the judge rejects it for jerk; its result is the velocity/acceleration(/torque)
reference on that path.

The timing is TOPP-RA's constant-acceleration parametrisation (``ParametrizeConstAccel``),
evaluated analytically by :class:`TimedPath` (with the jerk, which toppra's class does not
give). Paths (option ``path``): ``"line"`` (the straight joint line), ``"bspline-uniform"``
(the geometry of ``bspline-uniform``, which is that same line) or a list of waypoints (the
not-a-knot cubic spline through them, parametrised by joint-space chord length).

Usage: ``ToppraPlanner(path="line").plan(problem)``. Why the parametrisation and the paths are
what they are: ``docs/methods.md#toppra``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from methods import bspline
from methods.options import build_options, check_ranges
from methods.plan import Plan, PlanStatus
from methods.problem import Problem
from methods.trajectory import PiecewisePolynomial

#: put into every Plan's stats: what this row is and is not
NOTE = "ignores the jerk limit (TOPP-RA has velocity and acceleration limits only)"

_NAMED_PATHS = ("line", "bspline-uniform")

#: segments of the "bspline-uniform" path (the paper's 7; 10 control points, 4 of them free)
_UNIFORM_SEGMENTS = 7

#: samples per segment of the "bspline-uniform" path (u = 0 excluded, u = 1 included)
_BSPLINE_SAMPLES = 8

#: waypoints must start and end at the problem's q_start / q_goal within this, rad
_ENDPOINT_TOLERANCE = 1e-9


#: TOPP-RA's grid intervals: one small LP per grid point, twice; 100,000 is 1,000 times the default
GRIDPOINTS = (1, 100_000)


@dataclass(frozen=True)
class ToppraOptions:
    """Options of :class:`ToppraPlanner`.

    Attributes
    ----------
    path : "line" (default), "bspline-uniform", or a list of waypoints (each a list of dof
        angles, rad; the first q_start, the last q_goal)
    gridpoints : number of grid intervals spread uniformly over the path parameter (the path's
        own knots are added to the grid)
    """

    path: str | list = "line"
    gridpoints: int = 100


class ToppraPlanner:
    """Time-optimal timing of a fixed path under velocity and acceleration limits (TOPP-RA)."""

    name = "toppra"
    stochastic = False
    Options = ToppraOptions

    def __init__(self, **options):
        self.options = build_options(ToppraOptions, options)
        path = self.options.path
        if isinstance(path, str) and path not in _NAMED_PATHS:
            raise ValueError(f"option 'path': expected {' or '.join(map(repr, _NAMED_PATHS))} or a list "
                             f"of waypoints, got {path!r}")
        if not isinstance(path, str):
            _waypoint_array(path)
        check_ranges(self.options, {"gridpoints": GRIDPOINTS})

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        # imported here: toppra imports matplotlib.pyplot and scipy.interpolate (~1.5 s), which
        # every `import methods` would otherwise pay
        import toppra.algorithm
        import toppra.constraint

        start = time.perf_counter()
        path = self.geometric_path(problem)
        grid = path_grid(path, self.options.gridpoints)
        constraints = [toppra.constraint.JointVelocityConstraint(problem.velocity),
                       toppra.constraint.JointAccelerationConstraint(problem.acceleration)]
        if problem.torque is not None:
            from methods.toppra_torque import BatchedJointTorqueConstraint

            constraints.append(BatchedJointTorqueConstraint(problem.inverse_dynamics(), problem.torque))
        algorithm = toppra.algorithm.TOPPRA(constraints, ToppraPath(path), gridpoints=grid)
        algorithm.compute_parameterization(0.0, 0.0)
        data = algorithm.problem_data
        stats = {"note": NOTE, "path": self._path_name, "gridpoints": len(grid) - 1,
                 "return_code": data.return_code.name, "torque_limits": problem.torque is not None}
        if data.return_code != toppra.algorithm.ParameterizationReturnCode.Ok:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats,
                        f"TOPP-RA failed: {data.return_code.value}")
        trajectory = TimedPath(path, grid, data.sd_vec)
        if not np.isfinite(trajectory.duration):
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats,
                        "TOPP-RA returned a timing of infinite duration (path velocity zero on an interval)")
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats, NOTE)

    @property
    def _path_name(self) -> str:
        return self.options.path if isinstance(self.options.path, str) else "waypoints"

    def geometric_path(self, problem: Problem) -> PiecewisePolynomial:
        """The path ``q(s)`` this planner times, as a piecewise polynomial in ``s``.

        Raises
        ------
        ValueError
            if the waypoints do not have ``problem.dof`` angles each or do not start at
            ``q_start`` and end at ``q_goal``.
        """
        if self.options.path == "line":
            return PiecewisePolynomial([0.0, 1.0], [[problem.q_start, problem.displacement]])
        if self.options.path == "bspline-uniform":
            return _waypoint_spline(problem, _uniform_bspline_waypoints(problem))
        return _waypoint_spline(problem, _waypoint_array(self.options.path))


def _uniform_bspline_waypoints(problem: Problem) -> np.ndarray:
    """Points of the clamped cubic B-spline path with uniformly spaced interior ratios.

    Returns
    -------
    (1 + segments * _BSPLINE_SAMPLES, dof) rad, from q_start to q_goal
    """
    free = _UNIFORM_SEGMENTS - 3
    ratios = bspline.uniform_ratios(free)
    interior = problem.q_start + ratios[:, None] * problem.displacement
    Q = bspline.clamped_control_points(problem.q_start, problem.q_goal, interior)
    power = bspline.segment_coefficients(Q)  # (segments, 4, dof), rows u^3, u^2, u, 1
    u = np.linspace(0.0, 1.0, _BSPLINE_SAMPLES + 1)[1:]
    points = np.einsum("mr,srd->smd", u[:, None] ** np.arange(3, -1, -1), power).reshape(-1, problem.dof)
    return np.vstack([problem.q_start, points])


def _waypoint_array(waypoints) -> np.ndarray:
    """``waypoints`` as a finite (m, dof) float array with m >= 2 and no repeated neighbours."""
    try:
        array = np.asarray(waypoints, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"option 'path': waypoints must be a list of equally long lists of numbers, "
                         f"got {waypoints!r}") from None
    if array.ndim != 2 or len(array) < 2 or not np.all(np.isfinite(array)):
        raise ValueError(f"option 'path': expected at least 2 waypoints of finite angles, got {waypoints!r}")
    if np.any(np.all(np.diff(array, axis=0) == 0, axis=1)):
        raise ValueError("option 'path': two consecutive waypoints are equal")
    return array


def _waypoint_spline(problem: Problem, waypoints: np.ndarray) -> PiecewisePolynomial:
    """The not-a-knot cubic spline through ``waypoints`` (m, dof) rad, by chord length (rad)."""
    if waypoints.shape[1] != problem.dof:
        raise ValueError(f"option 'path': waypoints have {waypoints.shape[1]} angles, the robot has {problem.dof} joints")
    for name, index, target in (("first", 0, problem.q_start), ("last", -1, problem.q_goal)):
        if np.max(np.abs(waypoints[index] - target)) > _ENDPOINT_TOLERANCE:
            raise ValueError(f"option 'path': the {name} waypoint must be the problem's "
                             f"{'q_start' if index == 0 else 'q_goal'} {target.tolist()}")
    from scipy.interpolate import CubicSpline  # here for the import time, see ToppraPlanner.plan

    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    spline = CubicSpline(chord, waypoints, bc_type="not-a-knot")
    return PiecewisePolynomial(spline.x, np.transpose(spline.c[::-1], (1, 0, 2)))


def path_grid(path: PiecewisePolynomial, intervals: int) -> np.ndarray:
    """``intervals`` uniform grid intervals over the path parameter, plus the path's knots.

    Returns
    -------
    (K+1,) strictly increasing path parameters from 0 to ``path.duration``
    """
    grid = np.union1d(np.linspace(0.0, path.duration, intervals + 1), path.breakpoints)
    distinct = np.concatenate([np.diff(grid) > 1e-9 * path.duration, [True]])  # of near twins keep the later
    return grid[distinct]


class ToppraPath:
    """A :class:`PiecewisePolynomial` in the path parameter as toppra's geometric path (the
    interface of ``toppra.interpolator.AbstractGeometricPath``: ``path(s, order)``, ``dof``,
    ``path_interval``; toppra only calls these)."""

    def __init__(self, path: PiecewisePolynomial):
        self._path = path

    def __call__(self, path_positions, order: int = 0):
        s = np.atleast_1d(np.asarray(path_positions, dtype=float))
        value = self._path.evaluate(s)[order]
        return value[0] if np.ndim(path_positions) == 0 else value

    @property
    def dof(self) -> int:
        return self._path.dof

    @property
    def path_interval(self) -> np.ndarray:
        return np.array([0.0, self._path.duration])


class TimedPath:
    """A path ``q(s)`` timed with a piecewise-constant path acceleration (Trajectory protocol).

    On grid interval i the path velocity goes linearly from ``path_velocity[i]`` to
    ``path_velocity[i+1]``, so ``s''`` is constant there and the interval lasts
    ``2 (s[i+1] - s[i]) / (sd[i] + sd[i+1])``. Then ``qd = q' s'``,
    ``qdd = q'' s'^2 + q' s''`` and ``qddd = q''' s'^3 + 3 q'' s' s''`` (``s''' = 0`` inside an
    interval; on the straight line ``qddd = 0``). Breakpoints are the grid switch times.

    Parameters
    ----------
    path : PiecewisePolynomial, q(s) rad with its derivatives in s
    gridpoints : (K+1,) path parameters, strictly increasing
    path_velocity : (K+1,) ds/dt at the grid points, >= 0
    """

    def __init__(self, path: PiecewisePolynomial, gridpoints, path_velocity):
        self._path = path
        self._s = np.asarray(gridpoints, dtype=float)
        self._sd = np.asarray(path_velocity, dtype=float)
        ds = np.diff(self._s)
        with np.errstate(divide="ignore"):
            self._times = np.concatenate([[0.0], np.cumsum(2.0 * ds / (self._sd[:-1] + self._sd[1:]))])
        self._sdd = (self._sd[1:] ** 2 - self._sd[:-1] ** 2) / (2.0 * ds)
        self.duration = float(self._times[-1])
        self.breakpoints = self._times[1:-1].copy()

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(self._times, t, side="right") - 1, 0, len(self._sdd) - 1)
        dt = t - self._times[i]
        sdd = self._sdd[i]
        sd = self._sd[i] + sdd * dt
        s = np.clip(self._s[i] + self._sd[i] * dt + 0.5 * sdd * dt**2, self._s[0], self._s[-1])
        q, q1, q2, q3 = self._path.evaluate(s)
        sd, sdd = sd[:, None], sdd[:, None]
        return q, q1 * sd, q2 * sd**2 + q1 * sdd, q3 * sd**3 + 3.0 * q2 * sd * sdd
