"""Failures of the environment through the command line: a full disk and a read-only one end
the sweep with exit code 3 and one line, leave no temporary file, keep the store consistent,
and ``--resume`` finishes the sweep once the cause is gone. The disk is a small tmpfs mounted
for the test (skipped where this user cannot mount one)."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from bench.sweep.trajectory_file import read_npz

from harness_helpers import PAPER_SUITE, with_methods
from sweep_helpers import stored, trajbench

HERE = Path(__file__).resolve().parents[1] / "helpers"
TOYS = f"import sys; sys.path.insert(0, {str(HERE)!r}); import harness_helpers; harness_helpers.register()"
#: five runs of about 0.35 MB of trajectory each on the paper's task
METHODS = ('name = "ruckig"', 'name = "poly5"', 'name = "toy-seeded"')


def _mount(point: Path, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run(["mount", "-t", "tmpfs", "-o", ",".join(options), "tmpfs", str(point)],
                          capture_output=True, text=True)


@pytest.fixture
def disk(tmp_path):
    """A 1.2 MB tmpfs at ``tmp_path/disk``, unmounted at the end; ``disk.remount(*options)``."""
    point = tmp_path / "disk"
    point.mkdir()
    try:
        mounted = _mount(point, "size=1200k")
    except OSError as error:
        pytest.skip(f"cannot run mount: {error}")
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.strip()}")

    class Disk:
        path = point

        @staticmethod
        def remount(*options: str) -> None:
            done = subprocess.run(["mount", "-o", ",".join(("remount", *options)), str(point)],
                                  capture_output=True, text=True)
            assert done.returncode == 0, done.stderr

    yield Disk
    subprocess.run(["umount", "-l", str(point)], capture_output=True)


def _one_line(done, code: int, *fragments: str) -> None:
    assert done.returncode == code, done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr, done.stderr
    for fragment in fragments:
        assert fragment in done.stderr, done.stderr


def _consistent(out: Path) -> dict:
    """The stored runs, after checking that each one's trajectory file is whole."""
    runs = stored(out)
    with open(out / "results.jsonl") as lines:
        exported = [json.loads(line) for line in lines]
    assert {row["run_id"] for row in exported} <= set(runs)
    for run_id in runs:
        path = out / "trajectories" / f"{run_id}.npz"
        assert read_npz(path)["t"][0] == 0.0, run_id
    assert not list(out.rglob("*.tmp")), list(out.rglob("*.tmp"))
    return runs


def test_a_full_disk_stops_the_sweep_with_exit_3_and_resume_finishes_it(disk, tmp_path):
    suite = tmp_path / "suite.toml"
    suite.write_text(with_methods(PAPER_SUITE, *METHODS))
    out = disk.path / "out"
    command = ("run", suite, "--out", out, "--seeds", "3", "--workers", "1", "--no-report", "--quiet")
    full = trajbench(*command, prelude=TOYS)
    _one_line(full, 3, "No space left on device", "the sweep stopped:", "run the same command with --resume once "
                                                                        "the cause is gone")
    first = _consistent(out)
    assert 1 <= len(first) < 5, first

    disk.remount("ro")  # and read-only: permission denied is the environment's failure too
    read_only = trajbench(*command, "--resume", prelude=TOYS)
    _one_line(read_only, 3, "not writable")

    disk.remount("rw", "size=20m")  # the cause is gone
    done = trajbench(*command, "--resume", prelude=TOYS)
    assert done.returncode == 0, done.stderr
    runs = _consistent(out)
    assert len(runs) == 5 and {run: runs[run] for run in first} == first  # the stored runs were kept
    assert sorted(json.loads(line)["run_id"] for line in (out / "results.jsonl").read_text().splitlines()) == \
        sorted(runs)
