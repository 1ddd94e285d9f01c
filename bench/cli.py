"""The ``trajbench`` command (also ``python -m bench``).

Exit codes (:data:`EXIT_CODES`): 0 ok; 1 a regression or a failed check; 2 bad input; 3 the
environment failed (disk full, permission denied, workers or cluster lost, git missing, a worktree
that cannot be made, a timing process that died); 130 interrupted by Ctrl-C (finished runs kept;
``--resume`` continues). Every error is one line on stderr, no traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path

from bench.errors import (BAD_INPUT, ENVIRONMENT, INTERRUPTED, OK, REGRESSION, EnvironmentFailure,
                          HarnessDefect, InputError)

#: what each exit code means, as ``--help`` shows it
EXIT_CODES = """exit codes:
  0    ok
  1    a regression (check), a failed check, or a defect trajbench found in itself
  2    bad input: a suite file, an option, a results folder or file refused (one line on stderr)
  3    the environment failed: disk full, permission denied, workers that cannot start, a
       lost cluster, git or a worktree failing (stored runs are kept: --resume finishes the
       sweep once the cause is gone)
  130  interrupted (Ctrl-C); finished runs are kept, --resume continues"""


class _Formatter(argparse.HelpFormatter):
    """Wraps descriptions as usual; keeps the exit-code table (the epilog) as written."""

    def _fill_text(self, text, width, indent):
        return text if text == EXIT_CODES else super()._fill_text(text, width, indent)


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit code 2) and the exit codes at the end of ``--help``."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **{"formatter_class": _Formatter, "epilog": EXIT_CODES, **kwargs})

    def error(self, message):
        self.exit(BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def main(argv: list[str] | None = None) -> int:
    """Run the command line ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    if not hasattr(args, "handler"):
        build_parser().print_help(sys.stderr)
        return BAD_INPUT
    try:
        return args.handler(args, shlex.join(["trajbench", *argv]))
    except (InputError, ValueError) as error:
        return _fail(args.command, error, BAD_INPUT)
    except (EnvironmentFailure, OSError, MemoryError) as error:
        return _fail(args.command, error, ENVIRONMENT)
    except HarnessDefect as error:
        return _fail(args.command, error, REGRESSION)
    except KeyboardInterrupt:  # outside a sweep (which handles it itself): nothing to keep
        print(f"trajbench {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED


def _fail(command: str, error: BaseException, code: int) -> int:
    """Print ``error`` as one line on stderr; returns ``code``."""
    if isinstance(error, OSError) and not isinstance(error, EnvironmentFailure):
        where = f"{error.filename}: " if error.filename else ""
        text = f"{where}{error.strerror or error}"
    elif isinstance(error, MemoryError):
        text = f"out of memory{': ' + str(error) if str(error) else ''}"
    else:
        text = str(error)
    print(f"trajbench {command}: error: {' '.join(text.split())}", file=sys.stderr)
    return code


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="trajbench", description=(
        "Benchmark time-optimal, jerk-limited trajectory planners: run suites, render reports, "
        "time the planners, gate CI on regressions, export trajectories."))
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")

    run = commands.add_parser("run", help="run a suite into a results folder", description=(
        "Run every task x method config x seed of SUITE, judge each trajectory, store each row "
        "as it finishes (DIR/results.sqlite), then write DIR/results.jsonl, metadata.json, "
        "trajectories/*.npz and report.md. A DIR that already holds results (results.sqlite, results.jsonl, "
        "metadata.json, report.md or trajectories/) is refused unless --resume or --overwrite; --overwrite "
        "removes only trajbench's own files, once the new sweep has stored a run."))
    run.add_argument("suite", metavar="SUITE", help="a bundled suite (paper, random, segments, ...) "
                     "or a path to a .toml suite file")
    run.add_argument("--methods", metavar="A,B", type=_names,
                     help="only these method configs of the suite (labels or method names)")
    run.add_argument("--seeds", metavar="N", type=_seeds,
                     help="seeds 0..N-1 for stochastic methods (default: the suite's seeds)")
    run.add_argument("--out", metavar="DIR", type=Path, help="results folder (default reports/<suite name>)")
    run.add_argument("--quiet", action="store_true", help="no progress line or notes")
    run.add_argument("--no-report", action="store_true",
                     help="do not render report.md at the end (trajbench report DIR does it later)")
    group = run.add_mutually_exclusive_group()
    group.add_argument("--resume", action="store_true",
                       help="continue the sweep stored in DIR, skipping the runs it holds")
    group.add_argument("--overwrite", action="store_true", help="discard trajbench's results in DIR (nothing else)")
    run.add_argument("--workers", metavar="N", type=_non_negative_int,
                     help="worker processes (default: one per core; 0 runs in this process, "
                          "without a time limit); with --executor dask, those of the LocalCluster")
    run.add_argument("--time-limit", metavar="S", type=_positive_float, default=300.0,
                     help="seconds of planning per run before it is stopped and recorded as a timeout "
                          "(default 300; judging is not counted)")
    run.add_argument("--judge-time-limit", metavar="S", type=_positive_float, default=600.0,
                     help="seconds to judge a planned run and write its trajectory file before it is stopped "
                          "and recorded as unjudged (default 600)")
    run.add_argument("--executor", choices=("local", "dask"), default="local",
                     help="where runs execute: a process pool on this machine (local, the default) or a "
                          "Dask cluster (dask; pip install \"trajbench[dask]\")")
    run.add_argument("--address", metavar="HOST:PORT",
                     help="with --executor dask: the scheduler of a running Dask cluster (default: a "
                          "LocalCluster of --workers processes on 127.0.0.1, started for the run)")
    run.set_defaults(handler=_run)

    report = commands.add_parser("report", help="re-render the report of a results folder", description=(
        "Render DIR/report.md and DIR/figures/*.png from the stored results without running anything. "
        "It never deletes or changes a stored run: when DIR/results.sqlite holds runs that DIR/results.jsonl "
        "lacks (a sweep stopped before exporting them), results.jsonl is brought up to date; a store "
        "that is damaged, not trajbench's, or does not hold every run of results.jsonl is refused."))
    report.add_argument("out_dir", metavar="DIR", type=Path, help="a results folder")
    report.set_defaults(handler=_report)

    perf = commands.add_parser("perf", help="time each method's planning on the paper's task",
                               description=("Each method on the paper's task, warm-up then N runs: median, "
                                            "min, max planning time, with a calibration workload timed in "
                                            "the same process so machines compare as ratios."))
    perf.add_argument("--json", metavar="FILE", type=Path, help="also write the figures to FILE (JSON)")
    perf.add_argument("--methods", metavar="A,B", type=_names, help="only these methods (default: all)")
    perf.add_argument("--task", metavar="SUITE/TASK",
                      help="time the method configurations of a suite (bundled, or a .toml file) on one of its "
                           "tasks instead, each under its label (e.g. dynamics/table4; --methods picks labels)")
    perf.add_argument("--robot", metavar="R1,R2", type=_names,
                      help="time each method on the first task of each robot in the robots suite instead "
                           "(e.g. aubo_i5,panda,ur5), the robots taking turns; with the time per evaluation")
    perf.add_argument("--repeats", metavar="N", type=_positive_int,
                      help="timed runs per method (default 10; with --against, timed samples per method, "
                           "side and round, default 3)")
    perf.add_argument("--warmup", metavar="N", type=_non_negative_int,
                      help="untimed runs first (default 1)")
    perf.add_argument("--collision", action="store_true",
                      help="time the judge's collision check instead: the Panda against the ten obstacles of the "
                           "obstacles suite's clutter scene, per judge sample (--repeats applies)")
    against = perf.add_argument_group(
        "the planning-time gate", "--against REV times revision REV of the git checkout of the current "
        "directory and that checkout's working tree side by side, alternating them in fresh processes over "
        "several rounds, prints per method "
        "both medians, new/old and its 95 % interval, and exits 1 when the interval's lower end is above the "
        "time factor (2 for a bad REV, 3 when git or the temporary worktree fails)")
    against.add_argument("--against", metavar="REV", help="the revision to compare with (a hash, branch, tag, "
                         "HEAD~1, ...)")
    against.add_argument("--rounds", metavar="N", type=_bounded(int, 2, True, "an integer >= 2"),
                         help="rounds, each with a fresh process per side (default 8)")
    against.add_argument("--time-factor", metavar="F", type=_bounded(float, 1.0, True, "a number >= 1"),
                         help="the limit on the lower end of the new/old interval (default 1.3)")
    scaling = perf.add_argument_group("speed-up with workers", "--scaling SUITE times whole sweeps of SUITE "
                                      "instead (--methods selects its method configs)")
    scaling.add_argument("--scaling", metavar="SUITE", help="a bundled suite or a .toml file: its wall time "
                         "with each worker count of --workers, and the speed-up; 'segments' instead times "
                         "bspline-nlp (both solvers) and drake-kto against the segment count (--repeats, "
                         "--warmup apply)")
    scaling.add_argument("--workers", metavar="1,2", type=_counts, default=[1, 2],
                         help="worker counts to time, in order (default 1,2)")
    scaling.add_argument("--seeds", metavar="N", type=_seeds, help="seeds per stochastic method "
                         "(default: the suite's)")
    scaling.add_argument("--executor", choices=("local", "dask"), default="local",
                         help="the local process pool (default) or a Dask LocalCluster of that many workers")
    scaling.add_argument("--keep", metavar="DIR", type=Path,
                         help="keep the results folders (DIR/workers-N) instead of a temporary folder")
    perf.set_defaults(handler=_perf)

    check = commands.add_parser("check", help="exit 1 on a regression against a baseline", description=(
        "Compare CURRENT with BASELINE (results folders, results.jsonl files or perf JSON files) "
        "and exit 1 with a table of regressions: feasibility lost, a deterministic duration up "
        "by more than 1e-6 relative, a stochastic median up by more than 0.5 %, or a planning "
        "time (normalised by the calibration) up by more than the time factor."))
    check.add_argument("baseline", metavar="BASELINE", type=Path)
    check.add_argument("current", metavar="CURRENT", type=Path)
    check.add_argument("--time-factor", metavar="F", type=_positive_float, default=2.0,
                       help="allowed factor on normalised planning time (default 2)")
    check.set_defaults(handler=_check)

    export = commands.add_parser("export", help="export a run for a controller, or a results folder for "
                                 "Planner Arena", description=(
                                     "DIR RUN_ID --csv: a CSV a robot controller can stream (time, joint positions "
                                     "and velocities of run RUN_ID), at --rate from t = 0, the last row at the end of "
                                     "the motion; runs the judge rejected (unless --allow-infeasible), trajectory "
                                     "files with non-finite samples, outside DIR or not matching their run are "
                                     "refused. DIR --planner-arena FILE: append every run of DIR to FILE, an OMPL "
                                     "Planner Arena database (created if missing; a file that is not one is "
                                     "refused); runs already in FILE are skipped."))
    export.add_argument("out_dir", metavar="DIR", type=Path, help="a results folder")
    export.add_argument("run_id", metavar="RUN_ID", nargs="?", help="the run (see results.jsonl); with --csv")
    kind = export.add_mutually_exclusive_group(required=True)
    kind.add_argument("--csv", action="store_true", help="write one run as CSV")
    kind.add_argument("--planner-arena", metavar="FILE", type=Path,
                      help="append the folder's runs to this Planner Arena database (SQLite)")
    export.add_argument("--rate", metavar="HZ", type=_positive_float, default=None,
                        help="with --csv: sample rate, Hz (default 200)")
    export.add_argument("--controller", action="store_true",
                        help="with --csv: joint angles in the vendor controller's convention (Robot.to_controller)")
    export.add_argument("--out", metavar="FILE", type=Path, help="with --csv: destination (default beside the npz)")
    export.add_argument("--overwrite", action="store_true", help="with --csv: replace the --out FILE if it exists")
    export.add_argument("--allow-infeasible", action="store_true",
                        help="with --csv: export a run the judge rejected too (for inspection; never stream it to an "
                             "arm)")
    export.set_defaults(handler=_export)
    return parser


