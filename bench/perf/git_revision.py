"""Git for ``trajbench perf --against``: the checkout holding a folder, a revision resolved in
it, its working tree described, and the revision checked out in a temporary worktree that is
removed again however the block is left.
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from bench.errors import EnvironmentFailure, InputError


@dataclass(frozen=True)
class Revision:
    """A commit of a checkout.

    Attributes
    ----------
    name : what the user wrote (``HEAD~1``, a tag, a hash)
    commit : the full hash it resolves to
    subject : the first line of its message
    """

    name: str
    commit: str
    subject: str


def git(root: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """``git -C root ARGS`` (not checked), its output as text.

    Raises
    ------
    EnvironmentFailure
        when git cannot be run at all (not installed, not on PATH) or does not answer in time.
    """
    try:
        return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError as error:
        raise EnvironmentFailure("git is not installed (or not on PATH); perf --against needs it") from error
    except (OSError, subprocess.TimeoutExpired) as error:
        raise EnvironmentFailure(f"git {' '.join(args[:2])} failed: {error}") from error


def _first_line(done: subprocess.CompletedProcess) -> str:
    lines = (done.stderr or done.stdout).strip().splitlines()
    return lines[0] if lines else f"exit code {done.returncode}"


def checkout_of(folder: Path) -> Path:
    """The top folder of the git working tree that holds ``folder``.

    Raises
    ------
    InputError
        when ``folder`` is not inside a git working tree.
    """
    done = git(folder, "rev-parse", "--show-toplevel")
    if done.returncode != 0 or not done.stdout.strip():
        raise InputError(f"--against: {folder} is not inside a git checkout")
    return Path(done.stdout.strip())


def resolve(root: Path, name: str) -> Revision:
    """The commit ``name`` stands for in the checkout at ``root``.

    Raises
    ------
    InputError
        when ``name`` is not a commit there (unknown, ambiguous, or outside a shallow history).
    """
    if not name or name.startswith("-"):
        raise InputError(f"--against {name!r}: not a revision")
    done = git(root, "rev-parse", "--verify", "--quiet", f"{name}^{{commit}}")
    if done.returncode != 0:
        raise InputError(f"--against {name!r}: not a commit of the repository at {root}")
    commit = done.stdout.strip()
    return Revision(name, commit, git(root, "log", "-1", "--format=%s", commit).stdout.strip())


def working_tree(root: Path) -> dict:
    """{commit: HEAD's hash or None, changes: whether files differ from it (untracked included)}."""
    head = git(root, "rev-parse", "--verify", "--quiet", "HEAD")
    status = git(root, "status", "--porcelain")
    if status.returncode != 0:
        raise EnvironmentFailure(f"git status in {root}: {_first_line(status)}")
    return {"commit": head.stdout.strip() or None, "changes": bool(status.stdout.strip())}


@contextmanager
def temporary_worktree(root: Path, commit: str):
    """Check ``commit`` out into a new temporary folder (a detached git worktree of ``root``),
    yield the folder, and remove the worktree and the folder when the block is left.

    Raises
    ------
    EnvironmentFailure
        when the worktree cannot be made (disk full, a damaged repository ...).
    """
    try:
        scratch = Path(tempfile.mkdtemp(prefix="trajbench-perf-"))
    except OSError as error:
        raise EnvironmentFailure(f"--against: cannot make a temporary folder: {error}") from error
    folder = scratch / commit[:12]
    try:
        done = git(root, "worktree", "add", "--detach", "--quiet", str(folder), commit)
        if done.returncode != 0:
            raise EnvironmentFailure(f"--against: cannot check {commit[:10]} out into a temporary worktree: "
                                     f"{_first_line(done)}")
        yield folder
    finally:
        # a second Ctrl-C (or SIGTERM) is held until the worktree is gone
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
        try:
            removed = git(root, "worktree", "remove", "--force", "--force", str(folder)).returncode == 0
            shutil.rmtree(scratch, ignore_errors=True)
            if not removed:  # half made, or its folder already gone: forget it
                git(root, "worktree", "prune")
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
