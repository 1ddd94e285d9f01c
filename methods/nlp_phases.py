"""bspline-nlp's solves: the solvers cached per shape, and one plan's phases and solver order.

:class:`Solvers` holds the :class:`~methods.nlp_formulation.Formulation` of one
:class:`~methods.nlp_formulation.NlpShape` (with the collision and torque blocks it needs) and
builds each solver (:mod:`methods.nlp_solvers`) on first use; :func:`cached_solvers` keeps one
per shape, tolerance, iteration limit and dynamics for the life of the process, so the problem
data are parameters and nothing is built twice. :class:`Run` is one plan's solves: phase 1 (a
common time step, from a uniform guess strictly inside the sampled limits), the start of phase 2
(the tilted phase-1 optimum, scaled back inside the limits), random starts, and each phase's
solvers in order (``solver="auto"``: the SQP, then IPOPT where it fails), with their figures in
``stats``. Why these phases, tilts and settings: ``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

import functools
import time
from dataclasses import replace

import casadi
import numpy as np

from methods import bspline
from methods.nlp_collision import CollisionSpec, collision_block
from methods.nlp_decision_vector import decision_vector
from methods.nlp_formulation import BLOCKS, MIN_INCREMENT_S, Formulation, NlpShape
from methods.nlp_options import BsplineNlpOptions
from methods.nlp_solvers import IpoptSolver, Solution, SqpSolver
from methods.nlp_torque import torque_ipopt_settings, torque_limits
from methods.problem import Problem

#: relative tilt of the phase-1 time law before IPOPT's phase 2 (first increment -tilt, last
#: +tilt; docs/methods.md: IPOPT's basin hardly depends on it)
IPOPT_TILT = 0.02

#: the same before the SQP's phase 2, per Hessian (:attr:`Solvers.sqp_hessian`; its basin
#: depends on both: docs/methods.md)
SQP_TILT = {"exact": 0.3, "bfgs": 0.22}

#: the SQP's QP solver per phase (``methods.nlp_solvers.QP_SOLVERS``). Phase 1's multipliers
#: decide which optimum phase 2 ends in, and qpOASES's (one vertex of the degenerate multiplier
#: set) are the ones the tilt was chosen with: with DAQP's, 13 of 81 tasks ended elsewhere (9
#: worse). Phase 2's QPs with DAQP (measured with the exact Hessian): the same optima on all 81
#: tasks, the plan 0.77 of the time at 7 segments and 0.67 at 10 (a cold qpOASES start's first QP
#: there: 5.3 ms; docs/methods.md)
SQP_QP_SOLVER = {"common_time": "qpoases", "free_time": "daqp"}

#: the largest segment count at which the SQP approximates the Hessian (BFGS) instead of
#: evaluating it. At 7 segments: the plan in about half the time on 81 tasks (paper, random,
#: robots), no IPOPT fallback where the exact Hessian had 9, and the same optimum or a better one
#: than IPOPT on every task; on 100 tasks drawn afresh 6 worse than IPOPT against 17 with the
#: exact Hessian. At 10 segments it ended worse than the exact Hessian on 33 of the 81
#: (docs/methods.md)
SQP_BFGS_MAX_SEGMENTS = 7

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


class Solvers:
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

    @property
    def sqp_hessian(self) -> str:
        """The SQP's Hessian in both phases (:data:`methods.nlp_solvers.HESSIANS`): "bfgs" up to
        :data:`SQP_BFGS_MAX_SEGMENTS` segments, else "exact"."""
        return "bfgs" if self.formulation.shape.segments <= SQP_BFGS_MAX_SEGMENTS else "exact"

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
            built = SqpSolver(x, form.p, f, g, self._tolerance, self._max_iter, SQP_QP_SOLVER[phase],
                              self.sqp_hessian)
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
_CACHE: dict[tuple, Solvers] = {}


def cached_solvers(shape: NlpShape, problem: Problem, options: BsplineNlpOptions) -> tuple[Solvers, bool]:
    """The cached solvers of ``shape`` (with the torque block of ``problem``'s dynamics where it
    has torque limits) and whether this call built them."""
    dynamics = None if problem.torque is None else problem.inverse_dynamics()
    key = (shape, options.tolerance, options.max_iter,
           None if dynamics is None else (dynamics.key, options.torque_samples))
    fresh = key not in _CACHE
    if fresh:
        _CACHE[key] = Solvers(shape, options.tolerance, options.max_iter, dynamics, options.torque_samples)
    return _CACHE[key], fresh


class Run:
    """One plan's solves: the phases, the solver order and the bookkeeping in ``stats``."""

    def __init__(self, solvers: Solvers, problem: Problem, options: BsplineNlpOptions, built_now: bool,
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
            if name == "sqp":
                self.stats[f"{phase}_hessian"] = solver.hessian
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
        its time law tilted (:data:`SQP_TILT`, :data:`IPOPT_TILT`), scaled back strictly inside
        the sampled limits (an infeasible start cost IPOPT up to 205 iterations; docs/methods.md)."""
        form = self.solvers.formulation
        shape = form.shape
        ratios = np.tile(bspline.uniform_ratios(shape.free)[:, None], (1, shape.ratio_columns))
        if shape.fixed_path:
            ratios = None
        elif shape.joint_space:  # the straight line as joint offsets
            ratios = ratios * self.problem.displacement
        step = _GUESS_SLACK * self._time_scale(decision_vector(np.ones(shape.increments), ratios))
        self.stats["initial_duration_s"] = _duration(np.full(shape.increments, step))
        common, message = self.phase("common_time", lambda solver: (decision_vector(np.array([step]), ratios),))
        if message:
            return message
        self.stats["common_time_duration_s"] = _duration(np.full(shape.increments, common.x[0]))
        self.common = replace(common, x=np.concatenate([np.full(shape.increments, common.x[0]), common.x[1:]]))
        lam_x = np.concatenate([np.zeros(shape.increments), common.lam_x[1:]])
        lam_g = (form.common_time_multipliers(common.lam_g) if self.solvers.reduced_phase_one(common.solver)
                 else common.lam_g)

        def start(solver: str):
            x0 = self.common.x.copy()
            tilt = SQP_TILT[self.solvers.sqp_hessian] if solver == "sqp" else IPOPT_TILT
            x0[:shape.increments] *= _tilt(shape.increments, tilt)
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
        x0 = decision_vector(increments, ratios)
        x0[:shape.increments] *= _START_SLACK * self._time_scale(x0)
        return np.concatenate([np.maximum(x0[:shape.increments], MIN_INCREMENT_S), x0[shape.increments:]])

    def _time_scale(self, x: np.ndarray) -> float:
        """The factor on the increments of ``x`` that puts its sampled kinematic (and torque) rows
        on the limits."""
        g, static = self.solvers.constraints(x, self.parameters)
        return self.solvers.formulation.time_scale(g, self.options.margin, static)


def _tilt(count: int, tilt: float) -> np.ndarray:
    """(count,) factors from 1 - tilt to 1 + tilt, linear in the index."""
    return 1.0 + tilt * np.linspace(-1.0, 1.0, count)


def _duration(increments: np.ndarray) -> float:
    """Duration of the time law with these increments, s."""
    return float(bspline.knot_times(bspline.time_control_points(increments))[-1])