def _run(args, command: str) -> int:
    from bench.sweep.runner import run_sweep
    from bench.sweep.suite import load_suite

    suite = load_suite(args.suite)
    if args.methods:
        suite = suite.select_methods(args.methods)
    out_dir = args.out if args.out is not None else Path("reports") / suite.name
    summary = run_sweep(suite, out_dir, seeds=args.seeds, resume=args.resume, overwrite=args.overwrite,
                        workers=args.workers, time_limit_s=args.time_limit, executor=args.executor,
                        address=args.address, quiet=args.quiet, command=command,
                        judge_time_limit_s=args.judge_time_limit)
    if summary.interrupted:
        print(f"trajbench: interrupted before storing a run; the previous results in {out_dir} are back in place"
              if summary.restored else f"trajbench: interrupted; {summary.describe()}. Run the same command with "
              "--resume to finish the sweep.", file=sys.stderr)
        return INTERRUPTED
    if not args.quiet:
        print(f"trajbench: {summary.describe()}", file=sys.stderr)
    if not args.no_report:
        from bench.report.document import render

        print(render(out_dir))
    return OK


def _report(args, command: str) -> int:
    from bench.report.document import render
    from bench.sweep.folder import export_store

    if not args.out_dir.is_dir():
        raise InputError(f"{args.out_dir}: not a results folder")
    export_store(args.out_dir)
    print(render(args.out_dir))
    return OK


