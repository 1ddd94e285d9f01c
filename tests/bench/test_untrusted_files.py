"""Files trajbench reads are not trusted, through the command line: ``export`` refuses a run the
judge rejected (unless ``--allow-infeasible``), non-finite samples, a trajectory outside the
results folder or not matching its run, and bounds its rows, always ending at the goal;
``check`` validates a whole perf file before comparing (exit 2 naming the field)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from bench.cli import main

from harness_helpers import PAPER_SUITE, with_methods
from sweep_helpers import trajbench

RUCKIG, POLY3 = "table4__ruckig__s0", "table4__poly3__s0"
GOAL = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """ruckig (feasible) and poly3 (infeasible: its acceleration jumps) on the paper's task."""
    folder = tmp_path_factory.mktemp("untrusted")
    suite = folder / "suite.toml"
    suite.write_text(with_methods(PAPER_SUITE, 'name = "ruckig"', 'name = "poly3"'))
    done = trajbench("run", suite, "--out", folder / "out", "--workers", "0", "--no-report", "--quiet")
    assert done.returncode == 0, done.stderr
    return folder / "out"


def _copy(results: Path, tmp_path: Path) -> Path:
    out = tmp_path / "out"
    shutil.copytree(results, out)
    return out


def _edit_row(out: Path, run_id: str, **changes) -> None:
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    for row in rows:
        if row["run_id"] == run_id:
            row.update(changes)
    (out / "results.jsonl").write_text("".join(json.dumps(row) + "\n" for row in rows))


def _export(capsys, *argv) -> tuple[int, str, str]:
    code = main(["export", *map(str, argv), "--csv"])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def _refused(capsys, fragment: str, *argv) -> None:
    code, _, err = _export(capsys, *argv)
    assert code == 2 and fragment in err and err.count("\n") == 1 and "Traceback" not in err, err


def test_a_run_the_judge_rejected_is_exported_only_when_asked(results, tmp_path, capsys):
    dest = tmp_path / "poly3.csv"
    _refused(capsys, "run 'table4__poly3__s0' is not judge-feasible (status infeasible: boundary: joint 1 starts with "
                     "acceleration", results, POLY3, "--out", dest)
    assert not dest.exists()
    code, out, _ = _export(capsys, results, POLY3, "--out", dest, "--allow-infeasible")
    assert code == 0 and out.strip() == str(dest) and dest.is_file()


def test_a_file_given_by_name_is_replaced_only_when_asked(results, tmp_path, capsys):
    dest = tmp_path / "notes.csv"
    dest.write_text("a user's file\n")
    _refused(capsys, f"{dest} exists; pass --overwrite to replace it (nothing written)", results, RUCKIG, "--out", dest)
    assert dest.read_text() == "a user's file\n"
    code, out, _ = _export(capsys, results, RUCKIG, "--out", dest, "--overwrite")
    assert code == 0 and out.strip() == str(dest) and dest.read_text().startswith("t_s,q1_rad")


@pytest.mark.parametrize("path", ["/etc/hostname", "../outside.npz", "trajectories/../../outside.npz"])
def test_a_trajectory_path_leading_outside_the_folder_is_refused(results, tmp_path, capsys, path):
    out = _copy(results, tmp_path)
    shutil.copy(out / "trajectories" / f"{RUCKIG}.npz", tmp_path / "outside.npz")
    _edit_row(out, RUCKIG, trajectory=path)
    _refused(capsys, f"trajectory {path!r} is not a path inside the results folder", out, RUCKIG)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "outside.npz"]  # nothing written beside it


def test_a_link_out_of_the_folder_is_not_followed(results, tmp_path, capsys):
    out = _copy(results, tmp_path)
    outside = tmp_path / "elsewhere.npz"
    (out / "trajectories" / f"{RUCKIG}.npz").rename(outside)
    (out / "trajectories" / f"{RUCKIG}.npz").symlink_to(outside)
    _refused(capsys, f"run {RUCKIG!r}: its trajectory 'trajectories/{RUCKIG}.npz' leads outside", out, RUCKIG)


def _doctor_npz(out: Path, run_id: str, change) -> None:
    path = out / "trajectories" / f"{run_id}.npz"
    with np.load(path) as data:
        arrays = {name: data[name].copy() for name in data}
    change(arrays)
    np.savez_compressed(path, **arrays)


def test_non_finite_samples_are_never_exported(results, tmp_path, capsys):
    out = _copy(results, tmp_path)
    _doctor_npz(out, POLY3, lambda arrays: arrays["qd"].__setitem__((5, 2), np.nan))
    _refused(capsys, "qd holds NaN or infinite samples; refusing to export them", out, POLY3, "--allow-infeasible")


def test_a_trajectory_file_that_is_too_long_or_not_its_run_s_is_refused(results, tmp_path, capsys):
    out = _copy(results, tmp_path)

    def ending_at(seconds):
        def change(arrays):
            for name in arrays:
                arrays[name] = arrays[name][[0, -1]]
            arrays["t"][-1] = seconds
        return change
    _doctor_npz(out, RUCKIG, ending_at(1e9))  # a billion seconds: a billion rows at 1 Hz
    _refused(capsys, "t must increase from 0 to at most 3600 s, got 0 to 1e+09 s", out, RUCKIG, "--rate", "1")
    _doctor_npz(out, RUCKIG, ending_at(10.0))
    _refused(capsys, "ends at t = 10 s but its run 'table4__ruckig__s0' lasts 3.48", out, RUCKIG)


def test_any_rate_ends_at_the_goal(results, tmp_path, capsys):
    dest = tmp_path / "slow.csv"
    code, _, err = _export(capsys, results, RUCKIG, "--rate", "1e-300", "--out", dest)
    assert code == 0, err
    data = np.loadtxt(dest, delimiter=",", skiprows=1)
    duration = json.loads((results / "results.jsonl").read_text().splitlines()[1])["duration_s"]
    assert data[:, 0].tolist() == [0.0, pytest.approx(duration, abs=1e-6)]
    np.testing.assert_allclose(data[-1, 1:7], GOAL, atol=1e-9)
    assert np.all(data[-1, 7:] == 0)


@pytest.fixture(scope="module")
def perf_file():
    return json.loads((Path(__file__).resolve().parents[2] / "reports" / "baseline" / "perf.json").read_text())


@pytest.mark.parametrize("change, field", [
    (lambda perf: perf["methods"]["ruckig"].update(planning_time_s=5), "methods.ruckig.planning_time_s: expected null "
                                                                       "or an object with median, min and max (s), got 5"),
    (lambda perf: perf["methods"]["ruckig"].update(failed="none"), 'methods.ruckig.failed: expected an integer >= 0, '
                                                                   'got "none"'),
    (lambda perf: perf.update(calibration_s=float("nan")), "calibration_s: expected a positive number of seconds, "
                                                           "got NaN"),
    (lambda perf: perf["methods"]["poly5"]["planning_time_s"].pop("median"),
     "methods.poly5.planning_time_s.median: expected a number of seconds >= 0, got nothing (missing)"),
])
def test_check_validates_a_perf_file_before_comparing(perf_file, tmp_path, capsys, change, field):
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text(json.dumps(perf_file))
    doctored = json.loads(json.dumps(perf_file))
    change(doctored)
    bad.write_text(json.dumps(doctored))
    for argv in ([good, bad], [bad, good]):
        assert main(["check", *map(str, argv)]) == 2
        err = capsys.readouterr().err
        assert f"{bad}: {field}" in err and err.count("\n") == 1, err
