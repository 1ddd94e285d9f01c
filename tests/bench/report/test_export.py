"""CSV export: uniform grid ending at the goal, the trajectory's values, controller convention, bad input
(the files it refuses: tests/bench/test_untrusted_files.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.errors import InputError
from bench.report.controller_csv import hermite, write_csv
from methods.ruckig_planner import RuckigPlanner

from results_builder import build_folder

RUN = "table4__ruckig__s0"


@pytest.fixture(scope="module")
def folder(tmp_path_factory, paper_problem):
    folder = tmp_path_factory.mktemp("results")
    build_folder(folder, "handmade", {"table4": paper_problem}, [("ruckig", RuckigPlanner, {})], seeds=1)
    return folder


def _read(path: Path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1)


def test_csv_samples_the_trajectory_on_a_uniform_grid(folder, paper_problem):
    path = write_csv(folder, RUN, 100.0)
    assert path == folder / "trajectories" / f"{RUN}_100hz.csv"
    header, data = _read(path)
    assert header == ["t_s", *(f"q{j}_rad" for j in range(1, 7)), *(f"qd{j}_rad_per_s" for j in range(1, 7))]
    trajectory = RuckigPlanner().plan(paper_problem).trajectory
    t = data[:, 0]
    assert len(t) == int(np.ceil(trajectory.duration * 100)) + 1
    assert np.allclose(np.diff(t[:-1]), 0.01, atol=1e-6)  # uniform ...
    assert t[-2] < trajectory.duration and t[-1] == pytest.approx(trajectory.duration, abs=1e-6)  # ... to the end
    q, qd, _, _ = trajectory.evaluate(t)
    assert np.abs(data[:, 1:7] - q).max() < 1e-8  # rad; the file holds 9 decimals
    assert np.abs(data[:, 7:] - qd).max() < 1e-6  # rad/s
    assert np.allclose(data[0, 1:7], paper_problem.q_start, atol=1e-9)
    assert np.allclose(data[-1, 1:7], paper_problem.q_goal, atol=1e-9)
    assert np.all(data[-1, 7:] == 0) and np.all(data[0, 7:] == 0)


def test_controller_convention_flips_joint_3(folder, robot):
    _, dh = _read(write_csv(folder, RUN, 50.0))
    path = write_csv(folder, RUN, 50.0, controller=True)
    assert path.name == f"{RUN}_controller_50hz.csv"
    _, controller = _read(path)
    assert np.array_equal(controller[:, 0], dh[:, 0])
    assert np.allclose(controller[:, 1:7], robot.to_controller(dh[:, 1:7]))
    assert np.allclose(controller[:, 7:], dh[:, 7:] * robot.controller_sign)
    assert np.allclose(controller[:, 3], -dh[:, 3]) and np.abs(dh[:, 3]).max() > 1


def test_explicit_destination(folder, tmp_path):
    dest = tmp_path / "sub" / "motion.csv"
    assert write_csv(folder, RUN, 1000.0, dest=dest) == dest and dest.is_file()


def test_hermite_is_exact_for_cubics():
    t = np.linspace(0.0, 1.0, 5)
    x = np.linspace(0.0, 1.0, 37)
    f = lambda s: np.stack([s**3 - 2 * s, 4 * s**2], axis=1)  # noqa: E731
    df = lambda s: np.stack([3 * s**2 - 2, 8 * s], axis=1)  # noqa: E731
    assert np.allclose(hermite(t, f(t), df(t), x), f(x), atol=1e-12)


@pytest.mark.parametrize("rate", [0.0, -5.0, 1000.5, float("nan")])
def test_rate_out_of_range_is_input_error(folder, rate):
    with pytest.raises(InputError, match="rate"):
        write_csv(folder, RUN, rate)


def test_unknown_run_or_missing_trajectory_is_input_error(folder, tmp_path):
    with pytest.raises(InputError, match="no run 'nope'"):
        write_csv(folder, "nope", 100.0)
    row = json.loads((folder / "results.jsonl").read_text().splitlines()[0])
    row["trajectory"] = None
    (tmp_path / "results.jsonl").write_text(json.dumps(row) + "\n")
    with pytest.raises(InputError, match="no stored trajectory"):
        write_csv(tmp_path, RUN, 100.0)
    row["trajectory"] = "trajectories/gone.npz"
    (tmp_path / "results.jsonl").write_text(json.dumps(row) + "\n")
    with pytest.raises(InputError, match="no stored trajectory"):
        write_csv(tmp_path, RUN, 100.0)


def test_controller_without_the_runs_robot_is_input_error(folder, tmp_path):
    (tmp_path / "trajectories").mkdir()
    (tmp_path / "results.jsonl").write_text((folder / "results.jsonl").read_text())
    (tmp_path / "trajectories" / f"{RUN}.npz").write_bytes((folder / "trajectories" / f"{RUN}.npz").read_bytes())
    assert write_csv(tmp_path, RUN, 100.0, controller=True).is_file()  # the row names its robot
    rows = [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]
    (tmp_path / "results.jsonl").write_text("".join(json.dumps({k: v for k, v in row.items() if k != "robot"}) + "\n"
                                                    for row in rows))  # rows from before they carried it
    assert write_csv(tmp_path, RUN, 100.0).is_file()  # the model's convention needs no robot
    with pytest.raises(InputError, match="needs the run's robot"):
        write_csv(tmp_path, RUN, 100.0, controller=True)
