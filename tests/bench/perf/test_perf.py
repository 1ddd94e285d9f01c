"""The perf benchmark: a deterministic calibration, JSON-safe figures, failures counted, bad input.
No timed assertions: only the structure and the consistency of the figures."""

from __future__ import annotations

import json
import tomllib

import pytest

import methods
from bench.perf.calibration import calibration_times, workload
from bench.perf.check import compare
from bench.errors import InputError
from bench.perf.planning_time import PERF_KIND, format_perf, measure, paper_problem, perf_task, run_perf
from bench.sweep.suite import SUITES_DIR
from methods.bspline_nlp import BsplineNlpPlanner


@pytest.fixture
def paper_suite_loads():
    """perf reads the paper's task from the bundled paper suite, which loads only when every method
    it names is registered (as tests/bench/test_suite.py requires): a hard failure otherwise."""
    declared = {m["name"] for m in tomllib.loads((SUITES_DIR / "paper.toml").read_text())["methods"]}
    unregistered = sorted(declared - set(methods.REGISTRY))
    assert not unregistered, f"bench/suites/paper.toml names unregistered methods: {', '.join(unregistered)}"


def test_calibration_workload_is_deterministic():
    assert workload() == workload()
    times = calibration_times(2)
    assert len(times) == 2 and all(t > 0 for t in times)


def test_perf_runs_on_the_papers_task_and_is_json_safe(tmp_path, paper_suite_loads):
    problem = paper_problem()
    assert problem.q_goal.tolist() == [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]
    result = run_perf(methods=["ruckig"], repeats=3, warmup=1)
    assert result["kind"] == PERF_KIND and result["repeats"] == 3 and result["calibration_s"] > 0
    ruckig = result["methods"]["ruckig"]
    assert ruckig["runs"] == 3 and ruckig["failed"] == 0 and ruckig["error"] is None
    times = ruckig["planning_time_s"]
    assert times["min"] <= times["median"] <= times["max"]
    assert ruckig["ratio_to_calibration"] == pytest.approx(times["median"] / result["calibration_s"])
    assert "calculation_time_s" in ruckig["stats_time_s"]  # Ruckig's own clock, from its stats
    assert ruckig["first_call"]["planning_time_s"] > 0
    claimed = ruckig["method_planning_time_s"]
    assert claimed["min"] <= claimed["median"] <= claimed["max"]
    path = tmp_path / "perf.json"
    path.write_text(json.dumps(result))
    assert compare(path, path).ok  # the gate reads what perf writes
    table = format_perf(result)
    assert "| ruckig |" in table and "calibration workload" in table


def test_perf_on_a_torque_task_times_the_judge_with_and_without_its_torque_check(tmp_path):
    suite = tmp_path / "torque.toml"
    suite.write_text('name = "torque"\nrobot = "aubo_i5"\n\n[[tasks]]\nname = "t"\n'
                     "q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]\nq_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]\n"
                     "torque = [133.0, 133.0, 133.0, 13.5, 13.5, 13.5]\npayload = { mass = 5.0 }\n"
                     '[[methods]]\nname = "ruckig"\nlabel = "ruckig-scaled"\ntorque = "scale"\n'
                     '[[methods]]\nname = "poly5"\n')
    result = run_perf(methods=["ruckig-scaled"], repeats=1, warmup=0, task=perf_task(f"{suite}/t"))
    assert result["task"] == {"suite": str(suite), "name": "t"}
    assert list(result["methods"]) == ["ruckig-scaled"]  # the suite's config, by its label
    assert result["methods"]["ruckig-scaled"]["failed"] == 0
    timing = result["judge"]
    assert timing["samples"] > 1000 and timing["judge_s"] > 0 and timing["kinematic_judge_s"] > 0
    assert timing["torque_per_sample_s"] == pytest.approx(
        (timing["judge_s"] - timing["kinematic_judge_s"]) / timing["samples"])
    assert "of which the torque check" in format_perf(result)
    assert run_perf(methods=["ruckig"], repeats=1, warmup=0)["judge"]["torque_per_sample_s"] is None


@pytest.mark.parametrize("text, words", [("paper", "expected SUITE/TASK"), ("paper/nope", "has no task 'nope'"),
                                         ("nope/table4", "unknown suite 'nope'")])
def test_a_bad_perf_task_is_an_input_error(text, words):
    with pytest.raises(InputError, match=words):
        perf_task(text)


