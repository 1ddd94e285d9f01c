"""Shared by the sweep tests: a second task for suites, and for the tests that drive the
command line in a subprocess: run ``python -m bench`` (plain, or with the toy planners of
``harness_helpers`` registered), read a store while a runner writes it, wait for rows, and
check that a runner's processes are all gone."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from contextlib import closing
from pathlib import Path

from bench.sweep.store import STORE_FILE

ROOT = Path(__file__).resolve().parents[3]
HERE = Path(__file__).resolve().parent

#: a short motion from the zero configuration, to append to ``harness_helpers.PAPER_SUITE``
SHORT_TASK = """
[[tasks]]
name = "short"
q_start = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
q_goal = [0.3, -0.2, 0.4, 0.5, -0.6, 0.2]
"""

#: ``python -c`` program: the command line with the toy planners registered
WITH_TOYS = ("import sys; sys.path.insert(0, sys.argv.pop(1)); import harness_helpers; harness_helpers.register(); "
             "from bench.cli import main; raise SystemExit(main(sys.argv[1:]))")


def environment() -> dict:
    """os.environ with the repository on PYTHONPATH."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}


def trajbench(*args, timeout: float = 120, prelude: str | None = None) -> subprocess.CompletedProcess:
    """``python -m bench ARGS`` (or, with ``prelude``, that Python code first, then the command
    line) run to the end."""
    command = ([sys.executable, "-m", "bench"] if prelude is None else
               [sys.executable, "-c", f"{prelude}\nimport sys; from bench.cli import main; raise SystemExit(main(sys.argv[1:]))"])
    return subprocess.run([*command, *map(str, args)], cwd=ROOT, env=environment(), capture_output=True, text=True,
                          timeout=timeout)


def with_toys(*args) -> subprocess.Popen:
    """The command line with the toy planners, started in its own process group (so that a
    signal can go to all of its processes, as Ctrl-C in a terminal does)."""
    return subprocess.Popen([sys.executable, "-c", WITH_TOYS, str(HERE), *map(str, args)], cwd=ROOT,
                            env=environment(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def stored(out: Path) -> dict:
    """run_id -> finished_at of the runs in the store of ``out`` ({} if there is none yet)."""
    if not (out / STORE_FILE).exists():
        return {}
    try:
        with closing(sqlite3.connect(f"file:{out / STORE_FILE}?mode=ro", uri=True)) as db:
            return dict(db.execute("SELECT run_id, finished_at FROM runs"))
    except sqlite3.OperationalError:  # being created
        return {}


def wait_for_rows(out: Path, count: int, process: subprocess.Popen, timeout: float = 60) -> None:
    """Until the store of ``out`` holds ``count`` rows (fails if ``process`` ends first)."""
    deadline = time.monotonic() + timeout
    while len(stored(out)) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "the sweep stored nothing in time"
        time.sleep(0.05)


def group_is_gone(process: subprocess.Popen, timeout: float = 15) -> bool:
    """Whether every process of ``process``'s group (see :func:`with_toys`) has exited within
    ``timeout`` s (a worker notices a killed runner within about a second)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.killpg(process.pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def interrupt_group(process: subprocess.Popen) -> None:
    """SIGINT to every process of the group, as Ctrl-C in a terminal."""
    os.killpg(process.pid, signal.SIGINT)
