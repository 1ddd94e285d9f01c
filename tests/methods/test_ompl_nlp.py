"""ompl-nlp (path first, time second) and bspline-nlp from the OMPL path (both together), around
an obstacle: judge-feasible, collision-free by an independent dense check, coupled no slower."""

from __future__ import annotations

import numpy as np
import pytest

from bench import judge, lower_bound
from methods import REGISTRY, PlanStatus

#: small enough for a test: the path needs at least 9 segments (its vertices are control points)
SEGMENTS = 8


@pytest.fixture(scope="module")
def decoupled(pillar):
    return REGISTRY["ompl-nlp"](segments=SEGMENTS).plan(pillar, seed=0)


@pytest.fixture(scope="module")
def coupled(pillar):
    return REGISTRY["bspline-nlp"](init="ompl", segments=SEGMENTS, samples=8, collision_samples=1).plan(pillar, seed=0)


def dense(trajectory, step=2e-3) -> np.ndarray:
    """The configurations of ``trajectory`` every ``step`` s, (M, dof) rad."""
    return trajectory.evaluate(np.linspace(0.0, trajectory.duration, int(np.ceil(trajectory.duration / step)) + 1))[0]


def test_ompl_nlp_is_feasible_and_collision_free(pillar, decoupled, drake_clearance):
    assert decoupled.status is PlanStatus.OK, decoupled.message
    verdict = judge(pillar, decoupled.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(pillar)
    assert verdict.min_clearance_m >= 0.005 - 1e-4  # the spline's certified clearance
    assert drake_clearance(pillar, dense(decoupled.trajectory)) > 0.005 - drake_clearance.accuracy
    assert decoupled.stats["path_clearance_m"] >= 0.005


def test_ompl_nlp_is_deterministic_for_a_seed(pillar, decoupled):
    again = REGISTRY["ompl-nlp"](segments=SEGMENTS).plan(pillar, seed=0)
    np.testing.assert_array_equal(again.trajectory.Q, decoupled.trajectory.Q)
    np.testing.assert_allclose(again.trajectory.T, decoupled.trajectory.T, rtol=0, atol=1e-12)


def test_the_coupled_nlp_from_the_ompl_path_is_feasible_clear_and_faster(pillar, decoupled, coupled, drake_clearance):
    assert coupled.status is PlanStatus.OK, coupled.message
    verdict = judge(pillar, coupled.trajectory)
    assert verdict.feasible, verdict.reasons
    assert drake_clearance(pillar, dense(coupled.trajectory)) > 0
    assert coupled.stats["decoupled"]["duration_s"] == pytest.approx(decoupled.trajectory.duration, rel=1e-12)
    assert lower_bound(pillar) <= verdict.duration_s < judge(pillar, decoupled.trajectory).duration_s
    assert coupled.stats["path_clearance_m"] >= 1e-4 and 0 <= coupled.stats["backtrack"] <= 1
