"""bspline-nlp: the optimum of the GA's B-spline family by SQP or IPOPT, judge-feasible,
deterministic whatever ran before, never worse than the GA."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from bench import judge
from bench import lower_bound
from methods import REGISTRY, PlanStatus
from methods import nlp_phases, nlp_solvers
from methods.bspline_ga import BSplineGAPlanner
from methods.bspline_nlp import BsplineNlpPlanner

#: the optimum of the 7-segment family on the paper's task with the default 1e-3 margin, s
PAPER_OPTIMUM = 3.5644
#: a small GA budget for the tests
SMALL_GA = {"ga_population": 20, "ga_generations": 10}


@pytest.fixture(scope="module")
def planner():
    """One planner for the module: its CasADi problem is built once, on the first plan."""
    return BsplineNlpPlanner()



def test_registered_and_deterministic_by_default():
    assert REGISTRY["bspline-nlp"] is BsplineNlpPlanner
    assert BsplineNlpPlanner.stochastic is False
    assert BsplineNlpPlanner().stochastic is False
    assert BsplineNlpPlanner(init="ga").stochastic is True


@pytest.mark.parametrize("solver", ["auto", "sqp", "ipopt"])
def test_paper_task_reaches_the_family_optimum_with_every_solver(paper_problem, solver):
    plan = BsplineNlpPlanner(solver=solver).plan(paper_problem)
    assert plan.status is PlanStatus.OK, plan.message
    assert plan.stats["solver"] == ("ipopt" if solver == "ipopt" else "sqp")
    assert plan.stats["status"] in ("Solve_Succeeded", "Search_Direction_Becomes_Too_Small")
    assert plan.stats["iterations"] > 0 and plan.stats["build_time_s"] > 0
    verdict = judge(paper_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s == pytest.approx(PAPER_OPTIMUM, abs=1e-4)
    assert verdict.duration_s <= plan.stats["common_time_duration_s"] <= plan.stats["initial_duration_s"]


def test_ten_segments_take_ipopt_few_iterations(paper_problem):
    """The phase-2 start is scaled back inside the limits: it once began infeasible and crawled
    for 205 iterations at a tiny barrier (docs/methods.md)."""
    plan = BsplineNlpPlanner(segments=10, solver="ipopt").plan(paper_problem)
    assert plan.status is PlanStatus.OK, plan.message
    assert plan.stats["iterations"] <= 60
    assert plan.trajectory.duration == pytest.approx(3.50191, abs=1e-4)


@pytest.mark.parametrize("solver", ["sqp", "ipopt"])
def test_the_result_does_not_depend_on_what_ran_before(paper_problem, short_problem, random_problem, solver):
    """No solver memory survives a plan: qpOASES (phase 1) and DAQP (phase 2) would start from the
    last plan's working set."""
    other = random_problem(3)
    alone = BsplineNlpPlanner(solver=solver).plan(paper_problem).trajectory
    planner = BsplineNlpPlanner(solver=solver)
    for problem in (short_problem, other, paper_problem, other):
        planner.plan(problem)
    after = planner.plan(paper_problem).trajectory
    assert after.duration == alone.duration
    np.testing.assert_array_equal(after.T, alone.T)
    np.testing.assert_array_equal(after.Q, alone.Q)


def _use_the_exact_hessian(monkeypatch):
    """From here on the SQP uses the exact Hessian at every segment count, its solvers built afresh."""
    monkeypatch.setattr(nlp_phases, "SQP_BFGS_MAX_SEGMENTS", 0)
    monkeypatch.setattr(nlp_phases, "_CACHE", {})


@pytest.fixture
def exact_hessian(monkeypatch):
    """The SQP with the exact Hessian (on ``panda_08`` at 7 segments its phase 2 fails then, and so
    does IPOPT's from the same start)."""
    _use_the_exact_hessian(monkeypatch)


