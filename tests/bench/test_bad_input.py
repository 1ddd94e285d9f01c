"""Bad input through the command line, in a subprocess (``python -m bench``): exit code 2, one
line on stderr naming the problem (file and line for suite files), no traceback, and nothing
written into the results folder. Start equal to goal is valid: every registered planner gives a
zero-duration motion or a clean row.

The subprocesses of all cases run a few at a time in one module fixture (each costs about a
second of interpreter start and imports)."""

from __future__ import annotations

import json
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

import methods

from harness_helpers import PAPER_SUITE, with_methods
from sweep_helpers import trajbench

Q_START = "q_start = [0.5236, 0.0, 2.0944, 1.0472, 1.5708, 1.0472]"
Q_GOAL = "q_goal = [0.0, 1.5708, 0.0, -1.5708, 0.0, 0.0]"
RUCKIG = 'name = "ruckig"'
PANDA_SCENE = ('name = "t"\nrobot = "panda"\n[[tasks]]\nname = "shelf"\n'
               'q_start = [0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.78]\nq_goal = [1.5, 0.3, 0.2, -1.5, 0.3, 2.0, 0.5]\n')
#: Python run before the command line, so that importing Dask fails as if it were not installed
WITHOUT_DASK = "import sys; sys.modules['distributed'] = None; sys.modules['dask'] = None"

