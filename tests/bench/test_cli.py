"""The command line: a real sweep through a subprocess, resume, option errors (exit 2, one
line), --help everywhere, the delegating subcommands. (Bad input through a subprocess:
test_bad_input.py; signals and crashes: test_faults.py; Dask: test_dask.py.)"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bench.cli import main
from bench.sweep.lock import FolderLock
from bench.sweep.store import FIELDS
from bench.sweep.trajectory_file import read_npz

from harness_helpers import PAPER_SUITE, with_methods
from sweep_helpers import stored, trajbench

PAPER_BOUND_S = 3.4853


def _suite_file(folder: Path, *methods: str) -> Path:
    path = folder / "suite.toml"
    path.write_text(with_methods(PAPER_SUITE, *methods))
    return path


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """A results folder made by ``python -m bench run`` with Ruckig on the paper's task (the
    report is rendered by ``trajbench report`` below, once)."""
    folder = tmp_path_factory.mktemp("cli")
    suite = _suite_file(folder, 'name = "ruckig"', 'name = "ruckig"\nlabel = "phase"\nsynchronization = "phase"')
    out = folder / "out"
    done = trajbench("run", suite, "--out", out, "--quiet", "--workers", "1", "--no-report")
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
    assert err.count("\n") == 1 and "already holds results (results.sqlite, results.jsonl, metadata.json, " \
                                     "trajectories/); pass --resume" in err
    before = stored(out)
    assert main(["run", str(suite), "--out", str(out), "--resume", "--workers", "0", "--no-report"]) == 0
    assert "0 of 0 runs done (nothing new), 2 already stored" in capsys.readouterr().err
    assert stored(out) == before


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
        (["run", suite, "--address", "127.0.0.1:8786"], "--address is the Dask scheduler of --executor dask"),
        (["fly"], "invalid choice: 'fly'"),
        (["report", tmp_path / "nowhere"], "not a results folder"),
        (["export", tmp_path, "x"], "one of the arguments --csv --planner-arena is required"),
        (["export", tmp_path, "--csv"], "--csv needs the RUN_ID"),
        (["export", tmp_path, "x", "--planner-arena", tmp_path / "b.db"], "RUN_ID belong(s) to --csv"),
        (["export", tmp_path, "--planner-arena", afile], "not a Planner Arena database; refusing"),
        # refused before the benchmark runs, not with a traceback after it
        (["perf", "--methods", "ruckig", "--json", "/proc/x/y.json"],
         "--json /proc/x/y.json: the folder /proc/x does not exist"),
        (["perf", "--scaling", suite, "--json", tmp_path / "nowhere" / "f.json"], "nowhere does not exist"),
        (["perf", "--methods", "ruckig", "--json", tmp_path], "is a folder, expected a file name"),
        (["perf", "--scaling", "segments", "--methods", "ruckig"], "--scaling segments times its own configurations"),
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
    out = capsys.readouterr().out
    assert out.startswith(f"usage: trajbench {' '.join(command)}".rstrip())
    assert "exit codes:\n  0    ok\n" in out and "\n  3    the environment failed: disk full" in out  # every --help


def test_report_re_exports_from_the_store_and_renders(swept, capsys):
    pytest.importorskip("bench.report.document")
    _, out, _ = swept
    (out / "results.jsonl").unlink()
    assert main(["report", str(out)]) == 0
    assert capsys.readouterr().out.strip() == str(out / "report.md")
    assert len((out / "results.jsonl").read_text().splitlines()) == 2
    assert "3.485" in (out / "report.md").read_text()  # Ruckig's judged duration and the bound


def test_perf_scaling_times_the_sweep_per_worker_count(tmp_path, capsys):
    suite = _suite_file(tmp_path, 'name = "ruckig"', 'name = "ruckig"\nlabel = "phase"\nsynchronization = "phase"')
    figures = tmp_path / "scaling.json"
    assert main(["perf", "--scaling", str(suite), "--workers", "1,2", "--json", str(figures),
                 "--keep", str(tmp_path / "runs")]) == 0
    table = capsys.readouterr().out
    assert "trajbench perf --scaling: suite t, 2 runs (2 method configs, 1 seeds), executor local" in table
    result = json.loads(figures.read_text())
    assert [entry["workers"] for entry in result["results"]] == [1, 2] and result["rows_identical"] is True
    assert all(entry["counts"]["ok"] == 2 and entry["wall_s"] > 0 for entry in result["results"])
    assert result["results"][0]["speedup"] == 1.0
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == ["workers-1", "workers-2"]
    assert main(["perf", "--scaling", str(suite), "--repeats", "3"]) == 2
    assert "--scaling times whole sweeps" in capsys.readouterr().err


def test_check_exits_1_on_a_regression(swept, tmp_path, capsys):
    pytest.importorskip("bench.perf.check")
    _, out, _ = swept
    assert main(["check", str(out), str(out)]) == 0
    faster = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    for row in faster:
        row["duration_s"] *= 0.99  # the baseline was faster: the current run regressed
        row["lower_bound_s"] *= 0.99  # (a feasible run is never below its bound)
    baseline = tmp_path / "baseline.jsonl"
    baseline.write_text("".join(json.dumps(row) + "\n" for row in faster))
    assert main(["check", str(baseline), str(out)]) == 1
    capsys.readouterr()


def test_export_appends_to_a_planner_arena_database(swept, tmp_path, capsys):
    _, out, _ = swept
    dest = tmp_path / "bench.db"
    assert main(["export", str(out), "--planner-arena", str(dest)]) == 0
    assert "added 2 run(s) in 1 new experiment row(s)" in capsys.readouterr().out
    assert main(["export", str(out), "--planner-arena", str(dest)]) == 0
    again = capsys.readouterr().out
    assert "added 0 run(s)" in again and "2 run(s) already there, skipped" in again


def test_export_writes_a_csv(swept, tmp_path, capsys):
    pytest.importorskip("bench.report.controller_csv")
    _, out, _ = swept
    dest = tmp_path / "ruckig.csv"
    assert main(["export", str(out), "table4__ruckig__s0", "--csv", "--rate", "100", "--out", str(dest)]) == 0
    assert capsys.readouterr().out.strip() == str(dest)
    assert dest.is_file()