def _perf(args, command: str) -> int:
    if args.json is not None:
        _check_writable(args.json)
    if args.against is not None:
        return _against(args)
    if args.rounds is not None or args.time_factor is not None:
        raise InputError("--rounds and --time-factor belong to --against REV")
    if args.scaling is not None:
        return _scaling(args)
    if args.collision:
        if args.methods or args.robot or args.task:
            raise InputError("--collision times the judge, not the methods: no --methods, --robot or --task")
        from bench.perf.collision_check import format_collision_perf, run_collision_perf

        result = run_collision_perf(repeats=10 if args.repeats is None else args.repeats)
        print(format_collision_perf(result))
        _write_json(args.json, result)
        return OK
    from bench.perf.planning_time import format_perf, perf_task, run_perf

    if args.task is not None and args.robot is not None:
        raise InputError("--task and --robot choose the tasks two ways: give one of them")
    result = run_perf(methods=args.methods, repeats=10 if args.repeats is None else args.repeats,
                      warmup=1 if args.warmup is None else args.warmup, robot_names=args.robot,
                      task=None if args.task is None else perf_task(args.task))
    print(format_perf(result))
    _write_json(args.json, result)
    return OK


def _against(args) -> int:
    from bench.perf import side_by_side

    if args.scaling is not None:
        raise InputError("--against compares two revisions; --scaling times sweeps: one at a time")
    if args.robot is not None or args.task is not None:
        raise InputError("--against times the gate's tasks (bench/perf/tasks.py); --robot and --task are for "
                         "plain perf")
    def given(value, default):
        return default if value is None else value

    result = side_by_side.run_against(
        args.against, methods=args.methods, rounds=given(args.rounds, side_by_side.ROUNDS),
        repeats=given(args.repeats, side_by_side.REPEATS), warmup=given(args.warmup, side_by_side.WARMUP),
        time_factor=given(args.time_factor, side_by_side.TIME_FACTOR),
        progress=lambda text: print(f"trajbench perf --against: {text}", file=sys.stderr))
    print(side_by_side.format_against(result))
    _write_json(args.json, result)
    return REGRESSION if result["regressions"] else OK