#: (id, suite text (None: no suite file), the command line after ``trajbench``, where SUITE,
#: OUT, FILE stand for the suite file, the results folder, and a plain text file; the message)
CASES = [
    ("not TOML", PAPER_SUITE.replace('robot = "aubo_i5"', "robot = aubo_i5"), ["run", "SUITE"],
     "SUITE:2: not valid TOML: Invalid value"),
    ("missing q_start", PAPER_SUITE.replace(Q_START + "\n", ""), ["run", "SUITE"],
     "SUITE:4: task 'table4': missing q_start (a list of 6 joint angles, rad; or start_pose"),
    ("wrong length", PAPER_SUITE.replace(Q_GOAL, "q_goal = [0.0, 1.5708, 0.0]"), ["run", "SUITE"],
     "SUITE:7: task 'table4': q_goal: expected 6 numbers (one per joint), got 3"),
    ("a string for a number", PAPER_SUITE.replace("q_goal = [0.0,", 'q_goal = ["zero",'), ["run", "SUITE"],
     "SUITE:7: task 'table4': q_goal: entry 1 is 'zero', expected a number (rad)"),
    ("NaN", PAPER_SUITE.replace("q_start = [0.5236,", "q_start = [nan,"), ["run", "SUITE"],
     "SUITE:6: task 'table4': q_start: every entry must be finite"),
    ("infinity", PAPER_SUITE + "velocity = [1, 1, inf, 1, 1, 1]\n", ["run", "SUITE"],
     "SUITE:8: task 'table4': velocity: every entry must be finite"),
    ("zero limit", PAPER_SUITE + "jerk = [10, 10, 0, 10, 10, 10]\n", ["run", "SUITE"],
     "SUITE:8: task 'table4': jerk: every limit must be positive"),
    ("limit too small for Ruckig", with_methods(PAPER_SUITE + "jerk = [1e-300, 1, 1, 1, 1, 1]\n", RUCKIG), ["run", "SUITE"],
     "task 'table4': cannot compute the lower bound: Ruckig found no per-joint profile"),
    ("negative limit", PAPER_SUITE + "acceleration = [1, 1, 1, 1, 1, -1]\n", ["run", "SUITE"],
     "SUITE:8: task 'table4': acceleration: every limit must be positive"),
    ("start outside the joint range", PAPER_SUITE.replace("q_start = [0.5236,", "q_start = [3.2,"), ["run", "SUITE"],
     "SUITE:6: task 'table4': q_start: joint 1 = 3.2 rad is outside the joint range"),
    ("goal outside the joint range", PAPER_SUITE.replace("-1.5708, 0.0, 0.0]", "-1.5708, 0.0, -7.0]"), ["run", "SUITE"],
     "SUITE:7: task 'table4': q_goal: joint 6 = -7 rad is outside the joint range"),
    ("unknown robot", PAPER_SUITE.replace('robot = "aubo_i5"', 'robot = "ur5e"'), ["run", "SUITE"],
     "SUITE:2: unknown robot 'ur5e'; known robots: aubo_i5, panda, ur5"),
    ("unknown method", with_methods(PAPER_SUITE, RUCKIG, 'name = "rrt-star"'), ["run", "SUITE"],
     "SUITE:13: unknown method 'rrt-star'; registered methods: ruckig"),
    ("unknown option", with_methods(PAPER_SUITE, 'name = "ruckig"\nsmoothness = 3'), ["run", "SUITE"],
     "SUITE:11: method 'ruckig': unknown option 'smoothness'; known options:"),
    ("option of the wrong type", with_methods(PAPER_SUITE, 'name = "ruckig"\nsynchronization = 3'), ["run", "SUITE"],
     "SUITE:11: method 'ruckig': option 'synchronization': expected 'time' or 'phase', got 3"),
    ("unreachable pose", PAPER_SUITE.replace(Q_GOAL, "goal_pose = { xyz = [1.5, 0.0, 0.4], rpy = [0.0, 0.0, 0.0] }"),
     ["run", "SUITE"], "SUITE:7: task 'table4': goal_pose: no inverse-kinematics solution: out of reach:"),
    ("unreachable pose on the panda",
     'name = "t"\nrobot = "panda"\n[[tasks]]\nname = "reach"\nq_start = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]\n'
     'goal_pose = { xyz = [2.0, 0.0, 0.5], rpy = [0.0, 0.0, 0.0] }\n', ["run", "SUITE"],
     "SUITE:6: task 'reach': goal_pose: no inverse-kinematics solution: unreachable:"),
    ("unknown robot of a task", PAPER_SUITE.replace(Q_START, 'robot = "kuka"\n' + Q_START), ["run", "SUITE"],
     "SUITE:6: task 'table4': unknown robot 'kuka'"),
    ("missing robot file", PAPER_SUITE.replace('robot = "aubo_i5"', 'robot = "arms/mine.toml"'), ["run", "SUITE"],
     "mine.toml: cannot read the robot file: No such file or directory"),
    ("obstacles for a robot without a collision model",
     PAPER_SUITE + "obstacles = [{ sphere = 0.1, xyz = [0.5, 0.5, 0.5] }]\n", ["run", "SUITE"],
     "SUITE:8: task 'table4': obstacles: robot 'aubo_i5' has no collision model"),
    ("start in collision", PANDA_SCENE + "obstacles = [{ box = [2.0, 2.0, 2.0], xyz = [0, 0, 0] }]\n",
     ["run", "SUITE"], "SUITE:5: task 'shelf': q_start: in collision: panda_link1/0 penetrates obstacle 'box-1' by"),
    ("a box of negative size", PANDA_SCENE + "obstacles = [{ box = [0.2, -0.2, 0.2], xyz = [0, 0, 2] }]\n",
     ["run", "SUITE"], "SUITE:7: task 'shelf': obstacles: obstacle 1: box: every side length must be positive"),
    ("an obstacle of unknown kind", PANDA_SCENE + "obstacles = [{ cone = 0.2, xyz = [0, 0, 2] }]\n",
     ["run", "SUITE"], "SUITE:7: task 'shelf': obstacles: obstacle 1: expected { box = [x, y, z]"),
    ("--seeds 0", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--seeds", "0"],
     "argument --seeds: expected a positive integer, got '0'"),
    ("--seeds negative", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--seeds", "-3"],
     "argument --seeds: expected a positive integer, got '-3'"),
    ("--out is a file", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--out", "FILE"],
     "--out FILE: exists and is not a folder"),
    ("--out inside a file", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--out", "FILE/sub"],
     "--out FILE/sub: cannot create the folder"),
    ("--time-limit 0", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--time-limit", "0"],
     "argument --time-limit: expected a positive number, got '0'"),
    ("--executor dask without Dask", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--executor", "dask"],
     "--executor dask needs Dask, which is not installed"),
    # names become file names: 1 to 100 safe characters, never "." or ".."
    ("a 230-character task name", PAPER_SUITE.replace('name = "table4"', f'name = "{"x" * 230}"'), ["run", "SUITE"],
     "SUITE:5: task 1: name: expected 1 to 100 letters, digits, '.', '+', '-' and single '_', a letter or digit "
     "first (it becomes part of file names), got 'xxxx"),
    ("a suite named ..", PAPER_SUITE.replace('name = "t"', 'name = ".."'), ["run", "SUITE"],
     "SUITE:1: suite name: expected 1 to 100 letters"),
    ("a label named .", with_methods(PAPER_SUITE, 'name = "ruckig"\nlabel = "."'), ["run", "SUITE"],
     "SUITE:11: method 'ruckig': label: expected 1 to 100 letters"),
    # numbers and counts are bounded at validation
    ("a 400-digit integer", PAPER_SUITE.replace("q_start = [0.5236,", f"q_start = [1{'0' * 400},"), ["run", "SUITE"],
     "SUITE:6: task 'table4': q_start: entry 1 is an integer of about 401 digits, too large for a number (rad)"),
    ("a 400-digit option", with_methods(PAPER_SUITE, f'name = "bspline-ga"\npopulation = 1{"0" * 400}'), ["run", "SUITE"],
     "SUITE:11: method 'bspline-ga': option 'population': expected int, got an integer of about 401 digits"),
    # absurd but well-typed method options are refused at load, with their allowed range
    ("population = 10^9", with_methods(PAPER_SUITE, 'name = "bspline-ga"\npopulation = 1000000000'), ["run", "SUITE"],
     "SUITE:11: method 'bspline-ga': option 'population': expected 2 <= population <= 100,000, got 1,000,000,000"),
    ("time_range = [1e-300, 1e300]", with_methods(PAPER_SUITE, 'name = "bspline-ga"\ntime_range = [1e-300, 1e300]'),
     ["run", "SUITE"], "SUITE:11: method 'bspline-ga': option 'time_range': expected 0.001 <= low <= high <= 1000"),
    ("evaluations = 10^12", with_methods(PAPER_SUITE, 'name = "bspline-cmaes"\nevaluations = 1000000000000'),
     ["run", "SUITE"], "SUITE:11: method 'bspline-cmaes': option 'evaluations': expected evaluations <= 100,000,000"),
    ("segments = 100000", with_methods(PAPER_SUITE, 'name = "bspline-nlp"\nsegments = 100000'), ["run", "SUITE"],
     "SUITE:11: method 'bspline-nlp': option 'segments': expected 4 <= segments <= 1,000, got 100,000"),
    ("control_points = 10^6", with_methods(PAPER_SUITE, 'name = "drake-kto"\ncontrol_points = 1000000'), ["run", "SUITE"],
     "SUITE:11: method 'drake-kto': option 'control_points': expected control_points <= 1,000, got 1,000,000"),
    ("an hour-long OMPL budget", with_methods(PAPER_SUITE, 'name = "ompl-toppra"\nompl = { time_budget_s = 1e9 }'),
     ["run", "SUITE"], "SUITE:11: method 'ompl-toppra': option 'ompl': option 'time_budget_s': expected 0 <= "
                       "time_budget_s <= 3600, got 1e+09"),
    ("seeds = 10^12 in the file", with_methods(PAPER_SUITE.replace('robot = "aubo_i5"', 'robot = "aubo_i5"\nseeds = '
                                                                   '1000000000000'), RUCKIG), ["run", "SUITE"],
     "SUITE:3: seeds: expected at most 100,000 seeds, got 1000000000000"),
    ("--seeds 10^12", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--seeds", "1000000000000"],
     "argument --seeds: expected at most 100,000 seeds, got 1000000000000"),
    ("a sweep of over a million runs", with_methods(PAPER_SUITE, *(f'name = "bspline-ga"\nlabel = "ga-{n}"'
                                                                   for n in range(11))), ["run", "SUITE", "--seeds", "100000"],
     "the sweep would have 1,100,000 runs (1 tasks x 11 method configs, 100,000 seeds of each stochastic one), "
     "more than the 1,000,000 trajbench runs in one sweep"),
    # a label is never another method's name (--methods would select both)
    ("a label that is another method's name", with_methods(PAPER_SUITE, 'name = "ruckig"\nlabel = "poly5"',
                                                           'name = "poly5"'), ["run", "SUITE", "--methods", "poly5"],
     "SUITE:11: method 'ruckig': label 'poly5' is the name of another method (--methods poly5 would select both)"),
    ("check on a text file", None, ["check", "FILE", "FILE"], "FILE:1: not a JSON line of results"),
    ("check on a folder without results", None, ["check", "OUT", "OUT"], "OUT: no results here"),
]


