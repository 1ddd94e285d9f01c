"""Every method on the 7-joint Panda: a short and a long move, judged; the methods that are
infeasible by design are rejected for their documented reason; no feasible run beats the bound."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from bench.judge import judge, lower_bound
from methods import REGISTRY, PlanStatus, Problem

#: small budgets for the search methods (the tests check behaviour, not quality)
OPTIONS = {name: {"population": 20, "generations": 10} for name in
           ("bspline-ga", "bspline-ga-paper", "bspline-uniform", "bspline-random")}
#: method -> (violated constraint, words of the judge's reason) for the infeasible-by-design ones
BY_DESIGN = {
    "toppra": ("jerk", "jump from rest, i.e. an unbounded jerk"),  # no jerk limit: starts with an acceleration
    "poly3": ("jerk", "jump from rest, i.e. an unbounded jerk"),  # its acceleration jumps at t = 0 and T
    "bspline-ga-paper": ("boundary", "jump from rest, i.e. an unbounded acceleration"),  # eq. (9): not at rest
    "ompl-toppra": ("jerk", "jump from rest, i.e. an unbounded jerk"),  # TOPP-RA along the (straight) path
}


@pytest.fixture(scope="module")
def panda():
    return robots.load("panda")


@pytest.fixture(scope="module", params=["short", "long"])
def move(request, panda):
    lower, upper = panda.limits.position_lower, panda.limits.position_upper
    middle = (lower + upper) / 2
    if request.param == "short":  # far from the velocity limits: acceleration and jerk bind
        return Problem(panda, middle, middle + np.array([0.05, -0.04, 0.03, 0.02, -0.05, 0.04, 0.06]))
    return Problem(panda, lower + 0.2, upper - 0.2)  # every joint across its range: velocity binds


@pytest.mark.parametrize("name", [name for name in REGISTRY if name != "paper-table3"])
def test_every_method_on_the_panda(name, move):
    plan = REGISTRY[name](**OPTIONS.get(name, {})).plan(move, seed=0)
    assert plan.status is PlanStatus.OK and plan.trajectory is not None, plan.message
    q = plan.trajectory.evaluate(np.array([0.0, plan.trajectory.duration]))[0]
    assert q.shape == (2, 7)
    verdict = judge(move, plan.trajectory)
    if name in BY_DESIGN:
        constraint, words = BY_DESIGN[name]
        assert not verdict.feasible
        assert constraint in verdict.violated or any(words in reason for reason in verdict.reasons)
        assert any(words in reason for reason in verdict.reasons), verdict.reasons
    else:
        assert verdict.feasible, verdict.reasons
        assert verdict.duration_s >= lower_bound(move) * (1 - 1e-9)


def test_the_long_move_is_velocity_bound(move):
    """The bound's profile of the slowest joint cruises at its velocity limit on the long move."""
    plan = REGISTRY["ruckig"]().plan(move)
    velocity = judge(move, plan.trajectory).max_ratio["velocity"]
    assert (velocity > 0.999) == (move.displacement.max() > 1.0)


def test_the_published_solution_declines_another_robot(move):
    plan = REGISTRY["paper-table3"]().plan(move)
    assert plan.status is PlanStatus.FAILED and "has 6 joints, the problem 7" in plan.message


def test_per_joint_paths_get_genes_and_ratios_per_joint(move):
    ga = REGISTRY["bspline-ga"](per_joint=True, population=20, generations=10)
    layout = ga.layout(move, (0.1, 0.2), np.random.default_rng(0))
    assert len(layout.low) == 4 * 7 + 9  # 4 shape genes per joint, 9 time genes
    for planner in (ga, REGISTRY["bspline-nlp"](per_joint=True)):
        plan = planner.plan(move, seed=0)
        verdict = judge(move, plan.trajectory)
        assert verdict.feasible and verdict.duration_s >= lower_bound(move) * (1 - 1e-9), verdict.reasons
