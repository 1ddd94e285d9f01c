"""The paper's method (secs. 4-6): a genetic algorithm over the parametric cubic B-spline.

Four planners share one class, :class:`BSplineGAPlanner`, and differ only in their options and
genome layout (how a decoded genome becomes the time control points T and joint control
points Q):

- ``bspline-ga``: Q clamped at both ends (rest to rest), 4 shape genes (the third differences
  of the interior ratio control points; one set for every joint, or one per joint with
  ``per_joint=True``) and 9 time genes, 13 genes x 10 bits;
- ``bspline-ga-paper``: the paper's eq. (9) path-point interpolation, binary coding, penalty
  fitness without time scaling, as written;
- ``bspline-uniform`` / ``bspline-random`` (Table 4, exps. 2, 3): fixed uniform / seeded random
  interior ratios, only the time genes searched.

Fitness: the paper's eqs. (15)-(16) with the maxima of |velocity|, |acceleration|, |jerk| on
every segment at the roots of their critical polynomials (:mod:`methods.spline_maxima`): never
above the true maxima; the velocity exact in closed form, acceleration and jerk Newton-refined
from an 8-point grid, equal to ``numpy.roots``-based maxima to 3e-14 relative on all of 1,600
random splines of this genome's kind (docs/methods.md: and 10 of 8,000 acceleration maxima of
wilder splines up to 1.5 % low, a second hump the grid missed);
with ``time_scaling`` (default) every individual is scaled onto the limits, so the fitness
ranks shapes by their shortest feasible duration. Under torque limits each individual is then
slowed further by the closed-form factor that fits its torques at the same ``samples`` u per
segment (gravity does not scale with time: :mod:`methods.torque_scaling`). The winner is
re-measured independently at :data:`DENSE_SAMPLES` samples per segment. :meth:`PenaltyFitness.evaluate` is the batch API
(decoded genes -> durations, maxima, fitness).

Usage: ``BSplineGAPlanner(population=100, generations=100).plan(problem, seed=0)``. Every
option is a field of :class:`BSplineGAOptions`. How exact the fitness is, where the defaults
depart from the paper and the measurements behind them: ``docs/methods.md#bspline-ga``.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from typing import Literal

import numpy as np

from methods import bspline, ga, spline_maxima
from methods.options import MAX_CLEARANCE_M, MAX_COLLISION_SAMPLES, build_options, check_ranges
from methods.plan import Plan, PlanStatus, stationary_plan
from methods.problem import Problem
from methods.torque_scaling import PopulationTorque, rest_violation

SEGMENTS = 7
CONTROL_POINTS = SEGMENTS + 3
INTERIOR = CONTROL_POINTS - 6
#: segments whose third differences are shape genes; the others follow from the clamped ends
SHAPE_SEGMENTS = (1, 2, 4, 5)
#: u samples per segment of the winner's dense re-measurement (docs/methods.md)
DENSE_SAMPLES = 256
#: the dense re-measurement's own accuracy, relative (its parabolic refinement may also overshoot
#: by rounding-level amounts): a ratio above 1 by less than this is not an excess
DENSE_TOLERANCE = 1e-6


def minimum_durations(problem: Problem) -> np.ndarray:
    """Each joint's own time-optimal jerk-limited rest-to-rest duration, closed form.

    The classical three cases of the symmetric S-curve: cruise at the velocity limit; the
    acceleration limit reached but not the velocity limit; neither reached.

    Returns
    -------
    (dof,) s
    """
    d = np.abs(problem.displacement)
    v, a, j = problem.velocity, problem.acceleration, problem.jerk
    ramp = np.where(v * j >= a * a, v / a + a / j, 2 * np.sqrt(v / j))  # time to reach v
    cruise = ramp + d / v
    peak = a / 2 * (np.sqrt((a / j) ** 2 + 4 * d / a) - a / j)  # peak velocity, a reached
    accelerating = 2 * (peak / a + a / j)
    short = 4 * np.cbrt(d / (2 * j))
    return np.where(d >= v * ramp, cruise, np.where(peak * j >= a * a, accelerating, short))


def jerk_phase_durations(problem: Problem) -> np.ndarray:
    """The duration of one jerk phase (the time from zero to peak acceleration) of each joint's
    own time-optimal rest-to-rest profile (:func:`minimum_durations`), closed form.

    Returns
    -------
    (dof,) s
    """
    d = np.abs(problem.displacement)
    v, a, j = problem.velocity, problem.acceleration, problem.jerk
    reaches_a_before_v = v * j >= a * a
    ramp = np.where(reaches_a_before_v, v / a + a / j, 2 * np.sqrt(v / j))
    cruise_phase = np.where(reaches_a_before_v, a / j, np.sqrt(v / j))
    peak = a / 2 * (np.sqrt((a / j) ** 2 + 4 * d / a) - a / j)
    return np.where(d >= v * ramp, cruise_phase, np.where(peak * j >= a * a, a / j, np.cbrt(d / (2 * j))))


@functools.lru_cache(maxsize=None)
def third_difference_map() -> tuple[np.ndarray, np.ndarray]:
    """Interior ratios from shape genes: ``interior = offset + genes @ matrix.T``.

    The ratio control points (0, 0, 0, r_3 .. r_6, 1, 1, 1) have third differences
    f_i = R[i+3] - 3 R[i+2] + 3 R[i+1] - R[i], i = 0..6. The genes are f_i for
    :data:`SHAPE_SEGMENTS`; the other three solve the end conditions R[7] = R[8] = R[9] = 1.

    Returns
    -------
    offset : (4,) ;  matrix : (4, 4)
    """
    # R from f with R[0..2] = 0: R[i+3] = f_i + 3 R[i+2] - 3 R[i+1] + R[i]  (linear in f)
    response = np.zeros((CONTROL_POINTS, SEGMENTS))
    for i in range(SEGMENTS):
        response[i + 3] = 3 * response[i + 2] - 3 * response[i + 1] + response[i]
        response[i + 3, i] += 1.0
    free = list(SHAPE_SEGMENTS)
    fixed = [i for i in range(SEGMENTS) if i not in free]
    ends = response[-3:]  # rows R[7], R[8], R[9], each must be 1
    solve = np.linalg.solve(ends[:, fixed], np.column_stack([np.ones(3), -ends[:, free]]))
    to_f = np.zeros((SEGMENTS, 1 + len(free)))  # f = to_f @ [1, genes]
    to_f[fixed] = solve
    to_f[free, 1:] = np.eye(len(free))
    interior = response[3:3 + INTERIOR] @ to_f
    return interior[:, 0], interior[:, 1:]


class ThirdDifferenceShape:
    """Searched interior ratios, encoded by their third differences (docs/methods.md).

    Parameters
    ----------
    columns : 1 (one shape for every joint) or dof
    half_width : decoding range [-half_width, half_width] of every shape gene
    deviation : None (each column's genes independent), or with several columns a shared
        shape (genes on [-half_width, half_width]) plus each column's deviation from it (genes on
        [-deviation, deviation]): 4 + 4 columns genes
    """

    def __init__(self, columns: int, half_width: float, deviation: float | None = None):
        self.columns = columns
        self.shared = deviation is not None and columns > 1
        count = len(SHAPE_SEGMENTS)
        widths = ([half_width] * count + [deviation] * count * columns if self.shared
                  else [half_width] * count * columns)
        self.genes = len(widths)
        self.high = np.array(widths, dtype=float)
        self.low = -self.high

    def ratios(self, genes: np.ndarray) -> np.ndarray:
        """(pop, genes) -> (pop, 4, columns) interior ratios."""
        offset, matrix = third_difference_map()
        if self.shared:
            count = len(SHAPE_SEGMENTS)
            per_column = genes[:, None, :count] + genes[:, count:].reshape(len(genes), self.columns, count)
        else:
            per_column = genes.reshape(len(genes), self.columns, -1)  # (pop, columns, 4)
        interior = per_column.reshape(-1, len(offset)) @ matrix.T + offset  # one matrix product for all columns
        return np.swapaxes(interior.reshape(per_column.shape), 1, 2)


class FixedShape:
    """Interior ratios that are not searched.

    Parameters
    ----------
    ratios : (4, columns)
    """

    genes = 0
    low = high = np.zeros(0)

    def __init__(self, ratios):
        self.fixed = np.asarray(ratios, dtype=float)
        self.columns = self.fixed.shape[1]

    def ratios(self, genes: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.fixed, (len(genes), *self.fixed.shape))


class ClampedLayout:
    """Rest-to-rest genome: shape genes (or none) + 9 time increments.

    Parameters
    ----------
    shape : ThirdDifferenceShape or FixedShape
    time_range : (low, high) s, decoding range of a time increment
    """

    def __init__(self, shape, time_range):
        self.shape = shape
        self.columns = shape.columns
        times = CONTROL_POINTS - 1
        self.low = np.concatenate([shape.low, np.full(times, time_range[0])])
        self.high = np.concatenate([shape.high, np.full(times, time_range[1])])

    def control_points(self, values: np.ndarray):
        """Decoded genes (pop, genes) -> T (pop, 10) s and ratio control points R (pop, 10, columns):
        R = (0, 0, 0, interior ratios, 1, 1, 1), :func:`methods.bspline.clamped_control_points`
        from 0 to 1 written out."""
        R = np.zeros((len(values), CONTROL_POINTS, self.columns))
        R[:, 3:3 + INTERIOR] = self.shape.ratios(values[:, :self.shape.genes])
        R[:, 3 + INTERIOR:] = 1.0
        return bspline.time_control_points(values[:, self.shape.genes:]), R

    def describe(self, values: np.ndarray) -> dict:
        """The decoded genome of one individual, JSON-ready (times before any time scaling)."""
        return {"interior_ratios": self.shape.ratios(values[None, :self.shape.genes])[0].tolist(),
                "time_increments_s": values[self.shape.genes:].tolist()}


class PathPointLayout:
    """The paper's literal genome: 6 path-point ratios + 7 segment times, eq. (9).

    Path points V_1 .. V_8 (ratios 0, r_2 .. r_7, 1) at times t_1 = 0, t_{k+1} = t_k + h_k are
    interpolated by 10 control points P solving eq. (9). Eq. (9) is printed as
    ``P = 6 M [0, V_1 .. V_8, 0]``; its interior rows (1, 4, 1) are the interpolation conditions
    (P_k + 4 P_{k+1} + P_{k+2}) / 6 = V_k, so the equation that makes sense is
    ``M P = 6 [0, V, 0]`` (the printed form omits the inverse). The boundary rows are read as
    printed: ``6 P_1 - 6 P_2 = 0`` and ``-6 P_9 + 6 P_10 = 0``, i.e. P_1 = P_2, P_9 = P_10.
    The same system gives the time control points from the path times. Since the same rows
    apply to T and Q, the curve (t(u), q(u)) starts and ends along a straight line (dq/du and
    dt/du, d2q/du2 and d2t/du2 are proportional there): the acceleration (eq. 13) is zero at
    both ends, but the velocity is not, dq/dt(0) = (P_3 - P_1) / (T_3 - T_1) for Q and T: the
    motion jumps from rest. The other reading an engineer might want, zero dq/du (P_1 = P_3),
    is impossible for the time coordinate (it makes dt/du = 0 at u = 0, so eqs. 12-14 are
    singular). One boundary row per end cannot give zero velocity and zero acceleration (that
    needs P_1 = P_2 = P_3 = V_1, which pins the first path segment too), so this layout is not
    rest-to-rest: the judge rejects its boundary, and that is the finding.

    Parameters
    ----------
    ratio_range : (low, high) decoding range of a path-point ratio
    time_range : (low, high) s, decoding range of a segment time
    """

    columns = 1

    def __init__(self, ratio_range, time_range):
        self.low = np.concatenate([np.full(SEGMENTS - 1, ratio_range[0]), np.full(SEGMENTS, time_range[0])])
        self.high = np.concatenate([np.full(SEGMENTS - 1, ratio_range[1]), np.full(SEGMENTS, time_range[1])])

    def control_points(self, values: np.ndarray):
        """Decoded genes (pop, 13) -> T (pop, 10) s and ratio control points R (pop, 10, 1)."""
        ratios, times = self.path_points(values)
        return interpolate_path_points(times), interpolate_path_points(ratios)[:, :, None]

    @staticmethod
    def path_points(values: np.ndarray):
        """(pop, 8) path-point ratios and (pop, 8) path times, s."""
        count = len(values)
        ratios = np.concatenate([np.zeros((count, 1)), values[:, :SEGMENTS - 1], np.ones((count, 1))], axis=1)
        times = np.concatenate([np.zeros((count, 1)), np.cumsum(values[:, SEGMENTS - 1:], axis=1)], axis=1)
        return ratios, times

    def describe(self, values: np.ndarray) -> dict:
        ratios, times = self.path_points(values[None])
        return {"path_ratios": ratios[0].tolist(), "path_times_s": times[0].tolist()}


def interpolation_matrix() -> np.ndarray:
    """(10, 10) the matrix M of eq. (9): boundary rows (6, -6) and (-6, 6), interior (1, 4, 1)."""
    matrix = np.zeros((CONTROL_POINTS, CONTROL_POINTS))
    matrix[0, :2] = 6.0, -6.0
    matrix[-1, -2:] = -6.0, 6.0
    for row in range(1, CONTROL_POINTS - 1):
        matrix[row, row - 1:row + 2] = 1.0, 4.0, 1.0
    return matrix


def interpolate_path_points(V) -> np.ndarray:
    """Control points through 8 path points by eq. (9) (reading: :class:`PathPointLayout`).

    Parameters
    ----------
    V : (..., 8) path points of one coordinate (times in s, ratios, or angles in rad) along
        the last axis

    Returns
    -------
    (..., 10) control points, same unit
    """
    right = 6 * np.linalg.inv(interpolation_matrix())[:, 1:-1]  # (10, 8)
    return np.asarray(V, dtype=float) @ right.T


@dataclass(frozen=True)
class BSplineSearchOptions:
    """Options shared by every B-spline GA planner (the paper's values where it has them).

    Attributes
    ----------
    population, generations : GA size; population x generations fitness evaluations
    crossover, mutation : base probabilities of eq. (17)
    bits : bits per gene
    coding : "gray" or "binary" coding of the genes
    K, K_t, K_V, K_A, K_J : coefficients of eqs. (15)-(16)
    samples : grid points per segment (both ends included) from which the method's own limit
        check refines the acceleration and jerk maxima (:mod:`methods.spline_maxima`)
    margin : relative safety margin of that check (critical values = limits x (1 - margin))
    time_scaling : scale every individual's time law onto the limits (docs/methods.md)
    time_range : (low, high) decoding range of the time genes, in units of D*/7 (docs/methods.md)
    clearance_m, collision_samples, K_C : around obstacles, an individual whose path comes closer
        than ``clearance_m`` to an obstacle at ``collision_samples`` u per segment is penalised by
        ``K_C`` per mm of the shortfall, added to eq. (15)'s denominator like the limit penalties
    """

    population: int = 100
    generations: int = 100
    crossover: float = 0.6
    mutation: float = 0.01
    bits: int = 10
    coding: Literal["gray", "binary"] = "gray"
    K: float = 100.0
    K_t: float = 100.0
    K_V: float = 10.0
    K_A: float = 10.0
    K_J: float = 1.0
    samples: int = 8
    margin: float = 1e-3
    time_scaling: bool = True
    time_range: tuple[float, float] = (0.5, 2.0)
    clearance_m: float = 0.005
    collision_samples: int = 4
    K_C: float = 10.0


@dataclass(frozen=True)
class BSplineGAOptions(BSplineSearchOptions):
    """Options of ``bspline-ga``: the shared ones, ``shape_range``, ``per_joint`` and
    ``joint_deviation`` (with ``per_joint``: None searches every joint's shape genes
    independently; a number d searches one shared shape plus each joint's deviation from it,
    on [-d, d]; docs/methods.md#the-path-per-joint) and ``derived_band`` (widen ``time_range``
    where the problem's per-joint optimum has short jerk phases: :func:`time_genes_range`)."""

    time_range: tuple[float, float] = (0.95, 1.05)
    derived_band: bool = True
    shape_range: float = 0.2
    per_joint: bool = False
    joint_deviation: float | None = None


@dataclass(frozen=True)
class BSplineRandomOptions(BSplineSearchOptions):
    """Options of ``bspline-random``: the shared ones and the range the ratios are drawn from."""

    ratio_range: tuple[float, float] = (0.0, 1.0)


@dataclass(frozen=True)
class BSplineGAPaperOptions(BSplineSearchOptions):
    """Options of ``bspline-ga-paper``: the paper's choices (binary coding, no time scaling)."""

    coding: Literal["gray", "binary"] = "binary"
    time_scaling: bool = False
    ratio_range: tuple[float, float] = (0.0, 1.0)


#: fitness evaluations of one plan at most (population x generations; bspline-cmaes' and bspline-de's
#: ``evaluations``): at bspline-ga's measured 4 us an evaluation (40 ms for 10,000, README), about
#: 7 minutes a plan, and a sweep makes one per task and seed
MAX_EVALUATIONS = 100_000_000
#: individuals at most: the fitness holds several (population, 7 x samples, dof) float arrays at once,
#: about 0.27 GB each at 100,000 with the default 8 samples and 6 joints
MAX_POPULATION = 100_000
#: the time genes' decoding range at most this far from the uniform time law (units of D*/7): beyond,
#: a segment's jerk (~ 1 / T^3) spans more than 18 decades and the fitness's penalties lose precision
TIME_RANGE_BOUNDS = (1e-3, 1e3)
#: shape genes' and path-point ratios' ranges at most this wide: already paths leaving every
#: joint range by orders of magnitude
MAX_RATIO = 1e3
#: the numbers of :class:`BSplineSearchOptions` and their (low, high), inclusive (None: unbounded)
SEARCH_RANGES = {
    "population": (2, MAX_POPULATION),
    "generations": (1, 1_000_000),  # 0.4 ms a generation at the default population: ~7 minutes
    "bits": (1, 52),  # a gene decodes through a float's 52-bit mantissa
    "samples": (3, 1024),  # grid points per segment: memory as population x 7 x samples x dof
    "collision_samples": (1, MAX_COLLISION_SAMPLES),
    "clearance_m": (0, MAX_CLEARANCE_M),
    # penalty weights of eqs. (15)-(16): a billion per unit of shortfall already dwarfs any duration
    **{name: (None, 1e9) for name in ("K", "K_t", "K_V", "K_A", "K_J")},
    "K_C": (0, 1e9),  # the collision penalty only ever adds
}


def check_search_options(options: BSplineSearchOptions) -> None:
    """Raise ValueError naming the first option outside its meaningful range."""
    low, high = options.time_range
    check_ranges(options, SEARCH_RANGES)
    if options.population * options.generations > MAX_EVALUATIONS:
        raise ValueError(f"option 'generations': expected population x generations <= {MAX_EVALUATIONS:,} "
                         f"fitness evaluations, got {options.population:,} x {options.generations:,}")
    if not 0 <= options.margin < 1:
        raise ValueError(f"margin must be in [0, 1), got {options.margin}")
    if not TIME_RANGE_BOUNDS[0] <= low <= high <= TIME_RANGE_BOUNDS[1]:
        raise ValueError(f"option 'time_range': expected {TIME_RANGE_BOUNDS[0]:g} <= low <= high <= "
                         f"{TIME_RANGE_BOUNDS[1]:g} (units of D*/7), got {list(options.time_range)}")
    for name in ("shape_range", "joint_deviation"):  # joint_deviation None: no path per joint
        value = getattr(options, name, None)
        if value is not None and not 0 < value <= MAX_RATIO:
            raise ValueError(f"option {name!r}: expected 0 < {name} <= {MAX_RATIO:g}, got {value:g}")
    ratios = getattr(options, "ratio_range", (0.0, 1.0))
    if not -MAX_RATIO <= ratios[0] <= ratios[1] <= MAX_RATIO:
        raise ValueError(f"option 'ratio_range': expected {-MAX_RATIO:g} <= low <= high <= {MAX_RATIO:g}, "
                         f"got {list(ratios)}")

class BSplineGAPlanner:
    """Time-optimal trajectory by the paper's GA over the clamped 7-segment B-spline (``bspline-ga``)."""

    name = "bspline-ga"
    stochastic = True
    Options = BSplineGAOptions

    def __init__(self, **options):
        """Raises ValueError for an unknown option, a wrong type or a value out of range."""
        self.options = build_options(self.Options, options)
        check_search_options(self.options)
        self.settings = ga.GASettings(self.options.population, self.options.generations, self.options.crossover,
                                      self.options.mutation, self.options.bits, self.options.coding)

    def layout(self, problem: Problem, time_range, rng: np.random.Generator):
        """The genome layout for ``problem``; ``time_range`` is already in s."""
        columns = problem.dof if self.options.per_joint else 1
        return ClampedLayout(ThirdDifferenceShape(columns, self.options.shape_range, self.options.joint_deviation),
                             time_range)

    def refusal(self, problem: Problem) -> str:
        """Why no plan is attempted, "" when one is: under torque limits with time scaling, gravity
        alone breaking a torque limit at rest (no time scale can help; :func:`rest_violation`)."""
        if problem.torque is not None and self.options.time_scaling:
            return rest_violation(problem)
        return ""

    def search_space(self, problem: Problem, rng: np.random.Generator):
        """The genome layout (its box: ``layout.low``, ``layout.high``) and the fitness that this
        planner's options give ``problem``: what any optimiser over these decoded genes searches
        (``bspline-cmaes``, ``bspline-de`` use bspline-ga's)."""
        derived = getattr(self.options, "derived_band", False)
        layout = self.layout(problem, time_genes_range(problem, self.options.time_range, derived), rng)
        return layout, PenaltyFitness(problem, layout, self.options)

    def plan(self, problem: Problem, seed: int = 0) -> Plan:
        return self.search(problem, seed, self._run_ga)

    def search(self, problem: Problem, seed: int, optimise) -> Plan:
        """The plan of an optimiser over this planner's genes: a stationary problem and
        :meth:`refusal` answered first, then the search space (:meth:`search_space`) drawn from
        ``seed`` and handed to ``optimise(problem, layout, fitness, rng, started) -> Plan`` (the GA's own, or
        ``bspline-cmaes``' and ``bspline-de``'s through :func:`methods.family_search.search`);
        ``started`` is the ``time.perf_counter()`` of the plan's start."""
        started = time.perf_counter()
        if problem.is_stationary:
            return stationary_plan(problem, started)
        if message := self.refusal(problem):
            return Plan(None, time.perf_counter() - started, PlanStatus.FAILED, {}, message)
        rng = np.random.default_rng(seed)
        layout, fitness = self.search_space(problem, rng)
        return optimise(problem, layout, fitness, rng, started)

    def _run_ga(self, problem: Problem, layout, fitness: "PenaltyFitness", rng: np.random.Generator,
                started: float) -> Plan:
        """The GA over ``layout``'s box, its winner rebuilt by :func:`family_plan`."""
        result = ga.run(fitness, layout.low, layout.high, self.settings, rng)
        found_feasible = result.best_feasible_values is not None
        best_durations, best_feasible_durations = _history_durations(fitness, result.history_values,
                                                                     result.history_feasible_values)
        stats = {
            "history": {"best_fitness": result.history_fitness.tolist(),
                        "best_duration_s": best_durations,
                        "best_feasible_duration_s": best_feasible_durations,
                        "evaluations": result.history_evaluations.tolist()},
            # the GA's own clock at each generation's end: a timing, so outside the reproducible history
            "generation_clock_s": np.round(result.history_elapsed_s, 6).tolist(),
            "evaluations": result.evaluations,
            "fitness": result.best_feasible_fitness if found_feasible else result.best_fitness,
        }
        winner = result.best_feasible_values if found_feasible else result.best_values
        return family_plan(problem, fitness, winner, found_feasible, stats, started)


def time_genes_range(problem: Problem, time_range, derived: bool = False) -> tuple[float, float]:
    """The decoding range of every time gene, s: ``time_range`` x h, h = D*/7 with D* the slowest
    joint's own minimum duration (:func:`minimum_durations`).

    With ``derived`` the range is widened to contain [1/w, w] x h, w = sqrt(h / t_j), t_j the
    jerk phase of that joint's own optimum (:func:`jerk_phase_durations`): the band's
    longest / shortest increment is then at least h / t_j, so segments as short as the optimum's
    jerk phases fit beside nominal ones (docs/methods.md: why, and what it changes)."""
    durations = minimum_durations(problem)
    slowest = int(np.argmax(durations))
    nominal = float(durations[slowest]) / SEGMENTS
    low, high = time_range
    if derived:
        width = float(np.sqrt(nominal / jerk_phase_durations(problem)[slowest]))
        low, high = min(low, 1 / width), max(high, width)
    return low * nominal, high * nominal


def family_plan(problem: Problem, fitness: "PenaltyFitness", winner: np.ndarray, found_feasible: bool,
                stats: dict, started: float) -> Plan:
    """The plan of an optimiser's winner: decoded, measured and time-scaled by ``fitness``, re-measured
    densely (:meth:`PenaltyFitness.dense_check`) and rebuilt as the B-spline trajectory; shared by
    every optimiser over these genes (GA, CMA-ES, DE).

    Parameters
    ----------
    winner : (genes,) decoded genes
    found_feasible : whether the optimiser's own check accepted ``winner``
    stats : the optimiser's own figures (``history``, ``evaluations`` ...), JSON-ready; extended
        with ``genome``, ``time_scale``, ``feasible_by_own_check``, ``dense_check`` and
        ``decoding_ranges``
    started : ``time.perf_counter()`` when ``plan`` began
    """
    layout = fitness.layout
    chosen = fitness.evaluate(winner[None])
    T, dense_check = fitness.dense_check(chosen.T, chosen.R)
    clear = not problem.obstacles or bool(chosen.feasible[0])  # its own sampled clearance check
    feasible = dense_check["feasible"] and clear
    trajectory = bspline.ParametricBSplineTrajectory(T[0], problem.q_start + chosen.R[0] * problem.displacement)
    stats.update({
        "genome": layout.describe(winner),
        "time_scale": float(PenaltyFitness.durations(T)[0]
                            / PenaltyFitness.durations(layout.control_points(winner[None])[0])[0]),
        "feasible_by_own_check": feasible,
        "dense_check": dense_check,
        "decoding_ranges": {"low": layout.low.tolist(), "high": layout.high.tolist()},
    })
    met = "met the limits and kept the clearance" if problem.obstacles else "met the limits"
    message = ("" if feasible else "the returned individual exceeds the limits by the method's own dense check"
               if found_feasible else f"no individual {met} by the method's own check; returning the fittest")
    return Plan(trajectory, time.perf_counter() - started, PlanStatus.OK, stats, message)


def _history_durations(fitness, best: np.ndarray, best_feasible: np.ndarray):
    """Durations, s, per generation of the best individual (``best``: (generations, genes)) and of
    the best-so-far one the GA's own check called feasible (``best_feasible``: NaN rows before the
    first; None there), both from one evaluation: two lists."""
    found = ~np.isnan(best_feasible).any(axis=1)
    durations = fitness.evaluate(np.concatenate([best, best_feasible[found]])).durations
    feasible = [None] * len(best_feasible)
    for index, value in zip(np.flatnonzero(found), durations[len(best):]):
        feasible[index] = float(value)
    return durations[:len(best)].tolist(), feasible


class BSplineGAPaperPlanner(BSplineGAPlanner):
    """The paper's literal eq. (9) path-point interpolation (``bspline-ga-paper``); not rest-to-rest."""

    name = "bspline-ga-paper"
    Options = BSplineGAPaperOptions

    def layout(self, problem, time_range, rng):
        return PathPointLayout(self.options.ratio_range, time_range)


class BSplineUniformPlanner(BSplineGAPlanner):
    """Interior control points at uniformly spaced ratios, only times searched (``bspline-uniform``)."""

    name = "bspline-uniform"
    Options = BSplineSearchOptions

    def layout(self, problem, time_range, rng):
        ratios = bspline.uniform_ratios(INTERIOR)[:, None]
        return ClampedLayout(FixedShape(ratios), time_range)


class BSplineRandomPlanner(BSplineGAPlanner):
    """Interior control-point ratios drawn from the seed, only times searched (``bspline-random``)."""

    name = "bspline-random"
    Options = BSplineRandomOptions

    def layout(self, problem, time_range, rng):
        low, high = self.options.ratio_range
        return ClampedLayout(FixedShape(rng.uniform(low, high, size=(INTERIOR, 1))), time_range)


@functools.lru_cache(maxsize=None)
def _duration_weights(n: int) -> np.ndarray:
    """(n,) w with T @ w = t at the last knot minus t at the first (:func:`methods.bspline.knot_times`)."""
    weights = np.zeros(n)
    weights[:3] -= [1 / 6, 4 / 6, 1 / 6]
    weights[-3:] += [1 / 6, 4 / 6, 1 / 6]
    return weights


@functools.lru_cache(maxsize=None)
def _position_matrix(n: int, samples: int) -> np.ndarray:
    """(segments * samples + 1, n): control points -> positions at u = 0, 1/samples, ... per
    segment and at the very end."""
    u = np.arange(samples) / samples
    local = np.stack([u**3, u**2, u, np.ones_like(u)], axis=1) @ bspline.BASIS  # (samples, 4)
    matrix = np.zeros(((n - 3) * samples + 1, n))
    for i in range(n - 3):
        matrix[i * samples:(i + 1) * samples, i:i + 4] = local
    matrix[-1, -4:] = np.array([1.0, 1.0, 1.0, 1.0]) @ bspline.BASIS
    return matrix


@dataclass(frozen=True)
class Evaluation:
    """A population decoded and measured by the method's own check (arrays over individuals).

    Attributes
    ----------
    T : (pop, n) s, time control points (time-scaled onto the limits when the option says so)
    R : (pop, n, columns), ratio control points
    durations : (pop,) s, of T
    ratios : (3, pop), the largest exact maximum / critical value over the joints of T:
        velocity, acceleration, jerk
    fitness : (pop,), eqs. (15)-(16)
    feasible : (pop,) bool, within the critical values by the method's own check
    """

    T: np.ndarray
    R: np.ndarray
    durations: np.ndarray
    ratios: np.ndarray
    fitness: np.ndarray
    feasible: np.ndarray


class PenaltyFitness:
    """Eqs. (15)-(16) over a population, with the method's own feasibility check: the batch API
    from decoded genes to durations and constraint maxima (:meth:`evaluate`).

    Parameters
    ----------
    problem : Problem
    layout : ClampedLayout or PathPointLayout
    options : BSplineSearchOptions

    Call it with decoded genes (pop, genes) to get (fitness (pop,), feasible (pop,) bool).
    """

    def __init__(self, problem: Problem, layout, options: BSplineSearchOptions):
        self.layout = layout
        self.options = options
        self.problem = problem
        self.scale = np.abs(problem.displacement)  # ratio derivatives -> joint derivatives
        self.critical = [np.rad2deg(limit) * (1 - options.margin)
                         for limit in (problem.velocity, problem.acceleration, problem.jerk)]
        self.weights = (options.K_V, options.K_A, options.K_J)
        # torque limits act through the time scaling only (without it, as in the paper, they are ignored)
        self.torque = (PopulationTorque(problem, options.margin)
                       if problem.torque is not None and options.time_scaling else None)
        # ratio maxima -> largest joint maximum / critical value: per joint, or the worst joint
        per_joint = np.array([np.rad2deg(self.scale) / critical for critical in self.critical])  # (3, dof)
        self._column_weights = (per_joint if layout.columns > 1 else per_joint.max(axis=1, keepdims=True))[:, None]

    @staticmethod
    def durations(T: np.ndarray) -> np.ndarray:
        """(pop,) s, the sum of the segment times."""
        return T @ _duration_weights(T.shape[1])

    def sampled_maxima(self, T: np.ndarray, R: np.ndarray, samples: int) -> list[np.ndarray]:
        """Max |velocity|, |acceleration|, |jerk| sampled at ``samples`` u per segment (the dense
        re-check's independent measurement): three (pop, dof) arrays, deg/s^k."""
        return [np.rad2deg(extremum * self.scale) for extremum in bspline.population_extrema(T, R, samples)]

    def ratios(self, maxima: list[np.ndarray]) -> np.ndarray:
        """(3, pop) the largest maximum / critical value over the joints: velocity, acceleration, jerk."""
        return np.array([np.max(m / c, axis=1) for m, c in zip(maxima, self.critical)])

    @staticmethod
    def scale_factors(ratios: np.ndarray) -> np.ndarray:
        """(pop,) the factor c on T putting the maxima on the critical values (V ~ 1/c, A ~ 1/c^2,
        J ~ 1/c^3; ``ratios`` (3, pop) as :meth:`ratios`), raised by 1e-9 against rounding; inf
        where none exists."""
        with np.errstate(invalid="ignore", divide="ignore"):
            factor = np.maximum(np.maximum(ratios[0], np.sqrt(ratios[1])), np.cbrt(ratios[2]))
        return np.where(np.isfinite(factor) & (factor > 0), factor * (1 + 1e-9), np.inf)

    def dense_check(self, T: np.ndarray, R: np.ndarray):
        """The winner re-measured independently by sampling at :data:`DENSE_SAMPLES` u per
        segment (docs/methods.md); with time scaling T is slowed down if that measurement finds
        a limit exceeded (on bspline-ga's own splines it never had to: the fitness's maxima are
        exact there), never sped up.

        Parameters
        ----------
        T : (1, n) s ;  R : (1, n, columns), as :meth:`evaluate` returns them

        Returns
        -------
        T : (1, n) s, the time control points to return
        check : dict, JSON-ready: ``samples``, ``ratios_before_rescale`` and ``ratios`` (largest
            dense maximum / critical value over the joints, per quantity; torque too where the
            fitness counts it: sampled, not exact, so it can need a slow-down), ``time_rescale``
            (the factor applied to T) and ``feasible``
        """
        before = self.ratios(self.sampled_maxima(T, R, DENSE_SAMPLES))[:, 0]
        factor = 1.0
        if self.options.time_scaling and np.max(before) > 1 + DENSE_TOLERANCE:
            found = self.scale_factors(before[:, None])[0]
            factor = found if np.isfinite(found) else 1.0
        names = ["velocity", "acceleration", "jerk"]
        after = before / factor ** np.arange(1, 4)
        if self.torque is not None:
            torque_before = self.torque.ratio(T * factor, R, DENSE_SAMPLES)
            found = self.torque.factors(T * factor, R, DENSE_SAMPLES)[0]
            if found > 1 + DENSE_TOLERANCE:
                factor *= found if np.isfinite(found) else 1.0
                after = before / factor ** np.arange(1, 4)
            names.append("torque")
            before = np.append(before, torque_before)
            after = np.append(after, self.torque.ratio(T * factor, R, DENSE_SAMPLES))
        T = T * factor
        feasible = bool(bspline.is_time_monotone(T)[0] and np.all(after <= 1 + DENSE_TOLERANCE))
        return T, {"samples": DENSE_SAMPLES, "ratios_before_rescale": dict(zip(names, before.tolist())),
                   "ratios": dict(zip(names, after.tolist())), "time_rescale": float(factor),
                   "feasible": feasible}

    def evaluate(self, values: np.ndarray) -> Evaluation:
        """Decode, measure (exact maxima), time-scale if the option says so, and rank, for a
        population of decoded genes (pop, genes)."""
        T, R = self.layout.control_points(values)
        extrema = spline_maxima.population_maxima(T, R, self.options.samples)  # (3, pop, columns)
        ratios = (extrema * self._column_weights).max(axis=2)
        monotone = np.isfinite(ratios).all(axis=0)  # the maxima are inf where t(u) is not monotone
        durations = self.durations(T)
        penalty = 0.0
        within = monotone
        if self.options.time_scaling:  # every individual onto the limits: no penalty can apply
            factor = self.scale_factors(ratios)
            if self.torque is not None:  # then slower still where the torques need it
                with np.errstate(invalid="ignore", over="ignore"):
                    factor = factor * np.maximum(1.0, self.torque.factors(T * factor[:, None], R, self.options.samples))
            T, durations = T * factor[:, None], durations * factor
            with np.errstate(invalid="ignore"):
                ratios = ratios / factor ** np.arange(1, 4)[:, None]
        else:
            for extremum, critical, weight in zip(extrema, self.critical, self.weights):
                maximum = np.rad2deg(extremum * self.scale)  # (pop, dof) deg/s^k
                exceeded = maximum > critical
                penalty += weight * np.sum(np.where(exceeded, maximum, 0.0), axis=1)
                within = within & ~np.any(exceeded, axis=1)
        if self.problem.obstacles:
            shortfall = np.maximum(self.options.clearance_m - self.clearances(R), 0.0)  # (pop,) m
            penalty = penalty + self.options.K_C * 1000.0 * shortfall
            within = within & (shortfall == 0)
        with np.errstate(invalid="ignore"):
            fitness = self.options.K / (self.options.K_t * durations + penalty)
        fitness = np.where(np.isfinite(fitness) & monotone, fitness, 0.0)
        return Evaluation(T, R, durations, ratios, fitness, within & np.isfinite(fitness) & (fitness > 0))

    def clearances(self, R: np.ndarray) -> np.ndarray:
        """(pop,) m: each individual's smallest sampled clearance to the obstacles, at
        ``collision_samples`` u per segment (exact where below clearance_m + 3 cm, else a bound)."""
        problem = self.problem
        Q = problem.q_start + R * problem.displacement  # (pop, n, dof)
        q = np.einsum("kn,pnd->pkd", _position_matrix(Q.shape[1], self.options.collision_samples), Q)
        distance, _ = problem.clearance.distances(q.reshape(-1, problem.dof), self.options.clearance_m + 0.03)
        return distance.min(axis=1).reshape(len(R), -1).min(axis=1)

    def __call__(self, values: np.ndarray):
        evaluation = self.evaluate(values)
        return evaluation.fitness, evaluation.feasible
