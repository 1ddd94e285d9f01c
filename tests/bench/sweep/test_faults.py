"""Faults do not lose work: SIGKILL mid-sweep then --resume, Ctrl-C to the whole process
group, methods that raise / fail / hang / crash / return a trajectory the judge cannot
evaluate, and two runners on one folder. The runner runs in a real subprocess wherever a
signal is involved."""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path


from bench.sweep.jobs import STATUSES
from bench.report.document import render
from bench.sweep.runner import run_sweep
from bench.sweep.store import STORE_FILE
from bench.sweep.suite import parse_suite
from bench.sweep.trajectory_file import read_npz

from fault_planners import FAULT_REGISTRY
from harness_helpers import PAPER_SUITE, with_methods
from sweep_helpers import SHORT_TASK, group_is_gone, interrupt_group, stored, trajbench, wait_for_rows, with_toys


def _suite_file(folder: Path, *methods: str, extra: str = "") -> Path:
    path = folder / "suite.toml"
    path.write_text(with_methods(PAPER_SUITE + extra, *methods))
    return path


def _runs(out: Path) -> list[tuple]:
    """(task, method, seed, run_id, sweep_id, finished_at) of every stored run."""
    with sqlite3.connect(out / STORE_FILE) as db:
        return list(db.execute("SELECT task, method, seed, run_id, sweep_id, finished_at FROM runs"))


def test_sigkill_mid_sweep_then_resume_stores_every_run_exactly_once(tmp_path):
    suite = _suite_file(tmp_path, 'name = "ruckig"', 'name = "poly5"', 'name = "toy-seeded"',
                        'name = "toy-sleep"\nseconds = 0.4', extra=SHORT_TASK)
    out = tmp_path / "out"
    command = ("run", suite, "--out", out, "--workers", "2", "--seeds", "3", "--no-report")
    expected = {(task, method, seed) for task in ("table4", "short")
                for method, seeds in (("ruckig", 1), ("poly5", 1), ("toy-seeded", 3), ("toy-sleep", 1))
                for seed in range(seeds)}
    first = with_toys(*command, "--quiet")
    wait_for_rows(out, 3, first)
    first.kill()
    _, stderr = first.communicate(timeout=30)  # the orphaned workers write here too
    assert group_is_gone(first), "worker processes outlived the killed runner"
    assert stderr == "", stderr  # they exit quietly (no BrokenPipeError traceback)
    before = {run[3]: run for run in _runs(out)}
    assert 3 <= len(before) < len(expected)  # killed mid-sweep
    (out / "trajectories" / ".short__ruckig__s0.npz.12345.tmp").write_bytes(b"half a file")  # killed mid-write

    second = with_toys(*command, "--resume")
    _, stderr = second.communicate(timeout=120)
    assert second.returncode == 0, stderr
    assert f"{len(expected) - len(before)} runs of suite 't' ({len(before)} already stored)" in stderr
    runs = _runs(out)
    assert sorted((task, method, seed) for task, method, seed, *_ in runs) == sorted(expected)  # once each
    after = {run[3]: run for run in runs}
    assert {run_id: after[run_id] for run_id in before} == before  # not recomputed (same sweep, same time)
    assert {run[4] for run_id, run in after.items() if run_id not in before} == {2}
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert sorted(row["run_id"] for row in rows) == sorted(after)
    for row in rows:
        assert row["status"] == ("failed" if row["method"] == "toy-sleep" else "ok"), row
        if row["trajectory"]:
            assert read_npz(out / row["trajectory"])["t"][-1] == row["duration_s"]
    assert not list(out.glob("**/.*.tmp"))  # half-written files are cleaned up


def test_ctrl_c_to_the_process_group_keeps_finished_runs_and_says_how_to_resume(tmp_path):
    suite = _suite_file(tmp_path, 'name = "ruckig"', 'name = "toy-sleep"\nseconds = 60.0')
    out = tmp_path / "out"
    process = with_toys("run", suite, "--out", out, "--workers", "2", "--no-report")
    wait_for_rows(out, 1, process)
    interrupt_group(process)  # the runner and its workers, as Ctrl-C in a terminal
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    assert "interrupted; 1 of 2 runs done (1 ok)" in stderr and "with --resume to finish the sweep" in stderr
    assert [json.loads(line)["run_id"] for line in (out / "results.jsonl").read_text().splitlines()] == [
        "table4__ruckig__s0"]
    assert group_is_gone(process)


