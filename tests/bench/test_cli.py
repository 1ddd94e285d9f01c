"""The command line: a real sweep through a subprocess, resume, Ctrl-C, SIGKILL then resume,
bad input (exit 2, one line, no traceback), --help everywhere, the delegating subcommands."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import methods
from bench.cli import main
from bench.lock import FolderLock
from bench.store import FIELDS, STORE_FILE
from bench.trajectory_file import read_npz

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent

sys.path.insert(0, str(HERE))  # --import-mode=importlib: the helper beside us
from harness_helpers import PAPER_SUITE, TOYS, with_methods  # noqa: E402

PAPER_BOUND_S = 3.4853

#: the command line with the toy planners registered (for a subprocess)
WITH_TOYS = ("import sys; sys.path.insert(0, sys.argv.pop(1)); import harness_helpers; harness_helpers.register(); "
             "from bench.cli import main; raise SystemExit(main(sys.argv[1:]))")


def _suite_file(folder: Path, *methods: str) -> Path:
    path = folder / "suite.toml"
    path.write_text(with_methods(PAPER_SUITE, *methods))
    return path


def _environment() -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def _trajbench(*args, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bench", *map(str, args)], cwd=ROOT, env=_environment(),
                          capture_output=True, text=True, timeout=timeout)


def _with_toys(*args) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", WITH_TOYS, str(HERE), *map(str, args)], cwd=ROOT,
                            env=_environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _stored(out: Path) -> dict:
    """run_id -> finished_at of the runs in the store of ``out`` ({} if there is none yet)."""
    if not (out / STORE_FILE).exists():
        return {}
    try:
        with sqlite3.connect(f"file:{out / STORE_FILE}?mode=ro", uri=True) as db:
            return dict(db.execute("SELECT run_id, finished_at FROM runs"))
    except sqlite3.OperationalError:  # being created
        return {}


def _wait_for_rows(out: Path, count: int, process: subprocess.Popen, timeout: float = 60) -> None:
    deadline = time.monotonic() + timeout
    while len(_stored(out)) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the sweep stored nothing in time"
        time.sleep(0.05)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A results folder made by ``python -m bench run`` with Ruckig on the paper's task (the
    report is rendered by ``trajbench report`` below, once)."""
    folder = tmp_path_factory.mktemp("cli")
    suite = _suite_file(folder, 'name = "ruckig"', 'name = "ruckig"\nlabel = "phase"\nsynchronization = "phase"')
    out = folder / "out"
    done = _trajbench("run", suite, "--out", out, "--quiet", "--workers", "1", "--no-report")
    return suite, out, done


def test_run_writes_rows_and_trajectories(swept):
    suite, out, done = swept
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # --quiet
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert [row["run_id"] for row in rows] == ["table4__phase__s0", "table4__ruckig__s0"]
    assert all(list(row) == list(FIELDS) for row in rows)
    for row in rows:
        assert row["status"] == "ok" and row["feasible"] and row["suite"] == "t" and row["seed"] == 0
        assert row["duration_s"] == pytest.approx(PAPER_BOUND_S, abs=1e-4)
        assert row["duration_s"] == pytest.approx(row["lower_bound_s"], rel=1e-9)
        arrays = read_npz(out / row["trajectory"])
        t = arrays["t"]
        assert t[0] == 0.0 and t[-1] == row["duration_s"] and (t[-1] - t[0]) / (len(t) - 1) <= 1e-3
        assert all(arrays[name].shape == (len(t), 6) for name in ("q", "qd", "qdd", "qddd"))
        np.testing.assert_allclose(arrays["q"][0], [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472], atol=1e-9)
        np.testing.assert_allclose(arrays["q"][-1], [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0], atol=1e-9)
    assert json.loads((out / "metadata.json").read_text())["command"].startswith("trajbench run ")
    assert done.stdout == "" and not (out / "report.md").exists()  # --no-report