def _unwritable_folder(tmp: Path) -> Path | None:
    """A folder this user cannot write to: a read-only one (not for root, who writes anywhere
    regardless of the mode; for root, /proc/sys if the kernel says it is not writable)."""
    if os.geteuid() != 0:
        folder = tmp / "read-only"
        folder.mkdir(mode=0o500)
        return folder
    system = Path("/proc/sys")
    return system if system.is_dir() and not os.access(system, os.W_OK) else None


def _run_case(folder: Path, suite_text: str | None, argv: list[str], prelude: str | None):
    folder.mkdir()
    (folder / "FILE").write_text("not results\n")
    if suite_text is not None:
        (folder / "SUITE").write_text(suite_text)
    out = folder / "OUT"
    args = [str(folder / arg) if arg in ("SUITE", "FILE", "OUT") else arg.replace("FILE", str(folder / "FILE"))
            for arg in argv]
    if argv[0] == "run" and "--out" not in argv:
        args += ["--out", str(out)]
    if argv[0] == "check":
        out.mkdir()
    return trajbench(*args, prelude=prelude)


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    """Case id -> (the finished subprocess, its folder); all cases run up front, 4 at a time."""
    tmp = tmp_path_factory.mktemp("bad-input")
    cases = [(what, text, argv) for what, text, argv, _ in CASES]
    unwritable = _unwritable_folder(tmp)
    if unwritable is not None:
        cases.append(("--out not writable", with_methods(PAPER_SUITE, RUCKIG), ["run", "SUITE", "--out", str(unwritable)]))
    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = {what: pool.submit(_run_case, tmp / f"case-{number}", text, argv,
                                     WITHOUT_DASK if "without Dask" in what else None)
                   for number, (what, text, argv) in enumerate(cases)}
        return {what: (future.result(), tmp / f"case-{number}") for number, (what, future) in enumerate(futures.items())}


