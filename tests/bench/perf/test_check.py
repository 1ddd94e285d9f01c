"""The regression gate: passes on itself, fails on a doctored baseline, compares planning time only
with a calibration, reads perf files, rejects inputs that are not results."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from bench.perf.check import compare, compare_perf, compare_results
from bench.errors import InputError
from bench.sweep.results_file import read_rows
from methods.bspline_ga import BSplineUniformPlanner
from methods.ruckig_planner import RuckigPlanner
from methods.toppra_planner import ToppraPlanner

from results_builder import build_folder, write_rows

CONFIGS = [
    ("bspline-uniform", BSplineUniformPlanner, {"population": 30, "generations": 20}),
    ("toppra", ToppraPlanner, {}),
    ("ruckig", RuckigPlanner, {}),
]


@pytest.fixture(scope="module")
def current(tmp_path_factory, paper_problem):
    folder = tmp_path_factory.mktemp("current")
    rows = build_folder(folder, "handmade", {"table4": paper_problem}, CONFIGS, seeds=3)
    return folder, rows


def _doctored(tmp_path, rows, change) -> Path:
    rows = copy.deepcopy(rows)
    change(rows)
    write_rows(tmp_path, rows)
    return tmp_path


def _find(rows, method, seed=0):
    return next(row for row in rows if row["method"] == method and row["seed"] == seed)


def _faster_ruckig(factor):
    """A doctoring: the baseline's ruckig run took ``factor`` times its duration (and its bound
    was as much lower: a feasible run is never below its bound)."""
    def change(baseline):
        _find(baseline, "ruckig")["duration_s"] *= factor
        _find(baseline, "ruckig")["lower_bound_s"] *= min(factor, 1.0)
    return change


def test_gate_passes_on_itself(current):
    folder, _ = current
    result = compare(folder, folder)
    assert result.ok and result.regressions == []
    assert "no regression" in result.format()
    assert compare(folder / "results.jsonl", folder).ok


def test_gate_fails_on_a_doctored_baseline(current, tmp_path):
    folder, rows = current
    toppra = _find(rows, "toppra")
    assert not toppra["feasible"]

    def doctor(baseline):
        _faster_ruckig(0.99)(baseline)  # the baseline was 1 % faster
        _find(baseline, "toppra").update(feasible=True, status="ok", duration_s=3.6)  # and toppra was feasible
    result = compare(_doctored(tmp_path, rows, doctor), folder)
    kinds = {(r.kind, r.subject) for r in result.regressions}
    assert kinds == {("duration", "table4 / ruckig / seed 0"), ("feasibility", "table4 / toppra / seed 0")}
    text = result.format()
    assert "2 regression(s)" in text and "+1.0101 %" in text and "no longer feasible" in text


def test_deterministic_duration_tolerance_is_1e_6(current, tmp_path):
    folder, rows = current
    assert compare(_doctored(tmp_path / "a", rows, _faster_ruckig(1 - 5e-7)), folder).ok
    small = compare(_doctored(tmp_path / "b", rows, _faster_ruckig(1 - 2e-6)), folder)
    assert [r.kind for r in small.regressions] == ["duration"]


def test_stochastic_median_tolerance_is_half_a_percent(current):
    _, rows = current
    feasible = [row for row in rows if row["method"] == "bspline-uniform" and row["feasible"]]
    assert feasible, "the small GA budget should give at least one feasible seed"

    def scaled(factor):
        baseline = copy.deepcopy(rows)
        for row in baseline:
            if row["method"] == "bspline-uniform" and row["duration_s"] is not None:
                row["duration_s"] *= factor
        return baseline
    assert compare_results(scaled(0.997), rows).ok  # median rose 0.3 %
    regressions = compare_results(scaled(0.99), rows).regressions  # median rose 1 %
    assert [r.kind for r in regressions] == ["median duration"]
    assert regressions[0].subject == f"table4 / bspline-uniform ({len(feasible)} seeds)"


def test_missing_runs_regress_new_runs_do_not(current):
    _, rows = current
    fewer = [row for row in rows if row["method"] != "ruckig"]
    regressions = compare_results(rows, fewer).regressions
    assert [(r.kind, r.subject) for r in regressions] == [("missing", "table4 / ruckig / seed 0")]
    assert compare_results(fewer, rows).ok


def test_results_do_not_gate_planning_time_and_say_where_it_is_gated(current, tmp_path):
    folder, rows = current
    slower = _doctored(tmp_path, rows, lambda baseline: [row.update(planning_time_s=row["planning_time_s"] * 10)
                                                        for row in baseline])
    result = compare(folder, slower)
    assert result.ok and result.notes == ["planning time not compared: it is gated via perf JSON files "
                                          "(trajbench perf --json, then trajbench check on two of them)"]
    assert "note: planning time not compared: it is gated via perf JSON files" in result.format()


def _perf(calibration, medians, failed=0):
    return {"kind": "trajbench-perf", "format": 1, "calibration_s": calibration,
            "methods": {name: {"planning_time_s": {"median": m, "min": m, "max": m}, "failed": failed}
                        for name, m in medians.items()}}


def test_perf_files(tmp_path):
    base, slow, gone = tmp_path / "base.json", tmp_path / "slow.json", tmp_path / "gone.json"
    base.write_text(json.dumps(_perf(0.05, {"ruckig": 1e-4, "bspline-ga": 0.2})))
    slow.write_text(json.dumps(_perf(0.05, {"ruckig": 1e-4, "bspline-ga": 0.5})))
    gone.write_text(json.dumps(_perf(0.10, {"bspline-ga": 0.4})))
    assert compare(base, base).ok
    assert [(r.kind, r.subject) for r in compare(base, slow).regressions] == [("planning time", "bspline-ga")]
    assert compare(base, slow, time_factor=3).ok
    assert [(r.kind, r.subject) for r in compare(base, gone).regressions] == [("missing", "ruckig")]
    # a results folder holding perf.json stands for it
    (tmp_path / "baseline").mkdir()
    (tmp_path / "baseline" / "perf.json").write_text(base.read_text())
    assert len(compare(tmp_path / "baseline", slow).regressions) == 1
    failing = compare_perf(_perf(0.05, {"ruckig": 1e-4}), _perf(0.05, {"ruckig": 1e-4}, failed=2))
    assert [r.kind for r in failing.regressions] == ["failures"]


def test_inputs_that_are_not_results_are_input_errors(current, tmp_path):
    folder, rows = current
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    with pytest.raises(InputError, match="not a JSON line"):
        compare(text, folder)
    partial = tmp_path / "partial.jsonl"
    partial.write_text(json.dumps({k: v for k, v in rows[0].items() if k != "feasible"}) + "\n")
    with pytest.raises(InputError, match="missing feasible"):
        compare(folder, partial)
    with pytest.raises(InputError, match="no results"):
        compare(tmp_path / "nowhere", folder)
    perf = tmp_path / "perf.json"
    perf.write_text(json.dumps(_perf(0.05, {"ruckig": 1e-4})))
    with pytest.raises(InputError, match="perf file"):
        compare(perf, folder)
    bad_perf = tmp_path / "bad.json"
    bad_perf.write_text(json.dumps({"kind": "trajbench-perf"}))
    with pytest.raises(InputError, match="calibration_s"):
        compare(bad_perf, perf)
    with pytest.raises(InputError, match="time-factor"):
        compare(folder, folder, time_factor=0.5)


def test_command_line_exit_codes(current, tmp_path):
    folder, rows = current
    doctored = _doctored(tmp_path / "b", rows, _faster_ruckig(0.99))
    junk = tmp_path / "junk.jsonl"
    junk.write_text("not json\n")

    def check(baseline, current_path):
        return subprocess.run([sys.executable, "-m", "bench", "check", str(baseline), str(current_path)],
                              capture_output=True, text=True, cwd=Path(__file__).parents[3], timeout=120)
    same, regressed, bad = check(folder, folder), check(doctored, folder), check(junk, folder)
    assert same.returncode == 0 and "no regression" in same.stdout
    assert regressed.returncode == 1 and "| duration | table4 / ruckig / seed 0 |" in regressed.stdout
    assert bad.returncode == 2 and "not a JSON line" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.parametrize("duration", [None, -0.1, float("nan"), float("inf")])
@pytest.mark.parametrize("status, feasible", [("ok", True), ("ok", False), ("infeasible", True)])
def test_a_feasible_row_without_a_finite_duration_is_an_input_error(current, tmp_path, duration, status,
                                                                     feasible):
    folder, rows = current
    bad = _doctored(tmp_path, rows, lambda rows: rows[1].update(status=status, feasible=feasible,
                                                                duration_s=duration))
    with pytest.raises(InputError, match=r"results\.jsonl:[0-9]+: (a feasible run needs a finite duration_s >= 0|"
                                         r"not a JSON line of results \((NaN|Infinity) is not a JSON number\))"):
        compare(folder, bad)


def test_a_stationary_run_of_zero_duration_is_valid(current, tmp_path):
    folder, rows = current
    still = _doctored(tmp_path, rows, lambda rows: [row.update(status="ok", feasible=True, duration_s=0.0,
                                                               lower_bound_s=0.0) for row in rows])
    assert len(read_rows(still)) == len(rows)
