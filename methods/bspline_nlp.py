"""bspline-nlp: the optimum of the GA's own parametrisation, by CasADi + IPOPT.

The decision variables are exactly those of ``bspline-ga`` (:mod:`methods.bspline_ga`): a
clamped (rest-to-rest) uniform cubic B-spline with ``segments`` segments whose interior control
points are ratios of the way from start to goal (shared by every joint, or per joint with
``per_joint``), and the positive increments of its time control points. The NLP minimises the
duration subject to the velocity, acceleration and jerk limits (times ``1 - margin``) at
``samples`` u per segment, both sides of every knot included.

It solves in two phases from a uniform guess (a common time step, then every increment free,
started from a tilted phase-1 optimum), or from the GA's solution of the same seed with
``init="ga"``. The CasADi problem is built once per shape (dof, segments, samples, per_joint)
and cached; the problem data are its parameters.

Usage: ``BsplineNlpPlanner(segments=10).plan(problem)``; every option is a field of
:class:`BsplineNlpOptions`. The formulation, the strategy and the measurements behind it:
``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Literal

import casadi
import numpy as np

from methods import bspline
from methods.bspline_ga import SEGMENTS as GA_SEGMENTS
from methods.bspline_ga import BSplineGAPlanner
from methods.options import build_options
from methods.plan import Plan, PlanStatus
from methods.problem import Problem

#: lower bound of every time-control-point increment, s (keeps dt/du > 0 strictly)
MIN_INCREMENT_S = 1e-3

#: relative tilt of the phase-1 time law before phase 2 (first increment -TILT, last +TILT)
TILT = 0.02

#: the initial guess sits this factor slower than the sampled limits allow (a strictly interior start)
_GUESS_SLACK = 1.05

#: IPOPT settings of phase 2: start at the given point and multipliers, with a small barrier
_WARM_START = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-6,
               "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9,
               "ipopt.warm_start_mult_bound_push": 1e-9}


#: the bspline-ga options that ``init="ga"`` hands its inner GA (GA option -> NLP option); the
#: inner GA's other options are bspline-ga's defaults
INNER_GA_OPTIONS = {"population": "ga_population", "generations": "ga_generations", "per_joint": "per_joint",
                    "samples": "samples", "margin": "margin"}


@dataclass(frozen=True)
class BsplineNlpOptions:
    """Options of :class:`BsplineNlpPlanner`.

    Attributes
    ----------
    segments : number of B-spline segments (the paper's 7); at least 4
    per_joint : every joint gets its own ratios (a free path per joint) instead of one shared ratio
        per control point (the straight joint line)
    samples : u values per segment where the limits are imposed, both ends included; at least 2
    margin : the limits are imposed as (1 - margin) x limit at the samples; 0 <= margin < 1
    init : "uniform" (deterministic, the two phases of docs/methods.md) or "ga" (start from the
        ``bspline-ga`` solution for the same seed, with the same samples and margin; 7 segments)
    ga_population, ga_generations : the GA's budget for ``init="ga"``
    tolerance : IPOPT's ``tol``
    max_iter : IPOPT's ``max_iter``, per phase
    """

    segments: int = 7
    per_joint: bool = False
    samples: int = 16
    margin: float = 1e-3
    init: Literal["uniform", "ga"] = "uniform"
    ga_population: int = 100
    ga_generations: int = 100
    tolerance: float = 1e-9
    max_iter: int = 500


@dataclass(frozen=True)
class _NlpShape:
    """What the CasADi problem depends on (everything else is a parameter or a bound)."""

    dof: int
    segments: int
    samples: int
    per_joint: bool

    @property
    def free(self) -> int:
        """Free joint control points."""
        return self.segments - 3

    @property
    def ratio_columns(self) -> int:
        return self.dof if self.per_joint else 1

    @property
    def increments(self) -> int:
        return self.segments + 2


@dataclass(frozen=True)
class _Solvers:
    """The two IPOPT solvers of one shape (docs/methods.md) and the time it took to build them."""

    common_time: casadi.Function
    free_time: casadi.Function
    build_time_s: float


#: (shape, tolerance, max_iter) -> the solvers built for it
_CACHE: dict[tuple, _Solvers] = {}


class BsplineNlpPlanner:
    """Minimum-duration clamped parametric B-spline by IPOPT over the GA's parameters.

    ``stochastic`` is False on the class (the default ``init="uniform"`` does not use the seed)
    and, on an instance, True exactly when ``init="ga"`` (the GA's solution depends on the seed).

    ``Plan.stats``: ``build_time_s`` (the one-time build of this shape's solvers) and
    ``built_now`` (whether this call built them; its ``planning_time_s`` then includes the
    build), ``ipopt_status`` (of the last phase run), ``iterations`` and ``solve_time_s``
    (IPOPT, both phases), per phase ``common_time_status`` / ``_iterations`` and
    ``free_time_status`` / ``_iterations``, ``initial_duration_s`` and
    ``common_time_duration_s`` (init "uniform"), ``ga_status``, ``ga_duration_s`` and
    ``ga_planning_time_s`` (init "ga"), and ``duration_s``. An IPOPT failure is a FAILED plan
    with IPOPT's status.
    """

    name = "bspline-nlp"
    stochastic = False
    Options = BsplineNlpOptions

    def __init__(self, **options):
        self.options = build_options(BsplineNlpOptions, options)
        o = self.options
        for name, value, least in (("segments", o.segments, 4), ("samples", o.samples, 2),
                                   ("ga_population", o.ga_population, 2), ("ga_generations", o.ga_generations, 1),
                                   ("max_iter", o.max_iter, 1)):
            if value < least:
                raise ValueError(f"option {name!r}: at least {least}, got {value}")
        if not 0.0 <= o.margin < 1.0:
            raise ValueError(f"option 'margin': expected 0 <= margin < 1, got {o.margin}")
        if not o.tolerance > 0:
            raise ValueError(f"option 'tolerance': expected a positive number, got {o.tolerance}")
        if o.init == "ga" and o.segments != GA_SEGMENTS:
            raise ValueError(f"option 'init': 'ga' needs segments={GA_SEGMENTS} (the GA's family), got {o.segments}")
        self.stochastic = o.init == "ga"
        # the GA whose solution phase 2 starts from (built here so that its options are checked now)
        self._ga = (BSplineGAPlanner(**{ga: getattr(o, nlp) for ga, nlp in INNER_GA_OPTIONS.items()})
                    if o.init == "ga" else None)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        o = self.options
        shape = _NlpShape(problem.dof, o.segments, o.samples, o.per_joint)
        built_now = (shape, o.tolerance, o.max_iter) not in _CACHE
        solvers = _solvers(shape, o.tolerance, o.max_iter)
        stats = {"build_time_s": solvers.build_time_s, "built_now": built_now}
        arguments = {"p": _parameters(problem), **_bounds(problem, shape, o.margin)}
        if o.init == "ga":
            start_point = self._ga_start(problem, shape, seed, stats)
        else:
            start_point = _common_time_start(problem, shape, o.margin, solvers.common_time, arguments, stats)
        if isinstance(start_point, str):
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats, start_point)
        x0, warm = start_point
        solution, message = _solve(solvers.free_time, "free_time", stats, x0=x0, **warm, **arguments)
        if message:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats, message)
        trajectory = bspline.ParametricBSplineTrajectory(*_control_points(problem, shape, solution["x"]))
        stats["duration_s"] = trajectory.duration
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)

    def _ga_start(self, problem: Problem, shape: _NlpShape, seed: int, stats: dict):
        """Phase 2's start from the ``bspline-ga`` plan of the same parametrisation, check and
        seed: (x0, no multipliers), or why there is none."""
        ga_plan = self._ga.plan(problem, seed=seed)
        stats.update(ga_status=ga_plan.status.value, ga_planning_time_s=ga_plan.planning_time_s,
                     ga_duration_s=None if ga_plan.trajectory is None else ga_plan.trajectory.duration)
        if ga_plan.trajectory is None:
            return f"the GA gave no initial guess: {ga_plan.message}"
        return _decision_vector(*_ga_parameters(problem, shape, ga_plan.trajectory)), {}


def _common_time_start(problem: Problem, shape: _NlpShape, margin: float, solver: casadi.Function,
                       arguments: dict, stats: dict):
    """Phase 1 from the uniform guess, then phase 2's start: (x0, multipliers), or why not."""
    step, ratios = _uniform_guess(problem, shape, margin)
    stats["initial_duration_s"] = _duration(np.full(shape.increments, step))
    drop = shape.increments - 1  # phase 1 has one time variable
    common, message = _solve(solver, "common_time", stats, x0=_decision_vector(np.array([step]), ratios),
                             **{**arguments, "lbx": arguments["lbx"][drop:], "ubx": arguments["ubx"][drop:]})
    if message:
        return message
    step = common["x"][0]
    stats["common_time_duration_s"] = _duration(np.full(shape.increments, step))
    lam_x = np.asarray(common["lam_x"]).ravel()
    return (np.concatenate([step * _tilt(shape.increments), common["x"][1:]]),
            {"lam_g0": common["lam_g"], "lam_x0": np.concatenate([np.zeros(shape.increments), lam_x[1:]])})


def _solve(solver: casadi.Function, phase: str, stats: dict, **arguments):
    """Run ``solver``; record IPOPT's status and iterations of ``phase`` in ``stats``, and add
    them and the wall time to the totals ``iterations`` and ``solve_time_s``.

    Returns
    -------
    solution : dict with "x" as a flat NumPy array (and CasADi's other outputs), or None
    message : "" on success, else the failure in words (with IPOPT's status)
    """
    start = time.perf_counter()
    solution = solver(**arguments)
    solver_stats = solver.stats()
    elapsed, iterations = time.perf_counter() - start, int(solver_stats["iter_count"])
    stats[f"{phase}_status"] = stats["ipopt_status"] = solver_stats["return_status"]
    stats[f"{phase}_iterations"] = iterations
    stats["iterations"] = stats.get("iterations", 0) + iterations
    stats["solve_time_s"] = stats.get("solve_time_s", 0.0) + elapsed
    if not solver_stats["success"]:
        return None, f"IPOPT failed in the {phase.replace('_', ' ')} phase: {solver_stats['return_status']}"
    return {**solution, "x": np.asarray(solution["x"]).ravel()}, ""


def _solvers(shape: _NlpShape, tolerance: float, max_iter: int) -> _Solvers:
    """The cached IPOPT solvers of ``shape``, built on first use."""
    key = (shape, tolerance, max_iter)
    if key not in _CACHE:
        start = time.perf_counter()
        increments, ratios, p, f, g = _nlp_expressions(shape)
        options = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                   "ipopt.tol": tolerance, "ipopt.max_iter": max_iter}
        step = casadi.SX.sym("step")
        common_f, common_g = casadi.substitute([f, g], [increments], [casadi.repmat(step, shape.increments, 1)])
        common = casadi.nlpsol("bspline_nlp_common_time", "ipopt",
                               {"x": casadi.vertcat(step, ratios), "p": p, "f": common_f, "g": common_g}, options)
        free = casadi.nlpsol("bspline_nlp_free_time", "ipopt",
                             {"x": casadi.vertcat(increments, ratios), "p": p, "f": f, "g": g},
                             {**options, **_WARM_START})
        _CACHE[key] = _Solvers(common, free, time.perf_counter() - start)
    return _CACHE[key]


def _nlp_expressions(shape: _NlpShape):
    """Symbols, objective and constraints of ``shape``.

    Returns
    -------
    increments : SX (segments + 2,) s
    ratios : SX (free * ratio_columns,), the free ratio control points, column-major
    p : SX (5 dof,) = [q_start; q_goal; velocity; acceleration; jerk]
    f : SX, the duration, s
    g : SX, [V; A; J] normalised by the limits at the samples of :func:`_sample_points` (each in
        [-(1 - margin), 1 - margin]), then the free joint control points (free x dof,
        column-major; inside the joint range)

    With shared ratios joint j's velocity is ``V_rho (q_goal_j - q_start_j)``, so one row per
    sample, scaled by ``max_j |q_goal_j - q_start_j| / limit_j``, is the same constraint as one
    row per joint; with ``per_joint`` there is one row per joint.
    """
    dof, k = shape.dof, shape.ratio_columns
    increments = casadi.SX.sym("increments", shape.increments)
    ratio_matrix = casadi.SX.sym("ratios", shape.free, k)
    p = casadi.SX.sym("p", 5 * dof)
    q_start, q_goal, velocity, acceleration, jerk = (p[i * dof:(i + 1) * dof].T for i in range(5))
    displacement = q_goal - q_start  # (1, dof)
    if shape.per_joint:
        scales = [displacement / limit for limit in (velocity, acceleration, jerk)]  # (1, dof) each
    else:
        scales = [casadi.mmax(casadi.fabs(displacement) / limit) for limit in (velocity, acceleration, jerk)]
    T = bspline.time_control_points(increments)
    rho = bspline.clamped_control_points(np.zeros(k), np.ones(k), ratio_matrix)  # (n, k)
    rows = ([], [], [])
    segments = zip(bspline.segment_coefficient_list(T), bspline.segment_coefficient_list(rho))
    for (time_coefficients, ratio_coefficients), sampled in zip(segments, _sample_points(shape)):
        for u, orders in sampled:
            _, t1, t2, t3 = bspline.power_derivatives(time_coefficients, u)
            _, r1, r2, r3 = bspline.power_derivatives(ratio_coefficients, u)
            derivatives = bspline.parametric_derivatives(t1, t2, t3, r1, r2, r3)  # (1, k), ratio units
            for order in orders:
                rows[order].append(derivatives[order] * scales[order])
    to_joints = np.ones((1, dof)) if k == 1 else np.eye(dof)  # (k, dof)
    interior_q = (casadi.repmat(q_start, shape.free, 1)
                  + (ratio_matrix @ to_joints) * casadi.repmat(displacement, shape.free, 1))
    g = casadi.vertcat(*(casadi.vec(casadi.vertcat(*r)) for r in rows), casadi.vec(interior_q))
    duration = (T[-3] + 4 * T[-2] + T[-1]) / 6
    return increments, casadi.vec(ratio_matrix), p, duration, g


def _sample_points(shape: _NlpShape) -> list[list[tuple[float, tuple[int, ...]]]]:
    """Per segment, the sample u values and which derivatives (0 V, 1 A, 2 J) are imposed there.

    The jerk jumps at the knots, so it is imposed at both ends of every segment. Velocity and
    acceleration are continuous, so a knot is imposed once (as u = 0 of the later segment: a
    repeated row would make the active constraints linearly dependent), and not at the two
    ends of the motion, where both are zero by the clamping.
    """
    u = np.linspace(0.0, 1.0, shape.samples)
    return [[(float(value), (0, 1, 2) if 0 < i < len(u) - 1 or (i == 0 and segment > 0) else (2,))
             for i, value in enumerate(u)]
            for segment in range(shape.segments)]


def _parameters(problem: Problem) -> np.ndarray:
    return np.concatenate([problem.q_start, problem.q_goal, problem.velocity, problem.acceleration, problem.jerk])


def _bounds(problem: Problem, shape: _NlpShape, margin: float) -> dict:
    """lbx, ubx, lbg, ubg of the free-time problem."""
    columns = shape.dof if shape.per_joint else 1
    limit_rows = columns * sum(len(orders) for sampled in _sample_points(shape) for _, orders in sampled)
    lower, upper = problem.robot.limits.position_lower, problem.robot.limits.position_upper
    ratio_count = shape.free * shape.ratio_columns
    return {"lbx": np.concatenate([np.full(shape.increments, MIN_INCREMENT_S), np.full(ratio_count, -np.inf)]),
            "ubx": np.full(shape.increments + ratio_count, np.inf),
            "lbg": np.concatenate([np.full(limit_rows, margin - 1.0), np.repeat(lower, shape.free)]),
            "ubg": np.concatenate([np.full(limit_rows, 1.0 - margin), np.repeat(upper, shape.free)])}


def _tilt(count: int) -> np.ndarray:
    """(count,) factors from 1 - TILT to 1 + TILT, linear in the index."""
    return 1.0 + TILT * np.linspace(-1.0, 1.0, count)


def _decision_vector(increments: np.ndarray, ratios: np.ndarray) -> np.ndarray:
    """x from increments (s) and ratios (free, ratio_columns)."""
    return np.concatenate([np.maximum(increments, MIN_INCREMENT_S), ratios.ravel(order="F")])


def _duration(increments: np.ndarray) -> float:
    """Duration of the time law with these increments, s."""
    return float(bspline.knot_times(bspline.time_control_points(increments))[-1])


def _control_points(problem: Problem, shape: _NlpShape, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T (n,) s and Q (n, dof) rad of the free-time decision vector ``x``."""
    increments = x[:shape.increments]
    ratios = x[shape.increments:].reshape((shape.free, shape.ratio_columns), order="F")
    interior = problem.q_start + ratios * problem.displacement  # (free, dof), ratios broadcast if shared
    return bspline.time_control_points(increments), bspline.clamped_control_points(problem.q_start, problem.q_goal, interior)


def _uniform_guess(problem: Problem, shape: _NlpShape, margin: float) -> tuple[float, np.ndarray]:
    """Uniform ratios and the common increment h, s, that meets the sampled limits (times
    :data:`_GUESS_SLACK`); with equal increments V, A, J scale exactly as 1/h, 1/h^2, 1/h^3.

    Returns
    -------
    h : float, s;  ratios : (free, ratio_columns)
    """
    ratios = np.tile(bspline.uniform_ratios(shape.free)[:, None], (1, shape.ratio_columns))
    T, Q = _control_points(problem, shape, _decision_vector(np.ones(shape.increments), ratios))
    peaks = bspline.population_extrema(T[None], Q[None], shape.samples)  # each (1, dof), at h = 1 s
    allowed = 1.0 - margin
    h = max(np.max(peaks[0] / (allowed * problem.velocity)),
            np.max(np.sqrt(peaks[1] / (allowed * problem.acceleration))),
            np.max(np.cbrt(peaks[2] / (allowed * problem.jerk))), MIN_INCREMENT_S)
    return _GUESS_SLACK * h, ratios


def _ga_parameters(problem: Problem, shape: _NlpShape, trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Increments (s) and ratios (free, ratio_columns) of a GA solution
    (a ParametricBSplineTrajectory of this shape).

    Shared ratios are the least-squares projection of the free control points on the line.
    """
    increments = np.diff(trajectory.T)
    offsets = trajectory.Q[3:-3] - problem.q_start  # (free, dof)
    d = problem.displacement
    if shape.per_joint:
        ratios = np.divide(offsets, d, out=np.zeros_like(offsets), where=d != 0)
    else:
        ratios = (offsets @ d / max(d @ d, np.finfo(float).tiny))[:, None]
    return increments, ratios
