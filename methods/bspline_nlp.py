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
of the same seed with ``init="ga"``. Around obstacles the free control points are joint offsets
(a path may leave the span of q_goal - q_start) and a collision block keeps the path's covering
balls ``clearance_m`` from the obstacles at ``collision_samples`` u per segment
(:mod:`methods.nlp_collision`); ``init="ompl"`` starts from the decoupled solution
(``ompl-nlp``: the OMPL path's B-spline and its time-optimal law, :func:`time_law`), and where
the coupled path, certified between its samples, would touch an obstacle, the path is taken
back towards the decoupled one until it does not (and re-timed). Each phase runs the SQP or IPOPT (:mod:`methods.nlp_solvers`)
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

import functools
import time
from dataclasses import dataclass, field, replace
from typing import Literal

import casadi
import numpy as np

from methods import bspline, spline_maxima
from methods.bspline_ga import SEGMENTS as GA_SEGMENTS
from methods.bspline_ga import SEARCH_RANGES, BSplineGAPlanner
from methods.options import MAX_CLEARANCE_M, MAX_COLLISION_SAMPLES, build_options, check_ranges
from methods.plan import Plan, PlanStatus
from methods.nlp_collision import CollisionSpec, collision_block
from methods.nlp_formulation import BLOCKS, MIN_INCREMENT_S, Formulation, NlpShape
from methods.nlp_solvers import IpoptSolver, Solution, SqpSolver
from methods.nlp_torque import torque_ipopt_settings, torque_limits
from methods.ompl_path import OmplOptions, PathFailure, plan_path
from methods.path_spline import SplineFailure, certified_clearance, smooth_path
from methods.problem import Problem
from methods.torque_scaling import PopulationTorque, rest_violation

#: relative tilt of the phase-1 time law before phase 2 (first increment -tilt, last +tilt), per
#: solver (docs/methods.md: the SQP's basin depends on it, IPOPT's hardly)
TILT = {"sqp": 0.3, "ipopt": 0.02}

#: the largest segment count for which ``solver="auto"`` runs the SQP first (beyond it IPOPT is
#: faster and the SQP's cold QPs fail; docs/methods.md)
SQP_MAX_SEGMENTS = 10

#: the solvers whose phase 1 keeps only the rows it needs (``Formulation.common_time_rows``: the
#: same feasible set in 40 % of the rows), except under torque limits; the SQP keeps every row
#: (docs/methods.md)
REDUCED_PHASE_ONE = ("ipopt",)

#: the phases IPOPT solves the free-time problem in from cold: a random start, and the retry from
#: phase 1's optimum itself where phase 2 failed from its tilted start
_COLD_PHASES = ("random_start", "retry")

#: the initial guess sits this factor slower than the sampled limits allow (a strictly interior start)
_GUESS_SLACK = 1.05

#: phase 2 starts this factor slower than the sampled limits allow (strictly inside them)
_START_SLACK = 1.0001

#: u grid per segment of the solution's re-check of its maxima (8, the fitness's grid, missed a
#: jerk hump of a segment whose time law nearly stalls: 3 % over the limit, judged)
EXACT_CHECK_SAMPLES = 64
#: u samples per segment of the solution's torque re-check (the torques are imposed at ``samples``)
TORQUE_CHECK_SAMPLES = 256

#: IPOPT settings of phase 2: start at the given point and multipliers, with a small barrier
_WARM_START = {"ipopt.warm_start_init_point": "yes", "ipopt.mu_init": 1e-5,
               "ipopt.warm_start_bound_push": 1e-9, "ipopt.warm_start_slack_bound_push": 1e-9,
               "ipopt.warm_start_mult_bound_push": 1e-9}

#: IPOPT settings beyond :data:`SQP_MAX_SEGMENTS` segments, where ``auto`` runs IPOPT first: MUMPS
#: without its permuting scaling (a quarter less time per iteration, the same iterations and
#: optima on the paper's task) and, in phase 1, the adaptive barrier update (15 segments: 11
#: iterations instead of 17, 30: 15 instead of 26). At 7 segments, where IPOPT is the SQP's
#: fallback, the permuting scaling ended in a worse optimum of a hard task (docs/methods.md)
_IPOPT_FIRST = {"ipopt.mumps_permuting_scaling": 0}
_IPOPT_FIRST_COMMON_TIME = {**_IPOPT_FIRST, "ipopt.mu_strategy": "adaptive"}

#: IPOPT settings around obstacles: a quasi-Newton Hessian (the exact one of the collision rows
#: took minutes to build and evaluate; docs/methods.md#bspline-nlp-around-obstacles)
_LIMITED_MEMORY = {"ipopt.hessian_approximation": "limited-memory"}

#: the numbers of :class:`BsplineNlpOptions` and their (low, high), inclusive (None: unbounded)
NLP_RANGES = {
    # the NLP has segments x samples x dof rows per limit and side: 96,000 at 1,000 segments, 16 samples
    # and 6 joints, each IPOPT iteration factorising a sparse system of about that size
    "segments": (4, 1000),
    "samples": (2, 1024),  # rows per segment, as segments
    "torque_samples": (2, 1024),  # each a CasADi inverse-dynamics evaluation per segment and iteration
    "ga_population": SEARCH_RANGES["population"],  # the inner bspline-ga's bounds
    "ga_generations": SEARCH_RANGES["generations"],
    "starts": (1, 1000),  # each start is one more solve of phase 2
    "max_iter": (1, 100_000),  # iterations per phase and solver
    "tolerance": (None, 1.0),  # a tolerance of 1 accepts a point violating every row by as much
    "collision_samples": (1, MAX_COLLISION_SAMPLES),
    "clearance_m": (0, MAX_CLEARANCE_M),
}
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
    init : "uniform" (deterministic, the two phases of docs/methods.md), "ga" (start from the
        ``bspline-ga`` solution for the same seed, with the same margin; 7 segments) or "ompl"
        (start from ``ompl-nlp``'s solution for the same seed: the OMPL path's B-spline with
        ``segments`` segments, or 2, 4, ... times as many where it would cut a corner into an
        obstacle, and its time law)
    solver : "auto" (the SQP and IPOPT for a phase where it fails, up to :data:`SQP_MAX_SEGMENTS`
        segments; IPOPT beyond, and IPOPT alone under torque limits), "sqp" or "ipopt"
    ga_population, ga_generations : the GA's budget for ``init="ga"``
    starts : solves of phase 2 per plan: the ``init`` start and ``starts - 1`` random starts
        inside the family drawn from the seed (:meth:`_Run.random_start`); the shortest
        solution is returned. 1 (default) is the ``init`` start alone, deterministic for
        ``init="uniform"``
    tolerance : the solvers' tolerance (IPOPT's ``tol``, the SQP's ``tol_pr`` and ``tol_du``)
    max_iter : iterations per phase and solver
    ompl : the OMPL path's options for ``init="ompl"`` (``methods.ompl_path.OmplOptions``)
    clearance_m : around obstacles, the clearance of the covering balls at the collision samples, m
    collision_samples : u per segment (u = 0 included) where the collision block holds
    """

    segments: int = 7
    per_joint: bool = False
    samples: int = 16
    torque_samples: int = 8
    margin: float = 1e-3
    init: Literal["uniform", "ga", "ompl"] = "uniform"
    solver: Literal["auto", "sqp", "ipopt"] = "auto"
    ga_population: int = 100
    ga_generations: int = 100
    starts: int = 1
    tolerance: float = 1e-9
    max_iter: int = 500
    ompl: dict = field(default_factory=dict)
    clearance_m: float = 0.005
    collision_samples: int = 3


class _Solvers:
    """The formulation of one shape and its solvers, each built on first use.

    Attributes
    ----------
    formulation : Formulation
    build_time_s : total time spent building so far, s
    """

    def __init__(self, shape: NlpShape, tolerance: float, max_iter: int, dynamics=None, torque_samples: int = 0):
        start = time.perf_counter()
        builders = BLOCKS + tuple(functools.partial(collision_block, spec=spec) for spec in shape.extra
                                  if isinstance(spec, CollisionSpec))
        if dynamics is not None:
            builders += (torque_limits(dynamics, torque_samples),)
        self._torque = dynamics is not None
        self.formulation = Formulation.build(shape, builders)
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

    def reduced_phase_one(self, solver: str) -> bool:
        """Whether phase 1 of ``solver`` keeps only ``Formulation.common_time_rows`` (not under
        torque limits: there it moved 4 of 56 dynamics-suite optima, 3 better, 1 worse)."""
        return solver in REDUCED_PHASE_ONE and not self._torque

    def get(self, solver: str, phase: str) -> tuple[IpoptSolver | SqpSolver, bool]:
        """The ``solver`` ("sqp" or "ipopt") of ``phase`` ("common_time", "free_time" or
        "random_start" or "retry": the free-time problem, IPOPT started cold), and whether this call
        built it."""
        key = (solver, "cold" if phase in _COLD_PHASES else phase)
        if key in self._built:
            return self._built[key], False
        start = time.perf_counter()
        form = self.formulation
        x, f, g = (form.common_time(self.reduced_phase_one(solver)) if phase == "common_time"
                   else (form.x, form.f, form.g))
        if solver == "sqp":
            built = SqpSolver(x, form.p, f, g, self._tolerance, self._max_iter)
        else:
            warm = phase == "free_time" and not form.shape.fixed_path  # a fixed path's time law starts cold
            first = {} if form.shape.segments <= SQP_MAX_SEGMENTS else (
                _IPOPT_FIRST_COMMON_TIME if phase == "common_time" else _IPOPT_FIRST)
            settings = {**(_WARM_START if warm else {}), **first,
                        **(torque_ipopt_settings(phase) if self._torque else {}),
                        **(_LIMITED_MEMORY if form.shape.extra else {})}
            built = IpoptSolver(x, form.p, f, g, self._tolerance, self._max_iter, settings)
        self._built[key] = built
        self.build_time_s += time.perf_counter() - start
        return built, True


#: (shape, tolerance, max_iter, (the dynamics' key, torque samples) or None) -> the solvers built for it
_CACHE: dict[tuple, _Solvers] = {}


def _solvers(shape: NlpShape, problem: Problem, options: BsplineNlpOptions) -> tuple[_Solvers, bool]:
    """The cached solvers of ``shape`` (with the torque block of ``problem``'s dynamics where it
    has torque limits) and whether this call built them."""
    dynamics = None if problem.torque is None else problem.inverse_dynamics()
    key = (shape, options.tolerance, options.max_iter,
           None if dynamics is None else (dynamics.key, options.torque_samples))
    fresh = key not in _CACHE
    if fresh:
        _CACHE[key] = _Solvers(shape, options.tolerance, options.max_iter, dynamics, options.torque_samples)
    return _CACHE[key], fresh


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
    ``duration_s``; ``free_time_retry`` (solver "auto", init "uniform", where phase 2 failed from its tilted start: the
    status of IPOPT run once more from phase 1's optimum itself, cold) and ``free_time_fallback`` =
    "common_time" where that failed too and phase 1's optimum, a member of the family with every limit held at
    the samples, is returned instead of a failure; the per-phase figures are those of the ``init`` start. With ``starts > 1``
    also ``starts`` (per start: ``duration_s`` or None, ``status``, ``iterations``) and
    ``best_start`` (the index of the returned one; 0 is the ``init`` start). A plan fails when
    every start failed, with the ``init`` start's message, except with ``init="ompl"``: a local
    search from a feasible start, it returns its last iterate made safe (``converged`` False) or,
    where that ends slower than the start, the start itself (``kept_decoupled``), plus
    ``decoupled`` (ompl-nlp's stats), ``backtrack`` and ``path_clearance_m``.
    """

    name = "bspline-nlp"
    stochastic = False
    Options = BsplineNlpOptions

    def __init__(self, **options):
        self.options = build_options(BsplineNlpOptions, options)
        o = self.options
        check_ranges(o, NLP_RANGES)
        if not 0.0 <= o.margin < 1.0:
            raise ValueError(f"option 'margin': expected 0 <= margin < 1, got {o.margin}")
        if not o.tolerance > 0:
            raise ValueError(f"option 'tolerance': expected a positive number, got {o.tolerance}")
        if o.init == "ga" and o.segments != GA_SEGMENTS:
            raise ValueError(f"option 'init': 'ga' needs segments={GA_SEGMENTS} (the GA's family), got {o.segments}")
        self.ompl = OmplOptions.from_option(o.ompl)
        self.stochastic = o.init in ("ga", "ompl") or o.starts > 1
        # the GA whose solution phase 2 starts from (built here so that its options are checked now)
        self._ga = (BSplineGAPlanner(**{ga: getattr(o, nlp) for ga, nlp in INNER_GA_OPTIONS.items()})
                    if o.init == "ga" else None)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        o = self.options
        if problem.torque is not None and (message := rest_violation(problem)):
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {}, message)
        decoupled = None
        if o.init == "ompl":
            decoupled = ompl_time_law(problem, seed, self.ompl, o)
            if isinstance(decoupled, str):
                return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {}, decoupled)
        segments = o.segments if decoupled is None else len(decoupled.Q) - 3
        extra = (CollisionSpec.of(problem, o.collision_samples, o.clearance_m),) if problem.obstacles else ()
        shape = NlpShape(problem.dof, segments, o.samples, o.per_joint, joint_space=bool(extra) or decoupled is not None,
                         extra=extra)
        solvers, fresh_shape = _solvers(shape, problem, o)
        run = _Run(solvers, problem, o, built_now=fresh_shape)
        if o.init == "ga":
            start_point = self._ga_start(problem, shape, seed, run.stats)
        elif decoupled is not None:
            run.stats.update(decoupled=decoupled.stats)
            x0 = _decision_vector(np.diff(decoupled.T), decoupled.Q[3:-3] - problem.q_start)
            start_point = lambda solver: (x0, None, None)  # noqa: E731
        else:
            start_point = run.common_time_start()
        if isinstance(start_point, str):
            best, message, stats = None, start_point, run.finish()
        else:
            solution, message = run.phase("free_time", start_point)
            stats = run.finish()
            if decoupled is not None:
                best = self._from_decoupled(problem, shape, decoupled, solution, message, stats)
            else:
                if message and run.common is not None and o.solver == "auto":  # from phase 1's optimum, cold
                    solution, message = run.phase("retry", lambda solver: (run.common.x, None, None))
                    stats["free_time_retry"] = message or solution.status
                    if message:  # phase 1's optimum is a member of the family too
                        solution, message = run.common, ""
                        stats["free_time_fallback"] = "common_time"
                best = None if message else _Candidate.of(problem, shape, solution)
        if o.starts > 1:
            best = self._random_starts(problem, shape, solvers, seed, stats, best)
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

    def _from_decoupled(self, problem: Problem, shape: NlpShape, decoupled: TimedSpline, solution: Solution,
                        message: str, stats: dict) -> "_Candidate":
        """The coupled solution from the decoupled start: a local search from a feasible point, so
        an unconverged phase 2 (``message``) still gives its last iterate, made safe (the decoupled
        path where it leaves the joint range; kept clear between samples, slowed onto the limits),
        and a result slower than the start gives the start (``kept_decoupled``)."""
        stats["converged"] = not message
        T, Q = _control_points(problem, shape, solution.x)
        if message and not _inside_joint_range(problem, Q):
            T, Q = decoupled.T, decoupled.Q
        T, Q = self._kept_clear(problem, decoupled, T, Q, stats)
        found = _Candidate.measured(problem, T, Q, solution.solver, solution.status)
        stats["kept_decoupled"] = found.duration > decoupled.stats["duration_s"]
        if stats["kept_decoupled"]:
            found = _Candidate.measured(problem, decoupled.T, decoupled.Q, solution.solver, solution.status)
        return found

    def _kept_clear(self, problem: Problem, decoupled: TimedSpline, T: np.ndarray, Q: np.ndarray, stats: dict):
        """(T, Q) if the path Q is certified clear of the obstacles between its samples, else the
        path moved back towards the decoupled one, Q(a) = Q_d + a (Q - Q_d) with the largest a of
        BACKTRACK that is, re-timed by :func:`time_law` (a = 0 is the decoupled solution)."""
        stats["path_clearance_m"] = certified_clearance(problem, Q, PATH_CLEARANCE_M).lower_bound
        if stats["path_clearance_m"] >= PATH_CLEARANCE_M:
            stats["backtrack"] = 1.0
            return T, Q
        for fraction in BACKTRACK:
            moved = decoupled.Q + fraction * (Q - decoupled.Q)
            if certified_clearance(problem, moved, PATH_CLEARANCE_M).lower_bound >= PATH_CLEARANCE_M:
                timed = time_law(problem, moved, self.options)
                if not isinstance(timed, str):
                    stats.update(backtrack=fraction, path_clearance_m=certified_clearance(problem, moved, PATH_CLEARANCE_M).lower_bound)
                    return timed.T, moved
        stats.update(backtrack=0.0, path_clearance_m=certified_clearance(problem, decoupled.Q, PATH_CLEARANCE_M).lower_bound)
        return decoupled.T, decoupled.Q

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

    def __init__(self, solvers: _Solvers, problem: Problem, options: BsplineNlpOptions, built_now: bool,
                 path: np.ndarray | None = None):
        self.solvers, self.problem, self.options = solvers, problem, options
        form = solvers.formulation
        self.path = path  # the ratios of a fixed path
        self.parameters = form.parameters(problem, path)
        self.bounds = form.bounds(problem, options.margin)
        self.built_now = built_now
        self.stats: dict = {"iterations": 0, "solve_time_s": 0.0}
        self.common: Solution | None = None  # phase 1's optimum as a full decision vector, once solved

    def finish(self) -> dict:
        self.stats.update(build_time_s=self.solvers.build_time_s, built_now=self.built_now)
        return self.stats

    def order(self, phase: str) -> tuple[str, ...]:
        """The solvers ``phase`` tries, in order, until one succeeds (``auto``: IPOPT alone under
        torque limits, where the SQP failed or found worse optima; docs/methods.md#torque-limits).
        A random start (and the retry of a failed phase 2) is IPOPT's alone: the SQP fails at once
        from such starts (docs/methods.md)."""
        o = self.options
        if phase in _COLD_PHASES:
            return ("ipopt",)
        shape = self.solvers.formulation.shape
        if o.solver == "auto":
            return ("sqp", "ipopt") if (shape.segments <= SQP_MAX_SEGMENTS and not shape.extra
                                        and self.problem.torque is None) else ("ipopt",)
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
            solution = solver.solve(x0, self._phase_one_rows(bounds, name) if phase == "common_time" else bounds,
                                    self.parameters, *multipliers)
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

    def _phase_one_rows(self, bounds: dict, solver: str) -> dict:
        """``bounds`` with lbg and ubg of the rows phase 1 of ``solver`` keeps."""
        if not self.solvers.reduced_phase_one(solver):
            return bounds
        rows = self.solvers.formulation.common_time_rows()
        return {**bounds, "lbg": bounds["lbg"][rows], "ubg": bounds["ubg"][rows]}

    def common_time_start(self):
        """Phase 1 from the uniform guess, then phase 2's start for each solver, or why not.

        Phase 2 starts from the phase-1 optimum (a symmetric saddle of the full problem) with
        its time law tilted by :data:`TILT`, scaled back strictly inside the sampled limits (an
        infeasible start cost IPOPT up to 205 iterations; docs/methods.md)."""
        form = self.solvers.formulation
        shape = form.shape
        ratios = np.tile(bspline.uniform_ratios(shape.free)[:, None], (1, shape.ratio_columns))
        if shape.fixed_path:
            ratios = None
        elif shape.joint_space:  # the straight line as joint offsets
            ratios = ratios * self.problem.displacement
        step = _GUESS_SLACK * self._time_scale(_decision_vector(np.ones(shape.increments), ratios))
        self.stats["initial_duration_s"] = _duration(np.full(shape.increments, step))
        common, message = self.phase("common_time", lambda solver: (_decision_vector(np.array([step]), ratios),))
        if message:
            return message
        self.stats["common_time_duration_s"] = _duration(np.full(shape.increments, common.x[0]))
        self.common = replace(common, x=np.concatenate([np.full(shape.increments, common.x[0]), common.x[1:]]))
        lam_x = np.concatenate([np.zeros(shape.increments), common.lam_x[1:]])
        lam_g = (form.common_time_multipliers(common.lam_g) if self.solvers.reduced_phase_one(common.solver)
                 else common.lam_g)

        def start(solver: str):
            x0 = self.common.x.copy()
            x0[:shape.increments] *= _tilt(shape.increments, TILT[solver])
            x0[:shape.increments] *= _START_SLACK * self._time_scale(x0)
            return x0, lam_g, lam_x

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
        return cls.measured(problem, T, Q, solution.solver, solution.status)

    @classmethod
    def measured(cls, problem: Problem, T: np.ndarray, Q: np.ndarray, solver: str, status: str) -> "_Candidate":
        """Control points T (n,) s and Q (n, dof) rad re-measured and slowed onto the limits."""
        T, exact_check = _onto_exact_limits(problem, T, Q)
        torque_check = None
        if problem.torque is not None:
            T, torque_check = _onto_torque_limits(problem, T, Q)
        return cls(T, Q, float(bspline.knot_times(T)[-1] - bspline.knot_times(T)[0]), exact_check, torque_check,
                   solver, status)


