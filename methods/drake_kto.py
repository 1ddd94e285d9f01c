"""Drake's KinematicTrajectoryOptimization: a B-spline path and its duration, optimised together.

The trajectory is ``q(t) = r(t / T)`` with ``r`` a clamped B-spline of ``order`` with
``control_points`` control points (joint space, ``num_positions = dof``) on a knot vector in
[0, 1] (``knots``: "graded", the default, spaces the interior knots as cos-Chebyshev points, so
they are dense near both ends where a rest-to-rest motion ramps up and down; "uniform" is KTO's
own clamped uniform vector) and ``T`` a decision variable. The program minimises ``T`` subject to

- ``r(0) = q_start``, ``r(1) = q_goal`` and zero path velocity and acceleration at both ends
  (hence zero joint velocity and acceleration: rest to rest);
- joint position, velocity, acceleration and jerk bounds (Drake's ``Add*Bounds``): these bound
  the control points of the derivative splines, which by the convex-hull property bounds the
  derivatives at every time, not only at samples;
- where the problem has torque limits, Drake's ``AddEffortBoundsAtNormalizedTimes`` on the
  robot's plant with the payload welded to the flange, at ``effort_samples`` uniform normalised
  times (the convex-hull argument does not hold for torques: between those times the judge may
  find them exceeded).

The path is searched freely (every control point of every joint), not only along the straight
joint line. The initial guess is the straight line with clamped ends, its duration the shortest
for which that line satisfies the bounds (the same convex-hull test): a feasible start. Around
obstacles Drake's ``MinimumDistanceLowerBoundConstraint`` (SceneGraph's signed distances of the
robot's capsules to the obstacles, :mod:`robots.drake_scene`) keeps ``clearance_m`` at
``collision_samples`` values of s per knot span, and ``init = "ompl"`` starts from ``ompl-nlp``'s
solution for the same seed (least-squares fitted on this spline's basis) instead of the line. Why
graded knots and 20 control points (a velocity-bound motion loses 25 % with 10 uniform ones):
``docs/methods.md#drake-kto``.

``Plan.stats``: ``solver`` (Drake's solver name), ``success``, ``solution_result`` (Drake's
SolutionResult), ``solver_status`` (SNOPT's exit code or IPOPT's status), ``initial_duration_s``,
``order``, ``control_points``. Drake's solver details carry no iteration count. A solver failure
is a FAILED plan with that status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from methods.ompl_path import OmplOptions
from methods.options import MAX_CLEARANCE_M, MAX_COLLISION_SAMPLES, build_options, check_ranges
from methods import bspline
from methods.plan import Plan, PlanStatus, stationary_plan
from methods.problem import Problem

if TYPE_CHECKING:
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.trajectories import BsplineTrajectory

# pydrake is imported where it is used: importing it costs ~0.5 s, which every `import methods`
# would otherwise pay

#: pairs closer than the clearance plus this enter Drake's minimum-distance constraint, m
INFLUENCE_M = 0.05

#: the shortest duration of the initial guess, s (a motion of zero length still needs T > 0)
_MIN_GUESS_DURATION = 1e-3


#: upper bounds of :class:`DrakeKtoOptions`' numbers (the lower ones depend on ``order``: checked in turn)
KTO_RANGES = {
    "order": (None, 16),  # a degree-15 B-spline: far past any jerk-limited use, and its basis ill-conditioned
    # the program's variables and its velocity, acceleration and jerk constraints grow as control
    # points x joints: 1,000 is 50 times the default
    "control_points": (None, 1000),
    "effort_samples": (None, 10_000),  # one inverse-dynamics constraint (and its gradient) per sample
    "collision_samples": (None, MAX_COLLISION_SAMPLES),
    "clearance_m": (None, MAX_CLEARANCE_M),
}


@dataclass(frozen=True)
class DrakeKtoOptions:
    """Options of :class:`DrakeKtoPlanner`.

    Attributes
    ----------
    order : B-spline order (4 = cubic, piecewise-constant jerk); at least 4
    control_points : number of B-spline control points; at least ``order``
    knots : "graded" (interior knots at cos-Chebyshev points, dense near the ends) or "uniform"
    solver : "snopt" or "ipopt"; None (the default) is SNOPT where Drake's build has it, else IPOPT
    effort_samples : normalised times, uniform in [0, 1] with both ends, at which torque limits
        are imposed (problems with torque limits only); at least 2
    init : "line" (the straight joint line) or "ompl" (``ompl-nlp``'s solution for the seed)
    ompl : the OMPL path's options for ``init="ompl"`` (``methods.ompl_path.OmplOptions``)
    clearance_m : around obstacles, the signed distance every capsule keeps at the samples, m
    collision_samples : values of s per knot span (its start included) where it is kept
    """

    order: int = 4
    control_points: int = 20
    knots: Literal["graded", "uniform"] = "graded"
    solver: Literal["snopt", "ipopt"] | None = None
    effort_samples: int = 50
    init: Literal["line", "ompl"] = "line"
    ompl: dict = field(default_factory=dict)
    clearance_m: float = 0.005
    collision_samples: int = 3


class DrakeKtoPlanner:
    """Minimum-duration B-spline trajectory by ``pydrake.planning.KinematicTrajectoryOptimization``."""

    name = "drake-kto"
    stochastic = False
    Options = DrakeKtoOptions

    def __init__(self, **options):
        self.options = build_options(DrakeKtoOptions, options)
        check_ranges(self.options, KTO_RANGES)
        if self.options.order < 4:
            raise ValueError(f"option 'order': a jerk bound needs order >= 4, got {self.options.order}")
        if self.options.control_points < self.options.order:
            raise ValueError(f"option 'control_points': at least the order ({self.options.order}), "
                             f"got {self.options.control_points}")
        if self.options.effort_samples < 2:
            raise ValueError(f"option 'effort_samples': at least 2, got {self.options.effort_samples}")
        if self.options.collision_samples < 1:
            raise ValueError(f"option 'collision_samples': at least 1, got {self.options.collision_samples}")
        if not self.options.clearance_m >= 0:
            raise ValueError(f"option 'clearance_m': expected a number >= 0, got {self.options.clearance_m}")
        self.ompl = OmplOptions.from_option(self.options.ompl)
        self.stochastic = self.options.init == "ompl"
        from pydrake.solvers import IpoptSolver, SnoptSolver

        name = self.options.solver or ("snopt" if SnoptSolver().available() else "ipopt")
        self._solver = {"snopt": SnoptSolver, "ipopt": IpoptSolver}[name]()
        if not (self._solver.available() and self._solver.enabled()):
            raise ValueError(f"option 'solver': {name} is not available in this Drake build")

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        start = time.perf_counter()
        if problem.is_stationary:  # SNOPT fails on a zero-length move; no motion is optimal
            return stationary_plan(problem, start)
        if problem.torque is not None and problem.robot.limits.torque is None:
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, {},
                        "the robot's URDF gives no effort limits, so its Drake plant has no actuators to bound")
        knots = knot_vector(self.options.order, self.options.control_points, self.options.knots)
        stats = {}
        if self.options.init == "ompl":
            guess = self._ompl_guess(problem, seed, knots, stats)
            if isinstance(guess, str):
                return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats, guess)
        else:
            guess = straight_line_guess(problem, self.options.order, self.options.control_points, knots)
        optimization = self._program(problem, guess)
        keep = self._keep_clear(problem, optimization, knots) if problem.obstacles else None
        result = self._solver.Solve(optimization.prog())
        stats = {**stats, "solver": result.get_solver_id().name(), "success": bool(result.is_success()),
                 "solution_result": result.get_solution_result().name,
                 "solver_status": _solver_status(result.get_solver_details()),
                 "initial_duration_s": guess.end_time(),
                 "order": self.options.order, "control_points": self.options.control_points,
                 "effort_samples": self.options.effort_samples if problem.torque is not None else 0,
                 "knots": self.options.knots}
        if not result.is_success():
            return Plan(None, time.perf_counter() - start, PlanStatus.FAILED, stats,
                        f"{stats['solver']} failed: {stats['solution_result']} (status {stats['solver_status']})")
        trajectory = DrakeBsplineTrajectory(optimization.ReconstructTrajectory(result))
        del keep  # the scene outlives the solve
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)

    def _keep_clear(self, problem: Problem, optimization, knots: np.ndarray):
        """Add the clearance constraint at ``collision_samples`` values of s per knot span;
        returns what must outlive the solve (the Drake scene and the constraint)."""
        from pydrake.multibody.inverse_kinematics import MinimumDistanceLowerBoundConstraint

        from robots.drake_scene import build_scene

        scene = build_scene(problem.robot, problem.obstacles)
        constraint = MinimumDistanceLowerBoundConstraint(scene.plant, self.options.clearance_m, scene.plant_context,
                                                         influence_distance_offset=INFLUENCE_M)
        spans = np.unique(knots)
        fractions = np.arange(self.options.collision_samples) / self.options.collision_samples
        for low, high in zip(spans[:-1], spans[1:]):
            for s in low + fractions * (high - low):
                if 0 < s < 1:  # the ends are the task's, clear already
                    optimization.AddPathPositionConstraint(constraint, float(s))
        return scene, constraint

    def _ompl_guess(self, problem: Problem, seed: int, knots: np.ndarray, stats: dict):
        """ompl-nlp's solution for ``seed`` fitted on this spline's basis (least squares over 20
        samples per knot span, three control points clamped at each end), or why there is none."""
        from pydrake.math import BsplineBasis
        from pydrake.trajectories import BsplineTrajectory

        from methods.nlp_options import BsplineNlpOptions
        from methods.nlp_time_law import ompl_time_law

        decoupled = ompl_time_law(problem, seed, self.ompl, BsplineNlpOptions(segments=20, samples=8))
        if isinstance(decoupled, str):
            return decoupled
        stats["decoupled"] = decoupled.stats
        timed = bspline.ParametricBSplineTrajectory(decoupled.T, decoupled.Q)
        basis = BsplineBasis(self.options.order, list(knots))
        s = np.unique(np.concatenate([np.linspace(a, b, 20) for a, b in zip(np.unique(knots)[:-1], np.unique(knots)[1:])]))
        values = np.array([[basis.EvaluateBasisFunctionI(i, float(x)) for i in range(basis.num_basis_functions())]
                           for x in s])  # (K, n)
        q = timed.evaluate(s * timed.duration)[0]  # (K, dof)
        fixed = np.zeros((basis.num_basis_functions(), problem.dof))
        fixed[:3], fixed[-3:] = problem.q_start, problem.q_goal
        free = slice(3, basis.num_basis_functions() - 3)
        inner, *_ = np.linalg.lstsq(values[:, free], q - values @ fixed, rcond=None)
        fixed[free] = inner
        return BsplineTrajectory(BsplineBasis(self.options.order, list(knots * timed.duration)),
                                 [row.reshape(-1, 1) for row in fixed])

    def _program(self, problem: Problem, guess: BsplineTrajectory) -> KinematicTrajectoryOptimization:
        """The optimisation program of ``problem``, starting from ``guess``."""
        from pydrake.math import BsplineBasis
        from pydrake.planning import KinematicTrajectoryOptimization
        from pydrake.trajectories import BsplineTrajectory

        unit_knots = np.asarray(guess.basis().knots()) / guess.end_time()
        optimization = KinematicTrajectoryOptimization(
            BsplineTrajectory(BsplineBasis(self.options.order, list(unit_knots)), guess.control_points()))
        limits = problem.robot.limits
        rest = np.zeros(problem.dof)
        optimization.AddDurationCost(1.0)
        optimization.AddPositionBounds(limits.position_lower, limits.position_upper)
        optimization.AddVelocityBounds(-problem.velocity, problem.velocity)
        optimization.AddAccelerationBounds(-problem.acceleration, problem.acceleration)
        optimization.AddJerkBounds(-problem.jerk, problem.jerk)
        if problem.torque is not None:
            plant = problem.robot.plant(problem.payload)
            optimization.AddEffortBoundsAtNormalizedTimes(
                plant, np.linspace(0.0, 1.0, self.options.effort_samples), -problem.torque, problem.torque)
        for s, q in ((0.0, problem.q_start), (1.0, problem.q_goal)):
            optimization.AddPathPositionConstraint(q, q, s)
            optimization.AddPathVelocityConstraint(rest, rest, s)
            optimization.AddPathAccelerationConstraint(rest, rest, s)
        optimization.SetInitialGuess(guess)
        return optimization


def knot_vector(order: int, count: int, kind: str) -> np.ndarray:
    """The clamped knot vector on [0, 1] of a B-spline of ``order`` with ``count`` control points.

    Parameters
    ----------
    kind : "uniform", or "graded": the ``count - order`` interior knots at ``(1 - cos(pi u)) / 2``
        for u uniform, i.e. dense near both ends

    Returns
    -------
    (count + order,) non-decreasing, ``order`` zeros first and ``order`` ones last
    """
    u = np.linspace(0.0, 1.0, count - order + 2)
    inner = 0.5 - 0.5 * np.cos(np.pi * u) if kind == "graded" else u
    inner[0], inner[-1] = 0.0, 1.0
    return np.concatenate([np.zeros(order - 1), inner, np.ones(order - 1)])


def straight_line_guess(problem: Problem, order: int, count: int, knots=None) -> BsplineTrajectory:
    """The straight joint line as a clamped B-spline on ``knots`` (default uniform), at rest at
    both ends, with the shortest duration whose derivative control points satisfy the problem's
    limits.

    The first three control points are ``q_start``, the last three ``q_goal`` (zero velocity and
    acceleration at the ends), the others evenly spaced between. The derivative control points
    of a spline on [0, T] scale as 1/T, 1/T^2, 1/T^3, which gives that duration in closed form.

    Returns
    -------
    BsplineTrajectory on [0, T], T in s
    """
    from pydrake.math import BsplineBasis
    from pydrake.trajectories import BsplineTrajectory

    knots = knot_vector(order, count, "uniform") if knots is None else np.asarray(knots, dtype=float)
    ratios = np.clip((np.arange(count) - 2.0) / max(count - 5, 1), 0.0, 1.0)
    points = [(problem.q_start + r * problem.displacement).reshape(-1, 1) for r in ratios]
    unit = BsplineTrajectory(BsplineBasis(order, list(knots)), points)
    peaks = [np.max(np.abs(np.hstack(unit.MakeDerivative(k).control_points())), axis=1) for k in (1, 2, 3)]
    duration = max(np.max(peaks[0] / problem.velocity), np.max(np.sqrt(peaks[1] / problem.acceleration)),
                   np.max(np.cbrt(peaks[2] / problem.jerk)), _MIN_GUESS_DURATION)
    return BsplineTrajectory(BsplineBasis(order, list(knots * float(duration))), points)


def _solver_status(details) -> int | str:
    """SNOPT's exit code (``info``) or IPOPT's status string from Drake's solver details."""
    if hasattr(details, "info"):
        return int(details.info)
    return details.ConvertStatusToString()


class DrakeBsplineTrajectory:
    """A Drake ``BsplineTrajectory`` in time under the Trajectory protocol.

    The derivative splines are built once; ``evaluate`` calls Drake's ``vector_values`` on them.
    Breakpoints are the distinct interior knot times.

    Parameters
    ----------
    trajectory : BsplineTrajectory, dof rows, one column, on [0, duration] s
    """

    def __init__(self, trajectory: BsplineTrajectory):
        self.bspline = trajectory
        self._derivatives = [trajectory] + [trajectory.MakeDerivative(k) for k in (1, 2, 3)]
        self.duration = float(trajectory.end_time() - trajectory.start_time())
        knots = np.unique(trajectory.basis().knots())
        self.breakpoints = knots[(knots > knots[0]) & (knots < knots[-1])]

    def evaluate(self, t):
        t = np.asarray(t, dtype=float)
        return tuple(derivative.vector_values(t).T for derivative in self._derivatives)
