"""A collision-free joint path by OMPL's RRT-Connect and path simplification, as MoveIt plans one.

``plan_path(problem, seed, options)`` runs RRT-Connect (seeded through ``ompl.util.RNG.setSeed``,
within a time budget) in the joint range, every state and every edge keeping ``margin_m`` of
clearance: an edge is certified, not sampled (``robots.clearance``: between two checked
configurations no capsule moves further than its lever arms times the joint travel). The path is
then shortened with OMPL's ``PathSimplifier`` (vertex reduction, partial shortcuts, collapsing
close vertices; step counts, not time, so a seed gives one path) and returned as waypoints.
:mod:`methods.path_spline` turns them into a smooth B-spline. Why and how it is deterministic:
``docs/methods.md#ompl``.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np

from methods.options import MAX_CLEARANCE_M, build_options, check_ranges
from methods.problem import Problem

#: an edge is first checked at points this far apart in the workspace (the bound does the rest), m
EDGE_SPACING_M = 0.03
#: distances further than this beyond the margin are bounded, not computed exactly, m
EXACT_WITHIN_M = 0.03
#: rounds of OMPL's simplification (each: reduce vertices, partial shortcuts, collapse close ones)
SIMPLIFY_ROUNDS = 3
#: attempts of each simplification step per round (at most; a quarter in a row without gain ends it)
SHORTCUT_STEPS = 100


#: the numbers of :class:`OmplOptions` and their (low, high), inclusive (``time_budget_s`` also > 0)
OMPL_RANGES = {
    # RRT-Connect runs until its budget where no path exists: an hour of one plan is beyond any sweep
    "time_budget_s": (0.0, 3600.0),
    # RRT-Connect's step: 100 rad is beyond the joint-range diagonal of any manipulator (six joints of 2 x 2 pi: 31 rad)
    "range_rad": (0.0, 100.0),
    "margin_m": (0.0, MAX_CLEARANCE_M),
}


class PathFailure(Exception):
    """No collision-free path was found; the message says why."""


@dataclass(frozen=True)
class OmplOptions:
    """How the OMPL path is planned (part of the options of every method that uses it).

    Attributes
    ----------
    time_budget_s : RRT-Connect's time budget, s (it stops at its first path: a budget that is never
        reached changes nothing, and one that is reached makes the path depend on the clock)
    range_rad : RRT-Connect's extension step (joint-space distance, rad); 0 is OMPL's default
        (a fifth of the joint range's diagonal)
    margin_m : clearance every state and edge of the path keeps, m
    """

    time_budget_s: float = 10.0
    range_rad: float = 0.0
    margin_m: float = 0.01

    @classmethod
    def from_option(cls, value: dict) -> "OmplOptions":
        """The ``ompl = { ... }`` option of a method, checked.

        Raises
        ------
        ValueError
            naming ``option 'ompl'`` and the offending key.
        """
        try:
            options = build_options(cls, dict(value))
            check_ranges(options, OMPL_RANGES)
            if options.time_budget_s == 0:
                raise ValueError(f"time_budget_s must be > 0, got {options.time_budget_s}")
        except ValueError as error:
            raise ValueError(f"option 'ompl': {error}") from None
        return options


@dataclass(frozen=True)
class JointPath:
    """A collision-free polyline in joint space.

    Attributes
    ----------
    waypoints : (m, dof) rad, from q_start to q_goal
    stats : dict, what the search did (time, states and edges checked, vertices before and after
        simplification)
    """

    waypoints: np.ndarray
    stats: dict


def plan_path(problem: Problem, seed: int, options: OmplOptions) -> JointPath:
    """A collision-free joint path from ``problem.q_start`` to ``problem.q_goal``.

    Without obstacles (or when the straight joint line keeps the margin) the path is that line.

    Raises
    ------
    PathFailure
        when RRT-Connect finds no path within its budget, or an end is within the margin of an
        obstacle.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    started = time.perf_counter()
    if problem.clearance is None:
        return JointPath(np.stack([problem.q_start, problem.q_goal]), {"path_time_s": 0.0, "straight": True})
    checker = _Checker(problem, options.margin_m)
    for name in ("q_start", "q_goal"):
        if not checker.valid(getattr(problem, name)):
            raise PathFailure(f"{name} is closer than margin_m = {options.margin_m} m to an obstacle")
    if checker.edge(problem.q_start, problem.q_goal):
        return JointPath(np.stack([problem.q_start, problem.q_goal]),
                         {**checker.stats(), "path_time_s": time.perf_counter() - started, "straight": True})
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # setSeed complains after the first plan of a process, yet reseeds
    try:
        ou.RNG.setSeed(seed + 1)  # 0 is not a seed to OMPL; every RNG made from here on follows it
        space = ob.RealVectorStateSpace(problem.dof)
        bounds = ob.RealVectorBounds(problem.dof)
        for j in range(problem.dof):
            bounds.setLow(j, float(problem.robot.limits.position_lower[j]))
            bounds.setHigh(j, float(problem.robot.limits.position_upper[j]))
        space.setBounds(bounds)
        information = ob.SpaceInformation(space)
        dof = problem.dof
        information.setStateValidityChecker(lambda state: checker.valid(np.array(state[0:dof])))
        validator = _MotionValidator(information, checker, dof)
        information.setMotionValidator(validator)
        information.setup()
        definition = ob.ProblemDefinition(information)
        start, goal = space.allocState(), space.allocState()
        for j in range(dof):
            start[j], goal[j] = float(problem.q_start[j]), float(problem.q_goal[j])
        definition.setStartAndGoalStates(start, goal)
        planner = og.RRTConnect(information)
        if options.range_rad > 0:
            planner.setRange(options.range_rad)
        planner.setProblemDefinition(definition)
        planner.setup()
        status = planner.solve(options.time_budget_s)
        search_time = time.perf_counter() - started
        if not definition.hasExactSolution():
            raise PathFailure(f"RRT-Connect found no path in {options.time_budget_s:g} s ({status}; "
                              f"{checker.states} states and {checker.edges} edges checked)")
        path = definition.getSolutionPath()
        found = path.getStateCount()
        simplifier = og.PathSimplifier(information)
        for _ in range(SIMPLIFY_ROUNDS):
            simplifier.reduceVertices(path, SHORTCUT_STEPS, SHORTCUT_STEPS // 4)
            simplifier.partialShortcutPath(path, SHORTCUT_STEPS, SHORTCUT_STEPS // 4)
            simplifier.collapseCloseVertices(path)
        simplifier.reduceVertices(path, SHORTCUT_STEPS, SHORTCUT_STEPS // 4)
        waypoints = np.array([path.getState(k)[0:dof] for k in range(path.getStateCount())])
    finally:
        ou.setLogLevel(level)
    waypoints[0], waypoints[-1] = problem.q_start, problem.q_goal
    return JointPath(waypoints, {**checker.stats(), "search_time_s": search_time, "vertices_found": found,
                                 "vertices": len(waypoints), "path_time_s": time.perf_counter() - started,
                                 "straight": False})


class _Checker:
    """State and edge validity with a clearance margin, counted."""

    def __init__(self, problem: Problem, margin: float):
        self.clearance = problem.clearance
        self.margin = margin
        self.states = self.edges = self.configurations = 0

    def valid(self, q: np.ndarray) -> bool:
        self.states += 1
        return bool(self.clearance.distances(q[None], self.margin + EXACT_WITHIN_M)[0].min() >= self.margin)

    def edge(self, qa: np.ndarray, qb: np.ndarray) -> bool:
        """Whether the straight joint segment qa-qb keeps the margin everywhere (certified)."""
        self.edges += 1
        delta = qb - qa
        travel = float(np.max(self.clearance.lever @ np.abs(delta)))  # farthest any capsule point moves, m
        count = max(2, int(np.ceil(travel / EDGE_SPACING_M)) + 1)
        s = np.linspace(0.0, 1.0, count)

        def along(points):
            points = np.asarray(points, dtype=float)
            return np.stack([qa + points[:, None] * delta, np.broadcast_to(delta, (len(points), len(qa))),
                             np.zeros((len(points), len(qa)))])

        result = self.clearance.certify(s, along(s), along, np.zeros(len(qa)), threshold=self.margin,
                                        first_failure=True, resolution=1e-9, exact_below=self.margin + EXACT_WITHIN_M)
        self.configurations += result.samples
        return not result.stopped and result.lower_bound >= self.margin

    def stats(self) -> dict:
        return {"states_checked": self.states, "edges_checked": self.edges,
                "edge_configurations": self.configurations}


@functools.lru_cache(maxsize=None)
def _motion_validator_class():
    from ompl import base as ob

    class MotionValidator(ob.MotionValidator):
        """OMPL's motion check, by :meth:`_Checker.edge` (a certified bound, not sampling)."""

        def __init__(self, information, checker: _Checker, dof: int):
            super().__init__(information)
            self.checker, self.dof = checker, dof

        def checkMotion(self, a, b):  # noqa: N802 (OMPL's name)
            return self.checker.edge(np.array(a[0:self.dof]), np.array(b[0:self.dof]))

    return MotionValidator


def _MotionValidator(information, checker, dof):  # noqa: N802 (the class is made on first use: ompl is imported late)
    return _motion_validator_class()(information, checker, dof)