def test_an_existing_folder_needs_resume(swept, capsys):
    suite, out, _ = swept
    assert main(["run", str(suite), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already holds results (results.sqlite); pass --resume" in err
    before = _stored(out)
    assert main(["run", str(suite), "--out", str(out), "--resume", "--workers", "0", "--no-report"]) == 0
    assert "0 of 0 runs done (nothing new), 2 already stored" in capsys.readouterr().err
    assert _stored(out) == before


def test_ctrl_c_keeps_finished_runs_and_says_how_to_resume(tmp_path):
    suite = _suite_file(tmp_path, 'name = "ruckig"', 'name = "toy-sleep"\nseconds = 60.0')
    out = tmp_path / "out"
    process = _with_toys("run", suite, "--out", out, "--workers", "1", "--no-report")
    _wait_for_rows(out, 1, process)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130, stderr
    assert "interrupted; 1 of 2 runs done (1 ok)" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr
    assert [json.loads(line)["run_id"] for line in (out / "results.jsonl").read_text().splitlines()] == [
        "table4__ruckig__s0"]


def test_sigkill_then_resume_stores_every_run_exactly_once(tmp_path, monkeypatch):
    suite = _suite_file(tmp_path, 'name = "ruckig"', 'name = "toy-sleep"\nseconds = 1.0',
                        'name = "ruckig"\nlabel = "phase"\nsynchronization = "phase"')
    out = tmp_path / "out"
    process = _with_toys("run", suite, "--out", out, "--workers", "1", "--quiet")
    _wait_for_rows(out, 1, process)
    process.kill()
    process.communicate(timeout=30)
    first = _stored(out)
    assert list(first) == ["table4__ruckig__s0"]
    for toy in TOYS:  # resume here, in this process, with the same planners
        monkeypatch.setitem(methods.REGISTRY, toy.name, toy)
    assert main(["run", str(suite), "--out", str(out), "--workers", "0", "--quiet", "--resume", "--no-report"]) == 0
    after = _stored(out)
    assert sorted(after) == ["table4__phase__s0", "table4__ruckig__s0", "table4__toy-sleep__s0"]
    assert after["table4__ruckig__s0"] == first["table4__ruckig__s0"]  # not recomputed
    with sqlite3.connect(out / STORE_FILE) as db:
        assert db.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == 3


def test_bad_input_through_a_subprocess_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER_SUITE.replace("q_goal = [0.0,", "q_goal = ['x',"))
    for args, fragment in (((bad,), f"{bad}:7: task 'table4': q_goal: entry 1 is 'x', expected a number"),
                           (("paper", "--seeds", "0"), "--seeds: expected a positive integer, got '0'")):
        done = _trajbench("run", *args, "--out", tmp_path / "out")
        assert done.returncode == 2 and fragment in done.stderr, done.stderr
        assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


def _bad_cases(tmp_path: Path):
    suite = _suite_file(tmp_path, 'name = "ruckig"')
    afile = tmp_path / "a-file"
    afile.write_text("")
    return [
        (["run", suite, "--seeds", "-1"], "--seeds: expected a positive integer, got '-1'"),
        (["run", suite, "--seeds", "two"], "--seeds: expected a positive integer, got 'two'"),
        (["run", suite, "--workers", "-2"], "--workers: expected an integer >= 0"),
        (["run", suite, "--time-limit", "0"], "--time-limit: expected a positive number"),
        (["run", suite, "--time-limit", "nan"], "--time-limit: expected a positive number"),
        (["run", suite, "--out", afile], "exists and is not a folder"),
        (["run", suite, "--out", afile / "sub"], "cannot create the folder"),
        (["run", suite, "--methods", "nope"], "--methods: nope not in suite 't'"),
        (["run", suite, "--resume", "--overwrite"], "not allowed with argument"),
        (["run", tmp_path / "missing.toml"], "missing.toml: cannot read the suite file"),
        (["run", "no-such-suite"], "unknown suite 'no-such-suite'"),
        (["run"], "the following arguments are required: SUITE"),
        (["run", suite, "--executor", "mars"], "invalid choice: 'mars'"),
        (["fly"], "invalid choice: 'fly'"),
        (["report", tmp_path / "nowhere"], "not a results folder"),
        (["export", tmp_path, "x"], "the following arguments are required: --csv"),
    ]


def test_bad_input_is_one_line_on_stderr_and_exit_2(tmp_path, capsys):
    for argv, fragment in _bad_cases(tmp_path):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exit_:  # argparse
            code = exit_.code
        err = capsys.readouterr().err
        assert code == 2, (argv, err)
        assert fragment in err and err.count("\n") == 1, (argv, err)


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "usage: trajbench" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere")
def test_an_unwritable_output_folder_is_refused(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    assert main(["run", str(_suite_file(tmp_path, 'name = "ruckig"')), "--out", str(locked)]) == 2
    assert "not writable" in capsys.readouterr().err


def test_a_folder_in_use_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    with FolderLock(out):
        assert main(["run", str(_suite_file(tmp_path, 'name = "ruckig"')), "--out", str(out), "--workers", "0"]) == 2
    assert f"{out} is in use by another trajbench run; wait for it" in capsys.readouterr().err


@pytest.mark.parametrize("command", [[], ["run"], ["report"], ["perf"], ["check"], ["export"]])
def test_help_everywhere(command, capsys):
    with pytest.raises(SystemExit) as exit_:
        main([*command, "--help"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: trajbench {' '.join(command)}".rstrip())


def test_report_re_exports_from_the_store_and_renders(swept, capsys):
    pytest.importorskip("bench.report")
    _, out, _ = swept
    (out / "results.jsonl").unlink()
    assert main(["report", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out / "report.md")
    assert len((out / "results.jsonl").read_text().splitlines()) == 2
    assert "3.485" in (out / "report.md").read_text()  # Ruckig's judged duration and the bound


def test_check_exits_1_on_a_regression(swept, tmp_path, capsys):
    pytest.importorskip("bench.check")
    _, out, _ = swept
    assert main(["check", str(out), str(out)]) == 0
    faster = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    for row in faster:
        row["duration_s"] *= 0.99  # the baseline was faster: the current run regressed
    baseline = tmp_path / "baseline.jsonl"
    baseline.write_text("".join(json.dumps(row) + "\n" for row in faster))
    assert main(["check", str(baseline), str(out)]) == 1
    capsys.readouterr()


def test_export_writes_a_csv(swept, tmp_path, capsys):
    pytest.importorskip("bench.export")
    _, out, _ = swept
    dest = tmp_path / "ruckig.csv"
    assert main(["export", str(out), "table4__ruckig__s0", "--csv", "--rate", "100", "--out", str(dest)]) == 0
    assert capsys.readouterr().out.strip() == str(dest)
    assert dest.is_file()