def _scaling(args) -> int:
    from bench.perf.scaling import format_scaling, run_scaling
    from bench.sweep.suite import load_suite

    if args.scaling == "segments":
        return _segment_scaling(args)
    if args.repeats is not None or args.warmup is not None or args.robot is not None:
        raise InputError("--repeats, --warmup and --robot time single plans; --scaling times whole sweeps once "
                         "per worker count")
    suite = load_suite(args.scaling)
    if args.methods:
        suite = suite.select_methods(args.methods)
    result = run_scaling(suite, args.workers, seeds=args.seeds, executor=args.executor, folder=args.keep)
    print(format_scaling(result))
    _write_json(args.json, result)
    return OK


def _segment_scaling(args) -> int:
    from bench.perf.segments import format_segment_scaling, run_segment_scaling

    if args.methods is not None or args.robot is not None:
        raise InputError("--scaling segments times its own configurations on the paper's task: no --methods or --robot")
    result = run_segment_scaling(repeats=5 if args.repeats is None else args.repeats,
                                 warmup=1 if args.warmup is None else args.warmup)
    print(format_segment_scaling(result))
    _write_json(args.json, result)
    return OK


def _check_writable(path: Path) -> None:
    """Refuse, before any work, a ``--json`` destination that cannot be written.

    Raises
    ------
    InputError
        when ``path`` is a folder, or its folder does not exist or is not writable.
    """
    folder = path.parent
    if path.is_dir():
        raise InputError(f"--json {path}: is a folder, expected a file name")
    if not folder.is_dir():
        raise InputError(f"--json {path}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise InputError(f"--json {path}: not writable")


def _write_json(path: Path | None, result: dict) -> None:
    """Write ``result`` as indented JSON to ``path`` (nothing when None).

    Raises
    ------
    InputError
        when the file cannot be written after all (checked beforehand by :func:`_check_writable`).
    """
    if path is None:
        return
    try:
        path.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    except OSError as error:
        raise InputError(f"--json {path}: cannot write: {error.strerror or error}") from error


def _check(args, command: str) -> int:
    from bench.perf.check import compare

    result = compare(args.baseline, args.current, time_factor=args.time_factor)
    print(result.format())
    return REGRESSION if result.regressions else OK


def _export(args, command: str) -> int:
    if args.planner_arena is not None:
        from bench.report.planner_arena import export_planner_arena

        csv_options = [name for name, given in (("RUN_ID", args.run_id is not None), ("--rate", args.rate is not None),
                                                ("--controller", args.controller), ("--out", args.out is not None),
                                                ("--allow-infeasible", args.allow_infeasible),
                                                ("--overwrite", args.overwrite))
                       if given]
        if csv_options:
            raise InputError(f"--planner-arena exports the whole folder; {', '.join(csv_options)} belong(s) to --csv")
        print(export_planner_arena(args.out_dir, args.planner_arena).describe(args.planner_arena))
        return OK
    from bench.report.controller_csv import write_csv

    if args.run_id is None:
        raise InputError("--csv needs the RUN_ID of the run to export (see DIR/results.jsonl)")
    print(write_csv(args.out_dir, args.run_id, 200.0 if args.rate is None else args.rate, args.controller, args.out,
                    args.allow_infeasible, args.overwrite))
    return OK


def _names(text: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    if not names:
        raise argparse.ArgumentTypeError("expected comma-separated names")
    return names


def _bounded(convert, low: float, inclusive: bool, words: str):
    """An argparse type: ``convert(text)``, which must be >= ``low`` (or > when not
    ``inclusive``) and finite."""
    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            value = None
        if value is None or not (value >= low if inclusive else value > low) or value == float("inf"):
            raise argparse.ArgumentTypeError(f"expected {words}, got {text!r}")
        return value

    return parse


_positive_int = _bounded(int, 1, True, "a positive integer")
_non_negative_int = _bounded(int, 0, True, "an integer >= 0")
_positive_float = _bounded(float, 0.0, False, "a positive number")


def _seeds(text: str) -> int:
    """An argparse type: a positive number of seeds, at most ``bench.sweep.suite.MAX_SEEDS``."""
    from bench.sweep.suite import MAX_SEEDS

    seeds = _positive_int(text)
    if seeds > MAX_SEEDS:
        raise argparse.ArgumentTypeError(f"expected at most {MAX_SEEDS:,} seeds, got {text if len(text) < 30 else text[:27] + '...'}")
    return seeds


def _counts(text: str) -> list[int]:
    """An argparse type: comma-separated positive integers (e.g. worker counts)."""
    return [_positive_int(part.strip()) for part in text.split(",")]
