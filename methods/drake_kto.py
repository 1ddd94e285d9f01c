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
for which that line satisfies the bounds (the same convex-hull test): a feasible start. Why
graded knots and 20 control points (a velocity-bound motion loses 25 % with 10 uniform ones):
``docs/methods.md#drake-kto``.

``Plan.stats``: ``solver`` (Drake's solver name), ``success``, ``solution_result`` (Drake's
SolutionResult), ``solver_status`` (SNOPT's exit code or IPOPT's status), ``initial_duration_s``,
``order``, ``control_points``. Drake's solver details carry no iteration count. A solver failure
is a FAILED plan with that status.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from methods.options import build_options
from methods.plan import Plan, PlanStatus, stationary_plan
from methods.problem import Problem

if TYPE_CHECKING:
    from pydrake.planning import KinematicTrajectoryOptimization
    from pydrake.trajectories import BsplineTrajectory

# pydrake is imported where it is used: importing it costs ~0.5 s, which every `import methods`
# would otherwise pay

#: the shortest duration of the initial guess, s (a motion of zero length still needs T > 0)
_MIN_GUESS_DURATION = 1e-3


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
    """

    order: int = 4
    control_points: int = 20
    knots: Literal["graded", "uniform"] = "graded"
    solver: Literal["snopt", "ipopt"] | None = None
    effort_samples: int = 50


class DrakeKtoPlanner:
    """Minimum-duration B-spline trajectory by ``pydrake.planning.KinematicTrajectoryOptimization``."""

    name = "drake-kto"
    stochastic = False
    Options = DrakeKtoOptions

    def __init__(self, **options):
        self.options = build_options(DrakeKtoOptions, options)
        if self.options.order < 4:
            raise ValueError(f"option 'order': a jerk bound needs order >= 4, got {self.options.order}")
        if self.options.control_points < self.options.order:
            raise ValueError(f"option 'control_points': at least the order ({self.options.order}), "
                             f"got {self.options.control_points}")
        if self.options.effort_samples < 2:
            raise ValueError(f"option 'effort_samples': at least 2, got {self.options.effort_samples}")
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
        guess = straight_line_guess(problem, self.options.order, self.options.control_points, knots)
        optimization = self._program(problem, guess)
        result = self._solver.Solve(optimization.prog())
        stats = {"solver": result.get_solver_id().name(), "success": bool(result.is_success()),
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
        return Plan(trajectory, time.perf_counter() - start, PlanStatus.OK, stats)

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
