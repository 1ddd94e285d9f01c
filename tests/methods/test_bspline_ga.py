"""The paper's GA planners over the B-spline (methods/bspline_ga.py), on tiny budgets."""

from __future__ import annotations

import numpy as np
import pytest

import bench
from bench.judge import judge
from bench.judge import per_joint_minimum_durations
from methods import REGISTRY, Problem
from methods import bspline_ga as bg
from methods import ga_fitness, ga_layouts, ga_options

TINY = dict(population=16, generations=8)


def test_closed_form_minimum_durations_equal_ruckigs(paper_problem, robot):
    np.testing.assert_allclose(bg.minimum_durations(paper_problem), per_joint_minimum_durations(paper_problem), rtol=1e-6)
    rng = np.random.default_rng(0)
    for _ in range(5):  # all three S-curve cases appear among random moves
        problem = Problem(robot, rng.uniform(-3, 3, 6), rng.uniform(-3, 3, 6))
        np.testing.assert_allclose(bg.minimum_durations(problem), per_joint_minimum_durations(problem), rtol=1e-6)


def _ruckig_jerk_phase(problem: Problem, joint: int) -> float:
    """The time from rest to the first acceleration peak of Ruckig's time-optimal profile of one joint, s."""
    import ruckig
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.target_position = [problem.q_start[joint]], [problem.q_goal[joint]]
    inp.max_velocity, inp.max_acceleration = [problem.velocity[joint]], [problem.acceleration[joint]]
    inp.max_jerk = [problem.jerk[joint]]
    trajectory = ruckig.Trajectory(1)
    ruckig.Ruckig(1).calculate(inp, trajectory)
    t = np.linspace(0.0, trajectory.duration, 10001)
    acceleration = np.abs([trajectory.at_time(x)[2][0] for x in t])
    rising = np.flatnonzero(np.diff(acceleration) <= 1e-12 * problem.acceleration[joint])  # first flat or falling step
    return float(t[rising[0]])


def test_jerk_phases_are_ruckigs(paper_problem, robot):
    """The closed form in every S-curve case: short moves, the acceleration limit, cruise at the
    velocity limit with and without reaching the acceleration limit."""
    cases = [paper_problem, Problem(robot, np.zeros(6), np.full(6, 0.05)),  # short
             Problem(robot, np.zeros(6), np.full(6, 3.0)),  # cruise
             Problem(robot, np.zeros(6), np.full(6, 3.0), acceleration=np.full(6, 50.0))]  # v before a
    for problem in cases:
        found = bg.jerk_phase_durations(problem)
        for joint in range(problem.dof):
            duration = bg.minimum_durations(problem)[joint]
            assert found[joint] == pytest.approx(_ruckig_jerk_phase(problem, joint), abs=2e-4 * duration)


def test_the_derived_band_widens_only_where_the_jerk_phases_are_short(paper_problem, robot):
    h = np.max(bg.minimum_durations(paper_problem)) / ga_layouts.SEGMENTS
    assert np.allclose(bg.time_genes_range(paper_problem, (0.95, 1.05), True), (0.95 * h, 1.05 * h))
    stiff = Problem(robot, paper_problem.q_start, paper_problem.q_goal, jerk=100 * paper_problem.jerk)
    slowest = int(np.argmax(bg.minimum_durations(stiff)))
    h = np.max(bg.minimum_durations(stiff)) / ga_layouts.SEGMENTS
    w = np.sqrt(h / bg.jerk_phase_durations(stiff)[slowest])
    assert w > 3
    assert np.allclose(bg.time_genes_range(stiff, (0.95, 1.05), True), (h / w, h * w))
    assert np.allclose(bg.time_genes_range(stiff, (0.95, 1.05), False), (0.95 * h, 1.05 * h))
    layout, _ = bg.BSplineGAPlanner().search_space(stiff, np.random.default_rng(0))
    assert np.allclose(layout.low[-9:], h / w) and np.allclose(layout.high[-9:], h * w)


def test_bspline_ga_plan_carries_history_and_genome(paper_problem):
    plan = REGISTRY["bspline-ga"](**TINY).plan(paper_problem, seed=3)
    assert plan.status.value == "ok"
    history = plan.stats["history"]
    assert len(history["best_fitness"]) == len(history["best_duration_s"]) == 8
    assert plan.stats["evaluations"] == 16 * 8
    assert np.array(plan.stats["genome"]["interior_ratios"]).shape == (4, 1)
    assert len(plan.stats["genome"]["time_increments_s"]) == 9
    rescale = plan.stats["dense_check"]["time_rescale"]
    assert history["best_duration_s"][-1] * rescale == pytest.approx(plan.trajectory.duration)
    assert plan.stats["feasible_by_own_check"]
    # the best-so-far record the report's convergence figure draws
    assert history["evaluations"] == [16 * (g + 1) for g in range(8)]
    best = [d for d in history["best_feasible_duration_s"] if d is not None]
    assert best and all(later <= earlier for earlier, later in zip(best, best[1:]))
    assert best[-1] * rescale == pytest.approx(plan.trajectory.duration)  # the winner is the best feasible one
    clock = plan.stats["generation_clock_s"]
    assert len(clock) == 8 and clock == sorted(clock) and clock[-1] <= plan.planning_time_s


