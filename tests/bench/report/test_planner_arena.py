"""Planner Arena export, read back by Planner Arena's own loader: runs, planners, experiments and
their parameters, the status enum, progress; appends never duplicate; other files are refused."""

from __future__ import annotations

import json
import shutil
import sqlite3

import pytest

from bench.errors import InputError
from bench.report.planner_arena import export_planner_arena
from bench.sweep.results_file import read_rows
from methods import Problem
from methods.bspline_ga import BSplineGAPlanner
from methods.ruckig_planner import RuckigPlanner
from methods.toppra_planner import ToppraPlanner

from results_builder import build_folder

database = pytest.importorskip("plannerarena.database")

CONFIGS = [("bspline-ga", BSplineGAPlanner, {"population": 8, "generations": 4}),
           ("toppra", ToppraPlanner, {}), ("ruckig", RuckigPlanner, {})]


@pytest.fixture(scope="module")
def folder(tmp_path_factory, robot, paper_problem):
    folder = tmp_path_factory.mktemp("results")
    short = Problem(robot, [0.0, 0.3, 0.6, -0.2, 0.4, 0.0], [0.2, 0.1, 0.9, 0.1, 0.3, 0.4])
    build_folder(folder, "handmade", {"table4": paper_problem, "short": short}, CONFIGS, seeds=2,
                 store_trajectories=False)
    return folder


def _other_version(folder, tmp_path):
    """The same results as if run at another commit."""
    other = tmp_path / "other"
    shutil.copytree(folder, other)
    metadata = json.loads((other / "metadata.json").read_text())
    metadata.update(git_commit="abcdef1234567890", date="2025-02-01T00:00:00Z")
    (other / "metadata.json").write_text(json.dumps(metadata))
    return other


def test_planner_arena_reads_every_run_planner_and_task(folder, tmp_path):
    path = tmp_path / "bench.db"
    summary = export_planner_arena(folder, path)
    rows = read_rows(folder)
    assert (summary.runs, summary.experiments, summary.skipped) == (len(rows), 2, 0)
    data = database.load_database(path)
    assert len(data["runs"]) == len(rows)
    assert sorted(data["runs"]["planner"].cast(str).unique()) == ["bspline-ga", "ruckig", "toppra"]
    assert data["problem_names"] == ["handmade"]
    assert sorted(data["experiments"]["task"]) == ["short", "table4"]
    assert {"task", "robot", "dof", "lower bound", "velocity limit 1", "jerk limit 6"} <= set(data["parameters"])
    assert {"time", "duration", "gap", "status", "feasible", "seed", "max jerk ratio"} <= set(data["attributes"])
    assert data["experiments"]["version"].cast(str).unique().to_list() == ["0.1.0"]
    status = dict(zip(data["enums"]["value"], data["enums"]["description"]))
    assert status[0].startswith("ok") and status[1].startswith("infeasible")


def test_the_judges_figures_and_no_duration_for_an_infeasible_run(folder, tmp_path):
    path = tmp_path / "bench.db"
    export_planner_arena(folder, path)
    runs = database.load_database(path)["runs"]
    expected = {(row["task"], row["method"], row["seed"]): row for row in read_rows(folder)}
    for run in runs.iter_rows(named=True):
        row = expected[(run["task"], str(run["planner"]), run["seed"])]
        assert run["time"] == row["planning_time_s"] and run["max jerk ratio"] == row["max_ratio"]["jerk"]
        assert run["feasible"] == int(row["feasible"])
        if row["status"] == "ok":
            assert run["duration"] == row["duration_s"] and run["gap"] == row["gap"] and run["status"] == 0
        else:  # toppra breaks the jerk limit: its faster duration is not a result
            assert run["duration"] is None and run["gap"] is None and run["status"] == 1


def test_the_gas_best_so_far_is_its_progress(folder, tmp_path):
    path = tmp_path / "bench.db"
    export_planner_arena(folder, path)
    data = database.load_database(path)
    ga_runs = data["runs"].filter(data["runs"]["planner"].cast(str) == "bspline-ga")["id"].to_list()
    progress = data["progress"]
    assert set(progress["runid"].unique()) == set(ga_runs)
    assert len(progress) == 4 * len(ga_runs)  # one point per generation
    assert {"time", "best duration", "evaluations"} <= set(progress.columns)


def test_appending_adds_a_version_and_never_duplicates(folder, tmp_path):
    path = tmp_path / "bench.db"
    first = export_planner_arena(folder, path)
    again = export_planner_arena(folder, path)
    assert (again.runs, again.experiments, again.skipped) == (0, 0, first.runs)
    later = export_planner_arena(_other_version(folder, tmp_path), path)
    assert (later.runs, later.experiments) == (first.runs, 2)
    data = database.load_database(path)
    assert len(data["runs"]) == 2 * first.runs
    assert sorted(data["experiments"]["version"].cast(str).unique()) == ["0.1.0", "0.1.0+gabcdef1234"]


def test_a_file_that_is_not_a_planner_arena_database_is_refused_untouched(folder, tmp_path):
    text = tmp_path / "notes.db"
    text.write_text("my notes\n")
    other = tmp_path / "other.db"
    with sqlite3.connect(other) as connection:
        connection.execute("CREATE TABLE mine (x INTEGER)")
    before = other.read_bytes()
    empty = tmp_path / "empty.db"
    empty.touch()
    for path in (text, other, empty):
        with pytest.raises(InputError, match="not a Planner Arena database; refusing"):
            export_planner_arena(folder, path)
    assert text.read_text() == "my notes\n" and other.read_bytes() == before and empty.stat().st_size == 0
    with pytest.raises(InputError, match="is a folder"):
        export_planner_arena(folder, tmp_path)
    with pytest.raises(InputError, match="does not exist"):
        export_planner_arena(folder, tmp_path / "missing" / "bench.db")


def test_another_status_enum_is_refused_and_the_file_kept(folder, tmp_path):
    path = tmp_path / "ompl.db"
    export_planner_arena(folder, path)
    with sqlite3.connect(path) as connection:
        connection.execute("UPDATE enums SET description = 'Exact solution' WHERE value = 0")
    before = path.read_bytes()
    with pytest.raises(InputError, match="'status' enum is not trajbench's"):
        export_planner_arena(_other_version(folder, tmp_path), path)
    assert path.read_bytes() == before
