"""bspline-nlp: the optimum of the GA's own parametrisation, by CasADi (SQP or IPOPT).

The decision variables are exactly those of ``bspline-ga`` (:mod:`methods.bspline_ga`): a
clamped (rest-to-rest) uniform cubic B-spline with ``segments`` segments whose interior control
points are ratios of the way from start to goal (shared by every joint, or per joint with
``per_joint``), and the positive increments of its time control points
(:mod:`methods.nlp_decision_vector`). The NLP minimises the duration subject to the velocity,
acceleration and jerk limits (times ``1 - margin``) at ``samples`` u per segment, both sides of
every knot included, and the joint range (:mod:`methods.nlp_formulation`), and where the problem
has torque limits the torques at the same samples (:mod:`methods.nlp_torque`).

It solves in two phases from a uniform guess (a common time step, then every increment free,
from the tilted phase-1 optimum scaled back onto the limits; :mod:`methods.nlp_phases`, each
phase by the SQP or IPOPT of :mod:`methods.nlp_solvers`), or from the GA's solution of the same
seed with ``init="ga"``, and re-measures the solution between the samples, slowed onto any limit
it exceeds (:mod:`methods.nlp_recheck`). Around obstacles the free control points are joint
offsets and a collision block keeps the path's covering balls ``clearance_m`` from the obstacles
(:mod:`methods.nlp_collision`); ``init="ompl"`` starts from ``ompl-nlp``'s decoupled solution
(:mod:`methods.nlp_time_law`) and keeps the coupled path clear between its samples
(:mod:`methods.nlp_from_decoupled`). The CasADi problem is built once per shape and cached; the
problem data are its parameters, so the same problem and options give the same result whatever
was planned before.

Usage: ``BsplineNlpPlanner(segments=10).plan(problem)``; every option is a field of
:class:`methods.nlp_options.BsplineNlpOptions`. The formulation, the strategy and the
measurements behind it: ``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

import time

import numpy as np

from methods import bspline
from methods.bspline_ga import BSplineGAPlanner
from methods.ga_layouts import SEGMENTS as GA_SEGMENTS
from methods.nlp_collision import CollisionSpec
from methods.nlp_decision_vector import decision_vector, ga_parameters
from methods.nlp_formulation import NlpShape
from methods.nlp_from_decoupled import from_decoupled
from methods.nlp_options import INNER_GA_OPTIONS, NLP_RANGES, BsplineNlpOptions
from methods.nlp_phases import Run, Solvers, cached_solvers
from methods.nlp_recheck import Candidate
from methods.nlp_time_law import ompl_time_law
from methods.ompl_path import OmplOptions
from methods.options import build_options, check_ranges
from methods.plan import Plan, PlanStatus
from methods.problem import Problem
from methods.torque_scaling import rest_violation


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
        solvers, fresh_shape = cached_solvers(shape, problem, o)
        run = Run(solvers, problem, o, built_now=fresh_shape)
        if o.init == "ga":
            start_point = self._ga_start(problem, shape, seed, run.stats)
        elif decoupled is not None:
            run.stats.update(decoupled=decoupled.stats)
            x0 = decision_vector(np.diff(decoupled.T), decoupled.Q[3:-3] - problem.q_start)
            start_point = lambda solver: (x0, None, None)  # noqa: E731
        else:
            start_point = run.common_time_start()
        if isinstance(start_point, str):
            best, message, stats = None, start_point, run.finish()
        else:
            solution, message = run.phase("free_time", start_point)
            stats = run.finish()
            if decoupled is not None:
                best = from_decoupled(problem, shape, decoupled, solution, message, stats, o)
            else:
                if message and run.common is not None and o.solver == "auto":  # from phase 1's optimum, cold
                    solution, message = run.phase("retry", lambda solver: (run.common.x, None, None))
                    stats["free_time_retry"] = message or solution.status
                    if message:  # phase 1's optimum is a member of the family too
                        solution, message = run.common, ""
                        stats["free_time_fallback"] = "common_time"
                best = None if message else Candidate.of(problem, shape, solution)
        if o.starts > 1:
            best = self._random_starts(problem, shape, solvers, seed, stats, best)
        if best is None:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats, message)
        stats.update(solver=best.solver, status=best.status, **best.checks)
        trajectory = bspline.ParametricBSplineTrajectory(best.T, best.Q)
        stats["duration_s"] = trajectory.duration
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)

    def _random_starts(self, problem: Problem, shape: NlpShape, solvers: Solvers, seed: int, stats: dict,
                       best: Candidate | None) -> Candidate | None:
        """Phase 2 from ``starts - 1`` random starts drawn from ``seed`` (after the ``init``
        start, whose result is ``best``); the shortest solution, recorded in ``stats``."""
        rng = np.random.default_rng(seed)
        record = [{"duration_s": None if best is None else best.duration, "status": stats.get("free_time_status"),
                   "iterations": stats["iterations"]}]
        stats["best_start"] = 0 if best is not None else None
        for index in range(1, self.options.starts):
            run = Run(solvers, problem, self.options, built_now=False)
            x0 = run.random_start(rng)
            solution, message = run.phase("random_start", lambda solver: (x0, None, None))
            found = None if message else Candidate.of(problem, shape, solution)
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
        x0 = decision_vector(*ga_parameters(problem, shape, ga_plan.trajectory))
        return lambda solver: (x0, None, None)