def _inside_joint_range(problem: Problem, Q: np.ndarray) -> bool:
    """Whether every control point of ``Q`` (n, dof) is inside the joint range (so is the path)."""
    limits = problem.robot.limits
    return bool(np.all((Q >= limits.position_lower) & (Q <= limits.position_upper)))


def _onto_exact_limits(problem: Problem, T: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, dict]:
    """The solution re-measured with its maxima (:mod:`methods.spline_maxima` on a grid of
    :data:`EXACT_CHECK_SAMPLES` u per segment, Newton-refined): the limits are imposed only at the
    samples, so where a maximum between them exceeds a limit, T is slowed down just onto it
    (velocity, acceleration, jerk scale as 1/c, 1/c^2, 1/c^3).

    Returns
    -------
    T : (n,) s ;  check : dict, JSON-ready: ``ratios`` (exact maximum / limit over the joints,
        before any rescale) and ``time_rescale`` (the factor applied, 1 when none was needed)
    """
    maxima = spline_maxima.population_maxima(T[None], Q[None], EXACT_CHECK_SAMPLES)  # each (1, dof), rad/s^k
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


def _decision_vector(increments: np.ndarray, ratios: np.ndarray | None) -> np.ndarray:
    """x from increments (s) and ratios (free, ratio_columns; None for a fixed path)."""
    path = np.zeros(0) if ratios is None else np.asarray(ratios, dtype=float).ravel(order="F")
    return np.concatenate([np.maximum(increments, MIN_INCREMENT_S), path])