@pytest.mark.parametrize("segments", [7, 10])
def test_daqp_in_phase_two_ends_where_qpoases_does(paper_problem, random_problem, exact_hessian, monkeypatch,
                                                  segments):
    """With the exact Hessian, phase 2's QPs by DAQP (its dual active set; the plan in 0.77 of the
    time at 7 segments, 0.67 at 10) end in the same optimum as by qpOASES, from the same phase 1
    (docs/methods.md: measured on 81 tasks)."""
    problems = (paper_problem, random_problem(3))
    daqp = [BsplineNlpPlanner(segments=segments, solver="sqp").plan(problem) for problem in problems]
    monkeypatch.setitem(nlp_phases.SQP_QP_SOLVER, "free_time", "qpoases")
    monkeypatch.setattr(nlp_phases, "_CACHE", {})  # the solvers built again with qpOASES in phase 2
    qpoases = [BsplineNlpPlanner(segments=segments, solver="sqp").plan(problem) for problem in problems]
    for with_daqp, with_qpoases in zip(daqp, qpoases):
        assert with_daqp.status is with_qpoases.status is PlanStatus.OK
        assert with_daqp.stats["free_time_status"] in ("Solve_Succeeded", "Search_Direction_Becomes_Too_Small")
        assert with_daqp.trajectory.duration == pytest.approx(with_qpoases.trajectory.duration, abs=1e-8)
        np.testing.assert_allclose(with_daqp.trajectory.Q, with_qpoases.trajectory.Q, atol=1e-6)


def test_bfgs_ends_where_the_exact_hessian_does(paper_problem, random_problem, monkeypatch):
    """At 7 segments the SQP approximates the Hessian (BFGS): on the paper's task and a random one
    it ends in the optimum of the exact Hessian, in fewer phase-2 iterations (docs/methods.md: the
    same or a better optimum than IPOPT on 81 tasks, about half the time)."""
    problems = (paper_problem, random_problem(3))
    bfgs = [BsplineNlpPlanner(solver="sqp").plan(problem) for problem in problems]
    _use_the_exact_hessian(monkeypatch)
    exact = [BsplineNlpPlanner(solver="sqp").plan(problem) for problem in problems]
    for quasi_newton, newton in zip(bfgs, exact):
        assert quasi_newton.status is newton.status is PlanStatus.OK
        for phase in ("common_time", "free_time"):
            assert (quasi_newton.stats[f"{phase}_hessian"], newton.stats[f"{phase}_hessian"]) == ("bfgs", "exact")
        assert quasi_newton.stats["free_time_iterations"] < newton.stats["free_time_iterations"]
        assert quasi_newton.trajectory.duration == pytest.approx(newton.trajectory.duration, abs=1e-8)


def test_no_solver_prints_on_standard_output(paper_problem, exact_hessian, monkeypatch, capfd):
    """qpOASES prints its banner when its memory is allocated (every fresh phase-1 SQP, and phase
    2's where it is the QP solver); nothing of it reaches file descriptor 1 or ``sys.stdout``."""
    monkeypatch.setitem(nlp_phases.SQP_QP_SOLVER, "free_time", "qpoases")
    for solver in ("sqp", "ipopt"):
        assert BsplineNlpPlanner(segments=4, solver=solver).plan(paper_problem).status is PlanStatus.OK
    monkeypatch.undo()
    assert BsplineNlpPlanner(segments=4).plan(paper_problem).status is PlanStatus.OK
    assert capfd.readouterr().out == ""


def test_a_short_step_from_failed_qps_is_no_convergence(paper_problem, monkeypatch):
    """A QP that fails returns no step, which ``sqpmethod`` reports as a short one: with DAQP held
    to 2 iterations per QP phase 2 stops at once at its start (4.84 s, where the optimum is 3.56 s),
    and the gradient of the Lagrangian there says it is no KKT point; ``auto`` then runs IPOPT."""
    crippled = copy.deepcopy(nlp_solvers.QP_SOLVERS["daqp"])
    crippled["qpsol_options"]["daqp"]["iter_limit"] = 2
    monkeypatch.setitem(nlp_solvers.QP_SOLVERS, "daqp", crippled)
    monkeypatch.setattr(nlp_phases, "_CACHE", {})
    alone = BsplineNlpPlanner(solver="sqp").plan(paper_problem)
    assert alone.status is PlanStatus.FAILED
    assert alone.message == "the SQP failed in the free time phase: Search_Direction_Becomes_Too_Small"
    plan = BsplineNlpPlanner().plan(paper_problem)
    assert plan.status is PlanStatus.OK and plan.stats["solver"] == "ipopt"
    assert plan.stats["free_time_sqp_status"] == "Search_Direction_Becomes_Too_Small"
    assert judge(paper_problem, plan.trajectory).duration_s == pytest.approx(PAPER_OPTIMUM, abs=1e-4)