def test_perf_per_robot_alternates_the_robots_and_compares_evaluations():
    result = run_perf(methods=["ruckig", "bspline-ga"], repeats=1, warmup=0, robot_names=["aubo_i5", "panda"])
    assert result["robots"] == ["aubo_i5", "panda"] and result["task"] is None
    assert set(result["methods"]) == {"ruckig@aubo_i5", "ruckig@panda", "bspline-ga@aubo_i5", "bspline-ga@panda"}
    panda = result["methods"]["bspline-ga@panda"]
    assert (panda["robot"], panda["task"]) == ("panda", "panda-01")
    assert panda["per_evaluation_s"]["median"] == pytest.approx(panda["planning_time_s"]["median"] / 10_000)
    assert result["methods"]["ruckig@panda"]["per_evaluation_s"] is None
    ratio = result["per_evaluation_ratio"]["bspline-ga"]
    assert ratio["aubo_i5"] == {"median": 1.0, "min": 1.0}
    assert ratio["panda"]["min"] == pytest.approx(
        panda["per_evaluation_s"]["min"] / result["methods"]["bspline-ga@aubo_i5"]["per_evaluation_s"]["min"])
    assert "bspline-ga: time per evaluation / aubo_i5's (median, min): panda" in format_perf(result)
    with pytest.raises(InputError, match="--robot kuka: no task of it in the 'robots' suite"):
        run_perf(methods=["ruckig"], repeats=1, robot_names=["kuka"])


def test_a_failing_planner_is_counted(paper_suite_loads):
    entry = measure(BsplineNlpPlanner(max_iter=1), paper_problem(), repeats=2, warmup=0)  # IPOPT stops
    assert entry["failed"] == 2 and entry["runs"] == 2
    assert entry["planning_time_s"]["median"] >= 0  # a FAILED plan still reports its time


def test_bad_input():
    with pytest.raises(InputError, match="unknown method"):
        run_perf(methods=["warp-drive"], repeats=1)
    with pytest.raises(InputError, match="repeats"):
        run_perf(methods=["ruckig"], repeats=0)
    with pytest.raises(InputError, match="warmup"):
        run_perf(methods=["ruckig"], repeats=1, warmup=-1)


def test_perf_reports_the_harness_wall_time_not_the_method_s_claim(paper_suite_loads):
    from harness_helpers import UnderstatingPlanner

    entry = measure(UnderstatingPlanner(), paper_problem(), repeats=1, warmup=0)
    assert entry["planning_time_s"]["min"] >= UnderstatingPlanner.SLEEP_S
    assert entry["first_call"]["planning_time_s"] >= UnderstatingPlanner.SLEEP_S
    assert entry["method_planning_time_s"] == {"median": 1e-9, "min": 1e-9, "max": 1e-9}
    assert entry["first_call"]["method_planning_time_s"] == 1e-9


def test_perf_records_the_commit_it_timed(paper_suite_loads):
    from bench.sweep.metadata import git_state

    result = run_perf(methods=["paper-table3"], repeats=1, warmup=0)
    assert (result["git_commit"], result["git_dirty"]) == git_state()
    assert result["git_commit"] is None or len(result["git_commit"]) == 40


def test_every_gate_task_rebuilds_the_same_problem_from_its_spec():
    import robots
    from bench.perf.tasks import GATE_TASKS, PAPER_TASK
    from methods import Problem

    assert PAPER_TASK in GATE_TASKS and PAPER_TASK.label == "paper/table4"
    for task in GATE_TASKS:
        spec = json.loads(json.dumps(task.spec()))  # what a timing process receives
        rebuilt, problem = Problem(robots.load(spec["robot"]), **spec["problem"]), task.problem()
        assert spec["label"] == task.label
        for key in ("q_start", "q_goal", "velocity", "acceleration", "jerk"):
            assert getattr(rebuilt, key).tolist() == getattr(problem, key).tolist()


def test_the_gate_times_cmaes_and_de_on_the_paper_task_only():
    """Their fitness is bspline-ga's: its torque path is timed by bspline-ga on the dynamics task."""
    from bench.perf.side_by_side import _plan
    from bench.perf.tasks import GATE_TASKS

    names = ["bspline-ga", "bspline-cmaes", "bspline-de"]
    answers = {side: {"methods": names, "tasks": {task.label: None for task in GATE_TASKS}} for side in ("old", "new")}
    pairs = {(task, method) for task, method, _ in _plan(answers, [task.spec() for task in GATE_TASKS], None)["pairs"]}
    assert pairs == {("paper/table4", name) for name in names} | {("dynamics/table4", "bspline-ga")}