def test_misbehaving_methods_become_rows_and_the_sweep_goes_on(tmp_path):
    suite = parse_suite(with_methods(PAPER_SUITE, 'name = "toy-raise"', 'name = "toy-fail"', 'name = "toy-nan"',
                                     'name = "toy-backwards"', 'name = "toy-crash"', 'name = "toy-sleep"\nseconds = 30.0',
                                     'name = "ruckig"', 'name = "toy-exit"', 'name = "toy-not-a-plan"',
                                     'name = "toy-slow-judge"\nseconds = 30.0'), "t.toml", FAULT_REGISTRY)
    summary = run_sweep(suite, tmp_path, workers=2, time_limit_s=1.0, judge_time_limit_s=2.0, quiet=True,
                        registry=FAULT_REGISTRY)
    rows = {row["method"]: row for row in map(json.loads, (tmp_path / "results.jsonl").read_text().splitlines())}
    assert dict(summary.counts) == {"failed": 5, "infeasible": 2, "timeout": 1, "ok": 1, "unjudged": 1}
    expected = {  # method: (status, violated, start of the message or of the first reason)
        "toy-raise": ("failed", [], "RuntimeError: the toy planner's deliberate failure"),
        "toy-fail": ("failed", [], "no solution found (toy)"),
        "toy-nan": ("infeasible", ["evaluation"], "evaluation: trajectory.evaluate returned nan in q on joint 1"),
        "toy-backwards": ("infeasible", ["evaluation"], "evaluation: the duration is -2 s, negative"),
        "toy-crash": ("failed", [], "the worker process died while running it (exit code 3): the method ended its "
                                    "process (e.g. os._exit)"),
        "toy-sleep": ("timeout", [], "no result within the time limit of 1 s; the worker was killed"),
        "ruckig": ("ok", [], ""),
        "toy-exit": ("failed", [], "the method called sys.exit(3)"),
        "toy-not-a-plan": ("failed", [], "plan returned dict {'duration': 1.0}, not a methods.Plan"),
        "toy-slow-judge": ("unjudged", [], "planned in "),
    }
    for method, (status, violated, text) in expected.items():
        row = rows[method]
        assert (row["status"], row["violated"], row["feasible"]) == (status, violated, status == "ok"), row
        assert (row["reasons"] or [""])[0].startswith(text), row
        assert (row["trajectory"] is None) == (status != "ok"), row
    counts = _status_table(render(tmp_path).read_text())
    for method, (status, _, _) in expected.items():  # the report counts each run under its status
        assert {s: counts[method][s] for s in STATUSES} == {s: str(int(s == status)) for s in STATUSES}, method


def test_in_this_process_a_method_that_exits_or_returns_no_plan_is_a_failed_row(tmp_path):
    """``--workers 0``: the method's sys.exit does not end the runner."""
    suite = _suite_file(tmp_path, 'name = "toy-exit"', 'name = "toy-not-a-plan"', 'name = "ruckig"')
    out = tmp_path / "out"
    process = with_toys("run", suite, "--out", out, "--workers", "0", "--no-report", "--quiet")
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 0 and stderr == "", stderr
    rows = {row["method"]: row for row in map(json.loads, (out / "results.jsonl").read_text().splitlines())}
    assert (rows["toy-exit"]["status"], rows["toy-exit"]["message"]) == ("failed", "the method called sys.exit(3)")
    assert rows["toy-not-a-plan"]["message"] == "plan returned dict {'duration': 1.0}, not a methods.Plan"
    assert rows["ruckig"]["status"] == "ok"


def test_the_time_limit_bounds_planning_and_judging_has_its_own(tmp_path):
    """A run planned at once but slow to judge is not a timeout; past the judging limit it is
    ``unjudged``, and the report and the gate count it so."""
    suite = _suite_file(tmp_path, 'name = "toy-slow-judge"\nseconds = 0.6',
                        'name = "toy-slow-judge"\nlabel = "slower"\nseconds = 30.0')
    out = tmp_path / "out"
    process = with_toys("run", suite, "--out", out, "--workers", "2", "--time-limit", "0.5", "--judge-time-limit",
                        "3", "--quiet")
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    rows = {row["method"]: row for row in map(json.loads, (out / "results.jsonl").read_text().splitlines())}
    slow = rows["toy-slow-judge"]  # judging took about 2 s, 4 times the time limit
    assert slow["status"] == "ok" and slow["planning_time_s"] < 0.5, slow
    slower = rows["slower"]
    assert slower["status"] == "unjudged" and slower["duration_s"] is None and not slower["feasible"], slower
    assert slower["message"].startswith("planned in ") and "took longer than the judging limit of 3 s" in \
        slower["message"]
    assert _status_table((out / "report.md").read_text())["slower"]["unjudged"] == "1"
    baseline = tmp_path / "baseline.jsonl"
    baseline.write_text("".join(json.dumps({**row, "status": "ok", "feasible": True, "duration_s": 3.5})
                                + "\n" for row in rows.values()))
    gate = with_toys("check", baseline, out)
    stdout, _ = gate.communicate(timeout=60)
    assert gate.returncode == 1 and "| feasibility | table4 / slower / seed 0 | feasible, 3.5000 s | unjudged |" \
        in stdout, stdout