def _duration(increments: np.ndarray) -> float:
    """Duration of the time law with these increments, s."""
    return float(bspline.knot_times(bspline.time_control_points(increments))[-1])


def _control_points(problem: Problem, shape: NlpShape, x: np.ndarray,
                    path: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """T (n,) s and Q (n, dof) rad of the free-time decision vector ``x`` (and ``path``, the
    ratios of a fixed path)."""
    increments = x[:shape.increments]
    ratios = path if shape.fixed_path else x[shape.increments:].reshape((shape.free, shape.ratio_columns), order="F")
    unit = 1.0 if shape.joint_space else problem.displacement
    interior = problem.q_start + ratios * unit  # (free, dof), ratios broadcast if shared
    return bspline.time_control_points(increments), bspline.clamped_control_points(problem.q_start, problem.q_goal, interior)


def _ga_parameters(problem: Problem, shape: NlpShape, trajectory) -> tuple[np.ndarray, np.ndarray]:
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


#: a coupled path must be certified at least this far from the obstacles between its samples, m
PATH_CLEARANCE_M = 1e-4
#: the fractions of the way from the decoupled path to the coupled one tried, largest first
BACKTRACK = (0.75, 0.5, 0.25, 0.1)


@dataclass(frozen=True)
class TimedSpline:
    """A B-spline path and its time law: T (n,) s, Q (n, dof) rad, and what made them."""

    T: np.ndarray
    Q: np.ndarray
    stats: dict


def time_law(problem: Problem, Q: np.ndarray, options: BsplineNlpOptions) -> TimedSpline | str:
    """The shortest time law of the fixed path with joint control points ``Q`` (n, dof) under the
    problem's limits: the NLP over the time increments only (both phases, the same solvers and
    margin as bspline-nlp). Returns why not, in words, if it fails."""
    shape = NlpShape(problem.dof, len(Q) - 3, options.samples, False, joint_space=True, fixed_path=True)
    solvers, fresh = _solvers(shape, problem, options)
    run = _Run(solvers, problem, options, built_now=fresh, path=Q[3:-3] - problem.q_start)
    start_point = run.common_time_start()
    if isinstance(start_point, str):
        return start_point
    # from the tilted phase-1 optimum, without its multipliers: IPOPT's warm start took 300
    # iterations where a cold one takes 40 (docs/methods.md#ompl-nlp)
    solution, message = run.phase("free_time", lambda solver: start_point(solver)[:1])
    if message:
        return message
    T, _ = _control_points(problem, shape, solution.x, run.path)
    stats = {**run.finish(), "solver": solution.solver, "status": solution.status}
    T, stats["exact_check"] = _onto_exact_limits(problem, T, Q)
    if problem.torque is not None:
        T, stats["torque_check"] = _onto_torque_limits(problem, T, Q)
    return TimedSpline(T, Q, stats)


def ompl_time_law(problem: Problem, seed: int, ompl: OmplOptions, options: BsplineNlpOptions) -> TimedSpline | str:
    """``ompl-nlp``: OMPL's path for ``seed``, the B-spline through it (``options.segments``
    segments, or 2, 4, ... times as many), and its time law. Returns why not, in words."""
    started = time.perf_counter()
    try:
        path = plan_path(problem, seed, ompl)
        spline = smooth_path(problem, path.waypoints, ompl.margin_m / 2, segments=options.segments)
    except (PathFailure, SplineFailure) as error:
        return str(error)
    path_time = time.perf_counter() - started
    timed = time_law(problem, spline.control_points, options)
    if isinstance(timed, str):
        return f"the time law of the OMPL path failed: {timed}"
    stats = {**path.stats, "spline_time_s": path_time - path.stats["path_time_s"], "segments": spline.segments,
             "path_clearance_m": None if spline.clearance is None else spline.clearance.lower_bound,
             "time_law": timed.stats, "duration_s": float(bspline.knot_times(timed.T)[-1] - bspline.knot_times(timed.T)[0])}
    return TimedSpline(timed.T, timed.Q, stats)

