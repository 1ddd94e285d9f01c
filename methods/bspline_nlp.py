"""bspline-nlp: the optimum of the GA's own parametrisation, by CasADi (SQP or IPOPT).

The decision variables are exactly those of ``bspline-ga`` (:mod:`methods.bspline_ga`): a
clamped (rest-to-rest) uniform cubic B-spline with ``segments`` segments whose interior control
points are ratios of the way from start to goal (shared by every joint, or per joint with
``per_joint``), and the positive increments of its time control points. The NLP minimises the
duration subject to the velocity, acceleration and jerk limits (times ``1 - margin``) at
``samples`` u per segment, both sides of every knot included, and the joint range
(:mod:`methods.nlp_formulation`, a tuple of constraint blocks), and where the problem has torque
limits the torques at the same samples (:mod:`methods.nlp_torque`, the CasADi form of the
problem's inverse dynamics).

It solves in two phases from a uniform guess (a common time step, then every increment free,
started from the tilted phase-1 optimum scaled back onto the limits), or from the GA's solution
of the same seed with ``init="ga"``. Each phase runs the SQP or IPOPT (:mod:`methods.nlp_solvers`)
as ``solver`` says; ``"auto"`` runs the SQP and IPOPT where the SQP fails. The CasADi problem is
built once per shape (dof, segments, samples, per_joint, and the dynamics of robot and payload
where torque limits apply) and cached, each solver on first use; the problem data are its
parameters. The same problem and options give the same result
whatever was planned before.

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

from methods import bspline, spline_maxima
from methods.bspline_ga import SEGMENTS as GA_SEGMENTS
from methods.bspline_ga import BSplineGAPlanner
from methods.options import build_options
from methods.plan import Plan, PlanStatus
from methods.nlp_formulation import BLOCKS, MIN_INCREMENT_S, Formulation, NlpShape
from methods.nlp_solvers import IpoptSolver, Solution, SqpSolver
from methods.nlp_torque import torque_limits
from methods.problem import Problem
from methods.torque_scaling import PopulationTorque, rest_violation

#: relative tilt of the phase-1 time law before phase 2 (first increment -tilt, last +tilt), per
#: solver (docs/methods.md: the SQP's basin depends on it, IPOPT's hardly)
TILT = {"sqp": 0.3, "ipopt": 0.02}

#: the largest segment count for which ``solver="auto"`` runs the SQP first (beyond it IPOPT is
#: faster and the SQP's cold QPs fail; docs/methods.md)
SQP_MAX_SEGMENTS = 10

#: the initial guess sits this factor slower than the sampled limits allow (a strictly interior start)
_GUESS_SLACK = 1.05

#: phase 2 starts this factor slower than the sampled limits allow (strictly inside them)
_START_SLACK = 1.0001

#: u samples per segment of the solution's torque re-check (the torques are imposed at ``samples``)
TORQUE_CHECK_SAMPLES = 256

#: IPOPT settings of phase 2: start at the given point and multipliers, with a small barrier
_WARM_START = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5,
               "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9,
               "ipopt.warm_start_mult_bound_push": 1e-9}



#: the bspline-ga options that ``init="ga"`` hands its inner GA (GA option -> NLP option); the
#: inner GA's other options are bspline-ga's defaults
INNER_GA_OPTIONS = {"population": "ga_population", "generations": "ga_generations", "per_joint": "per_joint",
                    "margin": "margin"}


@dataclass(frozen=True)
class BsplineNlpOptions:
    """Options of :class:`BsplineNlpPlanner`.

    Attributes
    ----------
    segments : number of B-spline segments (the paper's 7); at least 4
    per_joint : every joint gets its own ratios (a free path per joint) instead of one shared ratio
        per control point (the straight joint line)
    samples : u values per segment where the limits are imposed, both ends included; at least 2
    torque_samples : u values per segment where torque limits are imposed (problems with torque
        limits only; both ends included, a knot once); at least 2. The default 8 is the GA's grid;
        the solution's torques are re-checked at 256 and the time law slowed onto a limit they
        exceed (docs/methods.md#torque-limits)
    margin : the limits are imposed as (1 - margin) x limit at the samples; 0 <= margin < 1
    init : "uniform" (deterministic, the two phases of docs/methods.md) or "ga" (start from the
        ``bspline-ga`` solution for the same seed, with the same margin; 7 segments)
    solver : "auto" (the SQP and IPOPT for a phase where it fails, up to :data:`SQP_MAX_SEGMENTS`
        segments; IPOPT beyond, and IPOPT alone under torque limits), "sqp" or "ipopt"
    ga_population, ga_generations : the GA's budget for ``init="ga"``
    starts : solves of phase 2 per plan: the ``init`` start and ``starts - 1`` random starts
        inside the family drawn from the seed (:meth:`_Run.random_start`); the shortest
        solution is returned. 1 (default) is the ``init`` start alone, deterministic for
        ``init="uniform"``
    tolerance : the solvers' tolerance (IPOPT's ``tol``, the SQP's ``tol_pr`` and ``tol_du``)
    max_iter : iterations per phase and solver
    """

    segments: int = 7
    per_joint: bool = False
    samples: int = 16
    torque_samples: int = 8
    margin: float = 1e-3
    init: Literal["uniform", "ga"] = "uniform"
    solver: Literal["auto", "sqp", "ipopt"] = "auto"
    ga_population: int = 100
    ga_generations: int = 100
    starts: int = 1
    tolerance: float = 1e-9
    max_iter: int = 500


class _Solvers:
    """The formulation of one shape and its solvers, each built on first use.

    Attributes
    ----------
    formulation : Formulation
    build_time_s : total time spent building so far, s
    """

    def __init__(self, shape: NlpShape, tolerance: float, max_iter: int, dynamics=None, torque_samples: int = 0):
        start = time.perf_counter()
        blocks = BLOCKS if dynamics is None else (*BLOCKS, torque_limits(dynamics, torque_samples))
        self.formulation = Formulation.build(shape, blocks)
        constraints = casadi.Function("bspline_nlp_g", [self.formulation.x, self.formulation.p],
                                      [self.formulation.g, self.formulation.static])
        # evaluated through a buffer: 25 us a call instead of 150 us through DM conversions
        self._buffer, self._evaluate = constraints.buffer()
        self._rows = (np.zeros(constraints.size1_out(0)), np.zeros(constraints.size1_out(1)))
        self._tolerance, self._max_iter = tolerance, max_iter
        self._built: dict[tuple[str, str], IpoptSolver | SqpSolver] = {}
        self.build_time_s = time.perf_counter() - start

    def constraints(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """g at (x, p) and the static part of the rows that have one (to scale a start onto the
        limits): new arrays (m,) and (static rows,)."""
        x, p = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(p, dtype=float)
        self._buffer.set_arg(0, memoryview(x))
        self._buffer.set_arg(1, memoryview(p))
        for k, out in enumerate(self._rows):
            self._buffer.set_res(k, memoryview(out))
        self._evaluate()
        return self._rows[0].copy(), self._rows[1].copy()

    def get(self, solver: str, phase: str) -> tuple[IpoptSolver | SqpSolver, bool]:
        """The ``solver`` ("sqp" or "ipopt") of ``phase`` ("common_time", "free_time" or
        "random_start": the free-time problem, IPOPT started cold), and whether this call built it."""
        key = (solver, phase)
        if key in self._built:
            return self._built[key], False
        start = time.perf_counter()
        form = self.formulation
        x, f, g = form.common_time() if phase == "common_time" else (form.x, form.f, form.g)
        if solver == "sqp":
            built = SqpSolver(x, form.p, f, g, self._tolerance, self._max_iter)
        else:
            built = IpoptSolver(x, form.p, f, g, self._tolerance, self._max_iter,
                                _WARM_START if phase == "free_time" else {})
        self._built[key] = built
        self.build_time_s += time.perf_counter() - start
        return built, True


#: (shape, tolerance, max_iter, the dynamics' key or None) -> the solvers built for it
_CACHE: dict[tuple, _Solvers] = {}


class BsplineNlpPlanner:
    """Minimum-duration clamped parametric B-spline by SQP or IPOPT over the GA's parameters.

    ``stochastic`` is False on the class (the default ``init="uniform"`` does not use the seed)
    and, on an instance, True exactly when ``init="ga"`` (the GA's solution depends on the seed)
    or ``starts > 1`` (the random starts are drawn from it).

    ``Plan.stats``: ``solver`` (the solver of the returned phase-2 result) and ``status`` (its
    return status); per phase (``common_time_`` / ``free_time_``) ``solver``, ``status``,
    ``iterations`` and, where the SQP failed before IPOPT ran, ``sqp_status``;
    ``iterations`` and ``solve_time_s`` (both phases, every solver run); ``build_time_s`` (the
    one-time builds of this shape so far) and ``built_now`` (whether this call built something;
    its ``planning_time_s`` then includes that build); ``initial_duration_s`` and
    ``common_time_duration_s`` (init "uniform"), ``ga_status``, ``ga_duration_s`` and
    ``ga_planning_time_s`` (init "ga"), ``exact_check`` (the solution's exact maxima / limits and
    the factor its time law was slowed by where a limit was exceeded between the samples), and
    ``duration_s``; the per-phase figures are those of the ``init`` start. With ``starts > 1``
    also ``starts`` (per start: ``duration_s`` or None, ``status``, ``iterations``) and
    ``best_start`` (the index of the returned one; 0 is the ``init`` start). A plan fails when
    every start failed, with the ``init`` start's message.
    """

    name = "bspline-nlp"
    stochastic = False
    Options = BsplineNlpOptions

    def __init__(self, **options):
        self.options = build_options(BsplineNlpOptions, options)
        o = self.options
        for name, value, least in (("segments", o.segments, 4), ("samples", o.samples, 2),
                                   ("torque_samples", o.torque_samples, 2),
                                   ("ga_population", o.ga_population, 2), ("ga_generations", o.ga_generations, 1),
                                   ("starts", o.starts, 1), ("max_iter", o.max_iter, 1)):
            if value < least:
                raise ValueError(f"option {name!r}: at least {least}, got {value}")
        if not 0.0 <= o.margin < 1.0:
            raise ValueError(f"option 'margin': expected 0 <= margin < 1, got {o.margin}")
        if not o.tolerance > 0:
            raise ValueError(f"option 'tolerance': expected a positive number, got {o.tolerance}")
        if o.init == "ga" and o.segments != GA_SEGMENTS:
            raise ValueError(f"option 'init': 'ga' needs segments={GA_SEGMENTS} (the GA's family), got {o.segments}")
        self.stochastic = o.init == "ga" or o.starts > 1
        # the GA whose solution phase 2 starts from (built here so that its options are checked now)
        self._ga = (BSplineGAPlanner(**{ga: getattr(o, nlp) for ga, nlp in INNER_GA_OPTIONS.items()})
                    if o.init == "ga" else None)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        o = self.options
        shape = NlpShape(problem.dof, o.segments, o.samples, o.per_joint)
        dynamics = None if problem.torque is None else problem.inverse_dynamics()
        if dynamics is not None and (message := rest_violation(problem)):
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {}, message)
        key = (shape, o.tolerance, o.max_iter, None if dynamics is None else (dynamics.key, o.torque_samples))
        fresh_shape = key not in _CACHE
        if fresh_shape:
            _CACHE[key] = _Solvers(shape, o.tolerance, o.max_iter, dynamics, o.torque_samples)
        run = _Run(_CACHE[key], problem, o, built_now=fresh_shape)
        if o.init == "ga":
            start_point = self._ga_start(problem, shape, seed, run.stats)
        else:
            start_point = run.common_time_start()
        if isinstance(start_point, str):
            best, message, stats = None, start_point, run.finish()
        else:
            solution, message = run.phase("free_time", start_point)
            stats = run.finish()
            best = None if message else _Candidate.of(problem, shape, solution)
        if o.starts > 1:
            best = self._random_starts(problem, shape, _CACHE[key], seed, stats, best)
        if best is None:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats, message)
        stats.update(solver=best.solver, status=best.status, exact_check=best.exact_check)
        if best.torque_check is not None:
            stats["torque_check"] = best.torque_check
        trajectory = bspline.ParametricBSplineTrajectory(best.T, best.Q)
        stats["duration_s"] = trajectory.duration
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)

    def _random_starts(self, problem: Problem, shape: NlpShape, solvers: "_Solvers", seed: int, stats: dict,
                       best: "_Candidate | None") -> "_Candidate | None":
        """Phase 2 from ``starts - 1`` random starts drawn from ``seed`` (after the ``init``
        start, whose result is ``best``); the shortest solution, recorded in ``stats``."""
        rng = np.random.default_rng(seed)
        record = [{"duration_s": None if best is None else best.duration, "status": stats.get("free_time_status"),
                   "iterations": stats["iterations"]}]
        stats["best_start"] = 0 if best is not None else None
        for index in range(1, self.options.starts):
            run = _Run(solvers, problem, self.options, built_now=False)
            x0 = run.random_start(rng)
            solution, message = run.phase("random_start", lambda solver: (x0, None, None))
            found = None if message else _Candidate.of(problem, shape, solution)
            record.append({"duration_s": None if found is None else found.duration, "status": solution.status,
                           "iterations": run.stats["iterations"]})
            stats["iterations"] += run.stats["iterations"]
            stats["solve_time_s"] += run.stats["solve_time_s"]
            if found is not None and (best is None or found.duration < best.duration):
                best, stats["best_start"] = found, index
        stats["starts"] = record
        return best

    def _ga_start(self, problem: Problem, shape: NlpShape, seed: int, stats: dict):
        """Phase 2's start from the ``bspline-ga`` plan of the same parametrisation, check and
        seed: (x0, no multipliers), or why there is none."""
        ga_plan = self._ga.plan(problem, seed=seed)
        stats.update(ga_status=ga_plan.status.value, ga_planning_time_s=ga_plan.planning_time_s,
                     ga_duration_s=None if ga_plan.trajectory is None else ga_plan.trajectory.duration)
        if ga_plan.trajectory is None:
            return f"the GA gave no initial guess: {ga_plan.message}"
        x0 = _decision_vector(*_ga_parameters(problem, shape, ga_plan.trajectory))
        return lambda solver: (x0, None, None)


class _Run:
    """One plan's solves: the phases, the solver order and the bookkeeping in ``stats``."""

    def __init__(self, solvers: _Solvers, problem: Problem, options: BsplineNlpOptions, built_now: bool):
        self.solvers, self.problem, self.options = solvers, problem, options
        form = solvers.formulation
        self.parameters = form.parameters(problem)
        self.bounds = form.bounds(problem, options.margin)
        self.built_now = built_now
        self.stats: dict = {"iterations": 0, "solve_time_s": 0.0}

    def finish(self) -> dict:
        self.stats.update(build_time_s=self.solvers.build_time_s, built_now=self.built_now)
        return self.stats

    def order(self, phase: str) -> tuple[str, ...]:
        """The solvers ``phase`` tries, in order, until one succeeds (``auto``: IPOPT alone under
        torque limits, where the SQP failed or found worse optima; docs/methods.md#torque-limits).
        A random start is IPOPT's alone: the SQP fails at once from such starts (docs/methods.md)."""
        o = self.options
        if phase == "random_start":
            return ("ipopt",)
        if o.solver == "auto":
            return ("sqp", "ipopt") if o.segments <= SQP_MAX_SEGMENTS and self.problem.torque is None else ("ipopt",)
        return (o.solver,)

    def phase(self, phase: str, start) -> tuple[Solution, str]:
        """Run ``phase`` with each solver of :meth:`order` in turn until one succeeds, from
        ``start(solver) -> (x0, lam_g0 or None, lam_x0 or None)``. Returns the last solution
        and "" on success, else why it failed, in words."""
        bounds = self.bounds
        if phase == "common_time":
            drop = self.solvers.formulation.shape.increments - 1  # phase 1 has one time variable
            bounds = {**bounds, "lbx": bounds["lbx"][drop:], "ubx": bounds["ubx"][drop:]}
        order = self.order(phase)
        for name in order:
            solver, built = self.solvers.get(name, phase)
            self.built_now |= built
            x0, *multipliers = start(name)
            solution = solver.solve(x0, bounds, self.parameters, *multipliers)
            self.stats["iterations"] += solution.iterations
            self.stats["solve_time_s"] += solution.time_s
            if not solution.success and name != order[-1]:
                self.stats[f"{phase}_{name}_status"] = solution.status
            self.stats.update({f"{phase}_solver": name, f"{phase}_status": solution.status,
                               f"{phase}_iterations": solution.iterations})
            if solution.success:
                return solution, ""
        who = "IPOPT" if solution.solver == "ipopt" else "the SQP"
        return solution, f"{who} failed in the {phase.replace('_', ' ')} phase: {solution.status}"

    def common_time_start(self):
        """Phase 1 from the uniform guess, then phase 2's start for each solver, or why not.

        Phase 2 starts from the phase-1 optimum (a symmetric saddle of the full problem) with
        its time law tilted by :data:`TILT`, scaled back strictly inside the sampled limits (an
        infeasible start cost IPOPT up to 205 iterations; docs/methods.md)."""
        form = self.solvers.formulation
        shape = form.shape
        ratios = np.tile(bspline.uniform_ratios(shape.free)[:, None], (1, shape.ratio_columns))
        step = _GUESS_SLACK * self._time_scale(_decision_vector(np.ones(shape.increments), ratios))
        self.stats["initial_duration_s"] = _duration(np.full(shape.increments, step))
        common, message = self.phase("common_time", lambda solver: (_decision_vector(np.array([step]), ratios),))
        if message:
            return message
        self.stats["common_time_duration_s"] = _duration(np.full(shape.increments, common.x[0]))
        lam_x = np.concatenate([np.zeros(shape.increments), common.lam_x[1:]])

        def start(solver: str):
            x0 = np.concatenate([common.x[0] * _tilt(shape.increments, TILT[solver]), common.x[1:]])
            x0[:shape.increments] *= _START_SLACK * self._time_scale(x0)
            return x0, common.lam_g, lam_x

        return start

    def random_start(self, rng: np.random.Generator) -> np.ndarray:
        """A random member of the family, scaled strictly inside the sampled limits: every ratio
        column's free control points sorted i.i.d. uniform on [0, 1] (a monotone path), every
        increment log-uniform on [1/3, 3] (its scale is set by the limits). Returns x0."""
        shape = self.solvers.formulation.shape
        ratios = np.sort(rng.uniform(0.0, 1.0, (shape.free, shape.ratio_columns)), axis=0)
        increments = np.exp(rng.uniform(-np.log(3.0), np.log(3.0), shape.increments))
        x0 = _decision_vector(increments, ratios)
        x0[:shape.increments] *= _START_SLACK * self._time_scale(x0)
        return np.concatenate([np.maximum(x0[:shape.increments], MIN_INCREMENT_S), x0[shape.increments:]])

    def _time_scale(self, x: np.ndarray) -> float:
        """The factor on the increments of ``x`` that puts its sampled kinematic (and torque) rows
        on the limits."""
        g, static = self.solvers.constraints(x, self.parameters)
        return self.solvers.formulation.time_scale(g, self.options.margin, static)


@dataclass(frozen=True)
class _Candidate:
    """One phase-2 solution as a trajectory's control points, re-measured with its exact maxima
    (and, under torque limits, densely for the torques), slowed onto any limit it exceeds."""

    T: np.ndarray
    Q: np.ndarray
    duration: float
    exact_check: dict
    torque_check: dict | None
    solver: str
    status: str

    @classmethod
    def of(cls, problem: Problem, shape: NlpShape, solution: Solution) -> "_Candidate":
        T, Q = _control_points(problem, shape, solution.x)
        T, exact_check = _onto_exact_limits(problem, T, Q)
        torque_check = None
        if problem.torque is not None:
            T, torque_check = _onto_torque_limits(problem, T, Q)
        return cls(T, Q, float(bspline.knot_times(T)[-1] - bspline.knot_times(T)[0]), exact_check, torque_check,
                   solution.solver, solution.status)


def _onto_exact_limits(problem: Problem, T: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, dict]:
    """The solution re-measured with its exact maxima (:mod:`methods.spline_maxima`): the limits
    are imposed only at the samples, so where a maximum between them exceeds a limit, T is
    slowed down just onto it (velocity, acceleration, jerk scale as 1/c, 1/c^2, 1/c^3).

    Returns
    -------
    T : (n,) s ;  check : dict, JSON-ready: ``ratios`` (exact maximum / limit over the joints,
        before any rescale) and ``time_rescale`` (the factor applied, 1 when none was needed)
    """
    maxima = spline_maxima.population_maxima(T[None], Q[None])  # each (1, dof), rad/s^k
    ratios = [float(np.max(m[0] / limit)) for m, limit in zip(maxima, (problem.velocity, problem.acceleration, problem.jerk))]
    factor = max(1.0, ratios[0], np.sqrt(ratios[1]), np.cbrt(ratios[2]))
    return T * factor, {"ratios": dict(zip(("velocity", "acceleration", "jerk"), ratios)), "time_rescale": factor}


def _onto_torque_limits(problem: Problem, T: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, dict]:
    """The solution's torques re-measured at :data:`TORQUE_CHECK_SAMPLES` u per segment; where they
    exceed a limit between the samples, T is slowed down just onto it (closed form,
    :mod:`methods.torque_scaling`).

    Returns
    -------
    T : (n,) s ;  check : dict, JSON-ready: ``samples``, ``ratio`` (largest |tau| / limit before
        any rescale) and ``time_rescale`` (1 when none was needed)
    """
    torque = PopulationTorque(problem, 0.0, ratios=False)
    ratio = float(torque.ratio(T[None], Q[None], TORQUE_CHECK_SAMPLES)[0])
    factor = float(torque.factors(T[None], Q[None], TORQUE_CHECK_SAMPLES)[0]) if ratio > 1.0 else 1.0
    factor = max(1.0, factor) if np.isfinite(factor) else 1.0
    return T * factor, {"samples": TORQUE_CHECK_SAMPLES, "ratio": ratio, "time_rescale": factor}


def _tilt(count: int, tilt: float) -> np.ndarray:
    """(count,) factors from 1 - tilt to 1 + tilt, linear in the index."""
    return 1.0 + tilt * np.linspace(-1.0, 1.0, count)


def _decision_vector(increments: np.ndarray, ratios: np.ndarray) -> np.ndarray:
    """x from increments (s) and ratios (free, ratio_columns)."""
    return np.concatenate([np.maximum(increments, MIN_INCREMENT_S), ratios.ravel(order="F")])


def _duration(increments: np.ndarray) -> float:
    """Duration of the time law with these increments, s."""
    return float(bspline.knot_times(bspline.time_control_points(increments))[-1])


def _control_points(problem: Problem, shape: NlpShape, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T (n,) s and Q (n, dof) rad of the free-time decision vector ``x``."""
    increments = x[:shape.increments]
    ratios = x[shape.increments:].reshape((shape.free, shape.ratio_columns), order="F")
    interior = problem.q_start + ratios * problem.displacement  # (free, dof), ratios broadcast if shared
    return bspline.time_control_points(increments), bspline.clamped_control_points(problem.q_start, problem.q_goal, interior)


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