def test_auto_falls_back_to_ipopt_where_the_sqp_fails(paper_problem, monkeypatch):
    """With 11 segments the SQP fails (why auto stops at 10); IPOPT then solves."""
    monkeypatch.setattr(nlp_phases, "SQP_MAX_SEGMENTS", 11)
    alone = BsplineNlpPlanner(segments=11, solver="sqp").plan(paper_problem)
    assert alone.status is PlanStatus.FAILED and "the SQP failed" in alone.message
    plan = BsplineNlpPlanner(segments=11).plan(paper_problem)
    assert plan.status is PlanStatus.OK, plan.message
    assert plan.stats["solver"] == "ipopt"
    assert "free_time_sqp_status" in plan.stats or "common_time_sqp_status" in plan.stats
    assert judge(paper_problem, plan.trajectory).feasible


def test_limits_hold_on_the_whole_trajectory_and_the_bound_holds(planner, three_problems):
    """Not only at the NLP's samples: the judge's dense sampling sees every ratio <= 1."""
    plan = planner.plan(three_problems)
    verdict = judge(three_problems, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert max(verdict.max_ratio.values()) <= 1.0
    assert verdict.duration_s >= lower_bound(three_problems)
    assert verdict.duration_s <= 1.03 * lower_bound(three_problems)


def test_the_solver_is_built_once_and_problem_data_are_parameters(planner, paper_problem, short_problem):
    first = planner.plan(paper_problem)
    other = planner.plan(short_problem)
    again = planner.plan(paper_problem)
    assert not other.stats["built_now"] and not again.stats["built_now"]
    assert other.stats["build_time_s"] == first.stats["build_time_s"]
    assert other.trajectory.duration < 1.0 < first.trajectory.duration
    assert again.trajectory.duration == first.trajectory.duration
    assert planner.plan(paper_problem, seed=7).trajectory.duration == first.trajectory.duration


def test_twenty_segments_come_within_half_a_percent_of_the_bound(paper_problem):
    plan = BsplineNlpPlanner(segments=20).plan(paper_problem)
    verdict = judge(paper_problem, plan.trajectory)
    bound = lower_bound(paper_problem)
    assert verdict.feasible, verdict.reasons
    assert bound <= verdict.duration_s <= 1.005 * bound


def test_a_free_path_per_joint_is_no_slower(planner, paper_problem):
    shared = planner.plan(paper_problem).trajectory.duration
    plan = BsplineNlpPlanner(per_joint=True).plan(paper_problem)
    verdict = judge(paper_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s <= shared * (1 + 1e-6)


@pytest.mark.parametrize("seed", [0, 1])
def test_polishing_the_ga_never_loses_to_the_ga(paper_problem, seed):
    plan = BsplineNlpPlanner(init="ga", **SMALL_GA).plan(paper_problem, seed=seed)
    ga = BSplineGAPlanner(population=20, generations=10).plan(paper_problem, seed=seed)
    assert plan.stats["ga_duration_s"] == ga.trajectory.duration  # the same GA run
    verdict = judge(paper_problem, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert lower_bound(paper_problem) <= verdict.duration_s <= plan.stats["ga_duration_s"]
    again = BsplineNlpPlanner(init="ga", **SMALL_GA).plan(paper_problem, seed=seed)
    assert again.trajectory.duration == plan.trajectory.duration


@pytest.fixture(scope="module")
def panda_08():
    """A robots-suite task whose phase 2 fails from the tilted start with the default tilts under
    ``auto`` (SQP: Unknown_Failure; IPOPT from the SQP's phase 1: Infeasible_Problem_Detected;
    IPOPT from the untilted optimum solves)."""
    import robots
    from bench.sweep.suite import load_suite
    task = next(task for task in load_suite("robots").tasks if task.name == "panda-08")
    return task.problem(robots.load(task.robot))


def test_a_solver_chosen_by_name_is_not_retried(panda_08, monkeypatch):
    solve = nlp_phases.Run.phase

    def phase_two_fails(run, phase, start):  # the real solve, its success taken back in phase 2
        solution, message = solve(run, phase, start)
        return (solution, "phase 2 failed (in this test)") if phase == "free_time" else (solution, message)

    monkeypatch.setattr(nlp_phases.Run, "phase", phase_two_fails)
    alone = BsplineNlpPlanner(solver="ipopt").plan(panda_08)
    assert alone.status is PlanStatus.FAILED and "free_time_retry" not in alone.stats


def test_a_failed_phase_two_is_retried_from_the_phase_one_optimum(panda_08, exact_hessian):
    plan = BsplineNlpPlanner().plan(panda_08)
    assert plan.stats["free_time_status"] == "Infeasible_Problem_Detected"
    assert plan.stats["free_time_retry"] == "Solve_Succeeded" and "free_time_fallback" not in plan.stats
    verdict = judge(panda_08, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s < 0.99 * plan.stats["common_time_duration_s"]  # the retry found the free-time optimum


def test_where_the_retry_fails_too_the_phase_one_optimum_is_returned(panda_08, exact_hessian, monkeypatch):
    solve = nlp_phases.Run.phase

    def retry_fails(run, phase, start):  # the real solve, its success taken back for the retry
        solution, message = solve(run, phase, start)
        return (solution, "the retry failed (in this test)") if phase == "retry" else (solution, message)

    monkeypatch.setattr(nlp_phases.Run, "phase", retry_fails)
    plan = BsplineNlpPlanner().plan(panda_08)
    assert plan.status is PlanStatus.OK
    assert plan.stats["free_time_fallback"] == "common_time" and plan.stats["free_time_retry"].startswith("the retry failed")
    verdict = judge(panda_08, plan.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s == pytest.approx(plan.stats["common_time_duration_s"], rel=1e-6)


@pytest.mark.parametrize("solver", ["auto", "ipopt"])
def test_a_solver_failure_is_a_failed_plan(paper_problem, solver):
    plan = BsplineNlpPlanner(max_iter=1, solver=solver).plan(paper_problem)
    assert plan.status is PlanStatus.FAILED
    assert plan.trajectory is None
    assert plan.stats["common_time_solver"] == "ipopt"  # auto tried the SQP first
    assert plan.stats["common_time_status"] == "Maximum_Iterations_Exceeded"
    assert "IPOPT failed in the common time phase: Maximum_Iterations_Exceeded" in plan.message
    assert ("common_time_sqp_status" in plan.stats) == (solver == "auto")


@pytest.mark.parametrize("options, words", [
    ({"segments": 3}, "segments"),
    ({"samples": 1}, "samples"),
    ({"margin": 1.0}, "margin"),
    ({"tolerance": 0.0}, "tolerance"),
    ({"init": "random"}, "init"),
    ({"solver": "snopt"}, "solver"),
    ({"init": "ga", "segments": 20}, "segments=7"),
    ({"knots": 7}, "unknown option 'knots'"),
    ({"starts": 0}, "starts"),
])
def test_bad_options_are_rejected(options, words):
    with pytest.raises(ValueError, match=words):
        BsplineNlpPlanner(**options)


def _baseline_duration(task: str) -> float:
    """The judged duration of bspline-nlp on ``task`` in the committed CI baseline (one start)."""
    path = Path(__file__).resolve().parents[2] / "reports" / "baseline" / "results.jsonl"
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return next(row["duration_s"] for row in rows if row["task"] == task and row["method"] == "bspline-nlp")


def test_one_start_is_the_deterministic_nlp_of_the_baseline(planner, paper_problem):
    """``starts=1`` (the default) is the NLP as it was: the same control points bit for bit and
    the committed baseline's judged duration; the seed is not used."""
    default, one, seeded = planner.plan(paper_problem), BsplineNlpPlanner(starts=1).plan(paper_problem), \
        BsplineNlpPlanner(starts=1).plan(paper_problem, seed=5)
    assert BsplineNlpPlanner(starts=1).stochastic is False
    for plan in (one, seeded):
        np.testing.assert_array_equal(plan.trajectory.T, default.trajectory.T)
        np.testing.assert_array_equal(plan.trajectory.Q, default.trajectory.Q)
        assert "starts" not in plan.stats
    assert judge(paper_problem, one.trajectory).duration_s == _baseline_duration("table4")


def test_random_starts_are_seeded_never_worse_and_judge_feasible(planner, paper_problem, random_problem):
    problem = random_problem(3)
    many = BsplineNlpPlanner(starts=3)
    assert many.stochastic is True
    first, again, other = (many.plan(problem, seed=s) for s in (4, 4, 5))
    np.testing.assert_array_equal(first.trajectory.T, again.trajectory.T)
    np.testing.assert_array_equal(first.trajectory.Q, again.trajectory.Q)
    starts = first.stats["starts"]
    assert len(starts) == 3 and starts != other.stats["starts"]  # the random starts come from the seed
    single = planner.plan(problem)
    assert starts[0]["duration_s"] == single.trajectory.duration  # start 0 is the uniform start
    best = min(s["duration_s"] for s in starts if s["duration_s"] is not None)
    assert first.trajectory.duration == best == starts[first.stats["best_start"]]["duration_s"]
    assert first.trajectory.duration <= single.trajectory.duration
    verdict = judge(problem, first.trajectory)
    assert verdict.feasible, verdict.reasons
    assert verdict.duration_s >= lower_bound(problem) * (1 - 2e-3)