def test_bspline_ga_is_seeded(paper_problem):
    planner = REGISTRY["bspline-ga"](**TINY)
    first, again, other = (planner.plan(paper_problem, seed=s) for s in (7, 7, 8))
    assert first.trajectory.duration == again.trajectory.duration
    np.testing.assert_array_equal(first.trajectory.Q, again.trajectory.Q)
    assert first.trajectory.duration != other.trajectory.duration


@pytest.mark.parametrize("name, options", [("bspline-ga", {}), ("bspline-ga", {"per_joint": True}),
                                           ("bspline-ga", {"time_scaling": False, "time_range": (0.9, 1.6)}),
                                           ("bspline-uniform", {}), ("bspline-random", {})])
def test_feasible_by_own_check_means_feasible_for_the_judge(paper_problem, name, options):
    plan = REGISTRY[name](**TINY, **options).plan(paper_problem, seed=1)
    verdict = judge(paper_problem, plan.trajectory)
    assert plan.stats["feasible_by_own_check"]
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= bench.lower_bound(paper_problem)


def test_per_joint_gives_every_joint_its_own_ratios(paper_problem):
    plan = REGISTRY["bspline-ga"](**TINY, per_joint=True).plan(paper_problem, seed=0)
    ratios = np.array(plan.stats["genome"]["interior_ratios"])
    assert ratios.shape == (4, paper_problem.dof)
    assert len(plan.stats["decoding_ranges"]["low"]) == 4 * paper_problem.dof + 9


def test_uniform_and_random_path_points(paper_problem):
    uniform = REGISTRY["bspline-uniform"](**TINY).plan(paper_problem, seed=0)
    np.testing.assert_allclose(np.array(uniform.stats["genome"]["interior_ratios"])[:, 0], [0.2, 0.4, 0.6, 0.8])
    planner = REGISTRY["bspline-random"](**TINY)
    ratios = [np.array(planner.plan(paper_problem, seed=s).stats["genome"]["interior_ratios"]) for s in (0, 0, 1)]
    np.testing.assert_array_equal(ratios[0], ratios[1])
    assert not np.array_equal(ratios[0], ratios[2])


def test_the_literal_paper_version_jumps_from_rest(paper_problem):
    plan = REGISTRY["bspline-ga-paper"](**TINY).plan(paper_problem, seed=0)
    verdict = judge(paper_problem, plan.trajectory)
    assert not verdict.feasible and "boundary" in verdict.violated
    _, qd, qdd, _ = plan.trajectory.evaluate(np.array([0.0]))
    assert np.max(np.abs(qd)) > 1e-3  # a velocity jump at the start ...
    np.testing.assert_allclose(qdd, 0.0, atol=1e-9)  # ... with zero acceleration (module doc)
    assert len(plan.stats["genome"]["path_ratios"]) == 8


def test_stochastic_and_options_are_checked():
    for name in ("bspline-ga", "bspline-ga-paper", "bspline-uniform", "bspline-random"):
        assert REGISTRY[name].stochastic
    with pytest.raises(ValueError, match="unknown option"):
        REGISTRY["bspline-uniform"](per_joint=True)
    with pytest.raises(ValueError):
        REGISTRY["bspline-ga"](population="many")


@pytest.mark.parametrize("options, name", [(dict(population=1), "population"), (dict(samples=2), "samples"),
                                           (dict(margin=1.0), "margin"), (dict(margin=-5.0), "margin"),
                                           (dict(time_range=(0.0, 1.0)), "time_range"),
                                           (dict(time_range=[1, "a"]), "time_range"),
                                           (dict(shape_range=-0.1), "shape_range")])
def test_bad_settings_are_rejected_at_construction(options, name):
    with pytest.raises(ValueError, match=name):
        REGISTRY["bspline-ga"](**options)


@pytest.mark.parametrize("name, seed", [("bspline-random", 3), ("bspline-ga", 0)])
def test_the_dense_re_check_confirms_the_exact_fitness(paper_problem, name, seed):
    """bspline-random seed 3 once read a jerk ratio of 0.99900 at 16 samples and 1.00090 at 64:
    with exact maxima the winner sits on the critical values and the dense samples agree."""
    plan = REGISTRY[name]().plan(paper_problem, seed=seed)
    check = plan.stats["dense_check"]
    margin = ga_options.BSplineSearchOptions().margin
    assert check["time_rescale"] == 1.0 and check["ratios"] == check["ratios_before_rescale"]
    assert 1 - 1e-6 <= max(check["ratios"].values()) <= 1 + ga_fitness.DENSE_TOLERANCE
    verdict = judge(paper_problem, plan.trajectory)
    assert verdict.feasible and plan.stats["feasible_by_own_check"]
    assert 1 - margin - 1e-6 <= max(verdict.max_ratio.values()) <= 1 - margin + 1e-9


def test_without_time_scaling_the_dense_check_decides_feasibility(paper_problem):
    for seed in (0, 1):
        plan = REGISTRY["bspline-ga"](**TINY, time_scaling=False, time_range=(0.9, 1.6)).plan(paper_problem, seed=seed)
        check = plan.stats["dense_check"]
        assert check["time_rescale"] == 1.0 and check["ratios"] == check["ratios_before_rescale"]
        assert plan.stats["feasible_by_own_check"] == (max(check["ratios"].values()) <= 1)
        if plan.stats["feasible_by_own_check"]:
            assert judge(paper_problem, plan.trajectory).feasible