def _status_table(text: str) -> dict:
    """method -> {column: cell} of the report's table that has a column per status."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines)
                 if line.startswith("| method |") and all(f"| {s} |" in line for s in STATUSES))
    header = [cell.strip() for cell in lines[start].strip("|").split("|")]
    table = {}
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        cells = dict(zip(header, (cell.strip() for cell in line.strip("|").split("|"))))
        table[cells["method"]] = cells
    return table


def test_a_second_runner_on_the_same_folder_refuses_and_the_first_finishes(tmp_path):
    suite = _suite_file(tmp_path, 'name = "ruckig"', 'name = "toy-sleep"\nseconds = 5.0')
    out = tmp_path / "out"
    first = with_toys("run", suite, "--out", out, "--workers", "1", "--quiet", "--no-report")
    wait_for_rows(out, 1, first)
    others = [with_toys("run", suite, "--out", out, "--workers", "1", "--quiet", *flags)
              for flags in ((), ("--resume",), ("--overwrite",))]
    for other in others:
        _, stderr = other.communicate(timeout=60)
        assert other.returncode == 2, stderr
        assert stderr.strip() == f"trajbench run: error: {out} is in use by another trajbench run; wait for it to " \
                                 "finish or choose another --out"
    assert first.poll() is None  # they were refused while it ran
    _, stderr = first.communicate(timeout=60)
    assert first.returncode == 0, stderr
    assert sorted(stored(out)) == ["table4__ruckig__s0", "table4__toy-sleep__s0"]
    with sqlite3.connect(out / STORE_FILE) as db:
        assert db.execute("SELECT COUNT(*) FROM sweeps").fetchone()[0] == 1  # the refused ones wrote nothing


def test_short_moves_are_judged_soundly_through_the_command_line(tmp_path):
    """poly3 on a 1e-10 rad move is not feasible below the bound (its jump from rest is seen);
    poly5 on a 1e-6 rad move is feasible (its derivatives agree)."""
    tiny = PAPER_SUITE.replace("q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]",
                               "q_goal = [0.5236000001, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]")
    short = PAPER_SUITE.replace('name = "table4"', 'name = "micro"').replace(
        "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]", "q_goal = [0.5236, 0.0, 2.0944, 1.0472, 1.570801, 1.0472]")
    suite = tmp_path / "tiny.toml"
    suite.write_text(with_methods(tiny + short[short.index("[[tasks]]"):], 'name = "poly3"', 'name = "poly5"'))
    out = tmp_path / "out"
    process = with_toys("run", suite, "--out", out, "--workers", "0", "--no-report", "--quiet")
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 0, stderr
    rows = {row["run_id"]: row for row in map(json.loads, (out / "results.jsonl").read_text().splitlines())}
    assert rows["table4__poly3__s0"]["status"] == "infeasible" and rows["table4__poly3__s0"]["gap"] < 0
    assert rows["table4__poly3__s0"]["violated"] == ["boundary"]
    assert rows["micro__poly5__s0"]["status"] == "ok" and rows["micro__poly5__s0"]["gap"] > 0
    assert all(row["gap"] >= 0 for row in rows.values() if row["feasible"])


def test_a_feasible_run_below_the_bound_stops_the_sweep_loudly_and_is_not_stored(tmp_path):
    """A defect of the bound (here made on purpose: twice the true bound) or of the judge is the
    harness's, never a row: exit 1 and one line."""
    suite = _suite_file(tmp_path, 'name = "ruckig"')
    out = tmp_path / "out"
    done = trajbench("run", suite, "--out", out, "--workers", "0", "--no-report", "--quiet",
                     prelude="import bench.sweep.runner as runner; bound = runner.lower_bound; "
                             "runner.lower_bound = lambda problem: 2 * bound(problem)")
    assert done.returncode == 1 and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    assert "run 'table4__ruckig__s0' is judged feasible in 3.48526 s, below its certified lower bound 6.97052 s " \
           "(gap -50.00%): a defect of trajbench's judge or bound, not a result; it was not stored" in done.stderr
    assert stored(out) == {} and (out / "results.jsonl").read_text() == ""