def _assert_refused(done, folder: Path, message: str, code: int = 2) -> None:
    stderr = done.stderr
    assert done.returncode == code, stderr
    assert "Traceback" not in stderr and stderr.count("\n") == 1, stderr
    assert message.replace("SUITE", str(folder / "SUITE")).replace("FILE", str(folder / "FILE")).replace(
        "OUT", str(folder / "OUT")) in stderr, stderr
    out = folder / "OUT"
    assert not out.exists() or not any(out.iterdir()), sorted(out.iterdir())  # nothing half-done
    assert (folder / "FILE").read_text() == "not results\n"


@pytest.mark.parametrize("what, message", [(what, message) for what, _, _, message in CASES],
                         ids=[what for what, *_ in CASES])
def test_bad_input_is_one_line_and_exit_2(outcomes, what, message):
    _assert_refused(*outcomes[what], message)


def test_an_unwritable_output_folder_is_refused(outcomes):
    if "--out not writable" not in outcomes:
        pytest.skip("no folder here that this user cannot write to")
    done, folder = outcomes["--out not writable"]
    _assert_refused(done, folder, "the folder is not writable (permission denied)", code=3)  # the environment's


def test_start_equal_to_goal_is_a_judged_feasible_motion_for_every_method(tmp_path):
    """Every registered method (with its defaults) on a task that does not move."""
    suite = tmp_path / "still.toml"
    suite.write_text(PAPER_SUITE.replace(Q_GOAL, Q_START.replace("q_start", "q_goal")))
    out = tmp_path / "out"
    done = trajbench("run", suite, "--out", out, "--workers", "1", "--time-limit", "60", "--no-report", "--quiet")
    assert done.returncode == 0 and "Traceback" not in done.stderr, done.stderr
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    defaults = [name for name, planner in methods.REGISTRY.items() if getattr(planner, "default_in_suites", True)]
    assert sorted({row["method"] for row in rows}) == sorted(defaults)
    assert all(row["lower_bound_s"] == 0.0 and row["gap"] is None for row in rows)
    assert all(row["status"] == "ok" for row in rows), [row for row in rows if row["status"] != "ok"]
    durations = {row["method"]: row["duration_s"] for row in rows}
    for name in ("ruckig", "poly5", "bspline-ga", "bspline-uniform", "drake-kto"):
        assert durations[name] == 0.0
