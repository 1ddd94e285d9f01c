"""The options of bspline-ga's planners and how far each may go.

:class:`BSplineSearchOptions` holds the options every planner over bspline-ga's genes shares
(``bspline-uniform`` takes them as they are); :class:`BSplineGAOptions` (``bspline-ga``),
:class:`BSplineRandomOptions` (``bspline-random``) and :class:`BSplineGAPaperOptions`
(``bspline-ga-paper``) add their own. :data:`SEARCH_RANGES` and the ``MAX_*`` bounds are the
meaningful ranges (also those of ``bspline-cmaes``', ``bspline-de``'s and bspline-nlp's inner GA
budgets); :func:`check_search_options` raises ValueError naming the first option outside them.
Where the defaults depart from the paper, and the measurements behind them:
``docs/methods.md#where-bspline-ga-departs-from-the-papers-letter-and-why``; the ranges:
``docs/methods.md#the-ranges-of-the-options``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from methods.options import MAX_CLEARANCE_M, MAX_COLLISION_SAMPLES, check_ranges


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
    where the problem's per-joint optimum has short jerk phases:
    :func:`methods.bspline_ga.time_genes_range`)."""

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
