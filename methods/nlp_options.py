"""The options of ``bspline-nlp`` (:class:`BsplineNlpOptions`) and the ranges of its numbers.

:data:`NLP_RANGES` bounds every number option (checked by :func:`methods.options.check_ranges`
when a planner is built); :data:`INNER_GA_OPTIONS` names the options ``init="ga"`` hands its
inner ``bspline-ga``. The planner is :class:`methods.bspline_nlp.BsplineNlpPlanner`; what each
option does and why its default: ``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from methods.ga_options import SEARCH_RANGES
from methods.options import MAX_CLEARANCE_M, MAX_COLLISION_SAMPLES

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
    solver : "auto" (the SQP and IPOPT for a phase where it fails, up to
        :data:`methods.nlp_phases.SQP_MAX_SEGMENTS` segments; IPOPT beyond, and IPOPT alone under
        torque limits), "sqp" or "ipopt"
    ga_population, ga_generations : the GA's budget for ``init="ga"``
    starts : solves of phase 2 per plan: the ``init`` start and ``starts - 1`` random starts
        inside the family drawn from the seed (:meth:`methods.nlp_phases.Run.random_start`); the
        shortest solution is returned. 1 (default) is the ``init`` start alone, deterministic for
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
