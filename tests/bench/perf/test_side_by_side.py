"""``trajbench perf --against REV`` on real commits of a throw-away repository (a copy of this
source tree): a 50 ms sleep in one method's ``plan`` is caught and named, a comment-only commit
passes, new and removed methods are reported, bad revisions and options exit 2, a missing git
or a worktree that cannot be made exit 3, and the temporary worktree goes away also after
SIGINT / SIGTERM. No timed assertions beyond the gate's own verdict on a 50 ms sleep (a method
that plans in ~20 µs), with enough rounds that load on the machine cannot fake or hide it."""

from __future__ import annotations

import ast
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bench.cli import main
from bench.perf import side_by_side

ROOT = Path(__file__).resolve().parents[3]
#: what the copy needs to run ``python -m bench``
SOURCES = ("bench", "methods", "robots", "pyproject.toml", ".gitignore")
#: git without the user's configuration, with an author
GIT_ENV = {**{k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, "GIT_CONFIG_GLOBAL": os.devnull,
           "GIT_CONFIG_NOSYSTEM": "1", "GIT_AUTHOR_NAME": "test", "GIT_AUTHOR_EMAIL": "test@example.org",
           "GIT_COMMITTER_NAME": "test", "GIT_COMMITTER_EMAIL": "test@example.org"}
RUCKIG = "methods/ruckig_planner.py"
FAST_METHODS = ("--methods", "ruckig,poly5")


def git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True,
                          env=GIT_ENV).stdout


def commit(repo: Path, message: str, edits: dict) -> None:
    """Commit ``edits`` {path: function(old text) -> new text}."""
    for path, edit in edits.items():
        file = repo / path
        file.write_text(edit(file.read_text()))
    git(repo, "commit", "--quiet", "--all", "--message", message)


def without(text: str, part: str) -> str:
    assert part in text
    return text.replace(part, "")


def with_sleep(source: str) -> str:
    """RuckigPlanner.plan with a 50 ms sleep as its first statement."""
    tree = ast.parse(source)
    planner = next(node for node in tree.body if isinstance(node, ast.ClassDef) and node.name == "RuckigPlanner")
    first = next(node for node in planner.body if isinstance(node, ast.FunctionDef) and node.name == "plan").body[0]
    lines = source.splitlines(keepends=True)
    lines.insert(first.lineno - 1, " " * first.col_offset + "import time; time.sleep(0.05)\n")
    return "".join(lines)


@pytest.fixture(scope="module")
def template(tmp_path_factory) -> Path:
    """A repository with one commit: this source tree as it is (uncommitted changes included)."""
    repo = tmp_path_factory.mktemp("template")
    listed = subprocess.run(["git", "-C", str(ROOT), "ls-files", "--cached", "--others", "--exclude-standard",
                             "--", *SOURCES], check=True, capture_output=True, text=True).stdout.splitlines()
    for name in listed:
        if (ROOT / name).is_file():
            (repo / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, repo / name)
    git(repo, "init", "--quiet")
    git(repo, "add", "--all")
    git(repo, "commit", "--quiet", "--message", "base")
    return repo


@pytest.fixture
def repo(template, tmp_path) -> Path:
    """A clone of the template, for one test to commit to."""
    clone = tmp_path / "repo"
    git(template, "clone", "--quiet", str(template), str(clone))
    return clone


def perf_against(repo: Path, *args, tmp: Path, **popen) -> subprocess.CompletedProcess | subprocess.Popen:
    """``python -m bench perf --against ARGS`` inside ``repo`` (its own code), with temporary
    folders under ``tmp``; a Popen when ``popen`` asks for one."""
    tmp.mkdir(exist_ok=True)
    command = [sys.executable, "-m", "bench", "perf", "--against", *map(str, args)]
    env = {**GIT_ENV, "TMPDIR": str(tmp)}
    if popen:
        return subprocess.Popen(command, cwd=repo, env=env, text=True, **popen)
    return subprocess.run(command, cwd=repo, env=env, capture_output=True, text=True, timeout=600)


def exit_code(argv: list[str]) -> int:
    """``trajbench ARGV`` in this process (argparse's errors exit)."""
    try:
        return main(argv)
    except SystemExit as stop:
        return stop.code


def worktrees(repo: Path) -> int:
    return git(repo, "worktree", "list", "--porcelain").count("worktree ")


def test_a_50_ms_sleep_is_caught_and_named_a_comment_passes(repo, tmp_path):
    commit(repo, "a comment", {RUCKIG: lambda text: text + "# only a comment\n"})
    same = perf_against(repo, "HEAD~1", *FAST_METHODS, "--rounds", 5, "--repeats", 2, "--json",
                        tmp_path / "same.json", tmp=tmp_path / "tmp")
    assert same.returncode == 0, same.stdout + same.stderr
    result = json.loads((tmp_path / "same.json").read_text())
    assert result["regressions"] == [] and "no regression" in same.stdout
    assert [(row["task"], row["method"]) for row in result["results"]] == [
        (task, method) for task in ("paper/table4", "dynamics/table4") for method in ("ruckig", "poly5")]
    assert all(row["verdict"] != "regression" and row["low"] <= row["ratio"] <= row["high"]
               for row in result["results"])

    commit(repo, "a 50 ms sleep in ruckig's plan", {RUCKIG: with_sleep})
    slow = perf_against(repo, "HEAD~1", *FAST_METHODS, "--rounds", 5, "--repeats", 2, "--json",
                        tmp_path / "slow.json", tmp=tmp_path / "tmp")
    assert slow.returncode == 1, slow.stdout + slow.stderr
    assert "2 regression(s)" in slow.stdout and "ruckig on paper/table4" in slow.stdout
    result = json.loads((tmp_path / "slow.json").read_text())
    assert result["regressions"] == ["ruckig on paper/table4", "ruckig on dynamics/table4"]
    ruckig = next(row for row in result["results"] if row["method"] == "ruckig")
    assert ruckig["verdict"] == "regression" and ruckig["low"] > 1.3 and ruckig["new"]["median_s"] >= 0.05
    assert result["old"]["commit"] == git(repo, "rev-parse", "HEAD~1").strip()
    assert result["new"]["head"] == git(repo, "rev-parse", "HEAD").strip()
    assert not result["new"]["uncommitted_changes"]
    assert {"cpu", "python", "load_average_before"} <= set(result["machine"])
    assert worktrees(repo) == 1 and not any((tmp_path / "tmp").iterdir())


def test_new_removed_and_failing_methods_are_reported(repo, tmp_path):
    broken = ("def _broken(self, problem, seed=0):\n    raise RuntimeError('broken on purpose')\n\n\n"
              "QuinticPlanner.plan = _broken\n")
    commit(repo, "poly3 out, a twin of ruckig in, poly5 broken", {
        "methods/__init__.py": lambda text: without(text, "    CubicPlanner.name: CubicPlanner,\n")
        + 'REGISTRY["ruckig-twin"] = RuckigPlanner\n' + broken,
        "bench/suites/paper.toml": lambda text: without(text, '[[methods]]\nname = "poly3"')})
    done = perf_against(repo, "HEAD~1", "--methods", "ruckig-twin,poly3,poly5", "--rounds", 2, "--repeats", 1,
                        "--json", tmp_path / "result.json", tmp=tmp_path / "tmp")
    assert done.returncode == 0, done.stdout + done.stderr
    rows = {line.split("|")[2].strip(): line for line in done.stdout.splitlines() if line.startswith("| paper/")}
    assert rows["ruckig-twin"].rstrip(" |").endswith("new") and rows["poly3"].rstrip(" |").endswith("removed")
    assert "| — |" in rows["ruckig-twin"] and "| — |" in rows["poly3"]  # no old time, no new time
    assert rows["poly5"].rstrip(" |").endswith("not timed")
    assert ("note: poly5 on paper/table4: 2 of 2 new plans did not return ok (RuntimeError: broken on purpose)"
            in done.stdout)
    poly5 = next(row for row in json.loads((tmp_path / "result.json").read_text())["results"]
                 if row["method"] == "poly5")
    assert poly5["new"]["median_s"] is None and poly5["old"]["failed"] == 0 and poly5["ratio"] is None


def test_an_interrupted_comparison_removes_its_worktree(repo, tmp_path):
    for number, signum in enumerate((signal.SIGINT, signal.SIGTERM)):
        scratch = tmp_path / f"tmp{number}"
        running = perf_against(repo, "HEAD", *FAST_METHODS, "--rounds", 200, tmp=scratch,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 120
        while worktrees(repo) < 2 and running.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)  # timing processes running
        running.send_signal(signum)
        _, stderr = running.communicate(timeout=120)
        assert running.returncode == 130, stderr
        assert stderr.strip().splitlines()[-1] == "trajbench perf: interrupted"
        assert worktrees(repo) == 1 and not any(scratch.iterdir())


@pytest.mark.parametrize("args, message", [
    (["--against", "no-such-revision"], "--against 'no-such-revision': not a commit"),
    (["--against=-v"], "--against '-v': not a revision"),
    (["--against", "HEAD~5"], "--against 'HEAD~5': not a commit"),
    (["--against", "HEAD", "--rounds", "1"], "--rounds: expected an integer >= 2"),
    (["--against", "HEAD", "--time-factor", "0.9"], "--time-factor: expected a number >= 1"),
    (["--rounds", "3"], "--rounds and --time-factor belong to --against"),
    (["--against", "HEAD", "--scaling", "quick"], "one at a time"),
])
def test_bad_revisions_and_options_exit_2_with_one_line(repo, monkeypatch, capsys, args, message):
    monkeypatch.chdir(repo)
    assert exit_code(["perf", *args]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


def test_outside_a_checkout_and_unknown_methods_exit_2(repo, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["perf", "--against", "HEAD"]) == 2
    assert "is not inside a git checkout" in capsys.readouterr().err
    done = perf_against(repo, "HEAD", "--methods", "ruckig,warp-drive", tmp=tmp_path / "tmp")
    assert done.returncode == 2 and "unknown method(s) warp-drive" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1  # no traceback
    assert worktrees(repo) == 1


def test_missing_git_and_an_unmakeable_worktree_exit_3(repo, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(repo)
    monkeypatch.setenv("PATH", str(tmp_path))  # no git there
    assert main(["perf", "--against", "HEAD"]) == 3
    assert "git is not installed" in capsys.readouterr().err
    monkeypatch.undo()
    (repo / ".git" / "worktrees").write_text("not a folder")  # git cannot register a worktree
    done = perf_against(repo, "HEAD", *FAST_METHODS, tmp=tmp_path / "tmp")
    assert done.returncode == 3, done.stderr
    assert "cannot check" in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert not any((tmp_path / "tmp").iterdir())


def test_a_revision_without_the_planners_cannot_be_timed_exit_2(repo, tmp_path):
    branch = git(repo, "rev-parse", "--abbrev-ref", "HEAD").strip()
    git(repo, "checkout", "--quiet", "--orphan", "empty")
    git(repo, "rm", "-r", "--quiet", "--cached", ".")
    (repo / "README").write_text("no planners here\n")
    git(repo, "add", "README")
    git(repo, "commit", "--quiet", "--message", "nothing to time")
    git(repo, "checkout", "--quiet", "--force", branch)
    git(repo, "clean", "-f", "-d", "--quiet")
    done = perf_against(repo, "empty", *FAST_METHODS, tmp=tmp_path / "tmp")
    assert done.returncode == 2, done.stderr
    assert "revision 'empty' (" in done.stderr and "cannot be timed: ImportError: its methods package is" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and worktrees(repo) == 1


def test_the_gate_leaves_out_the_pipelines_around_obstacles_unless_named():
    answers = {side: {"methods": ["ruckig", "ompl-nlp", "ompl-toppra"], "tasks": {"paper/table4": None}}
               for side in ("old", "new")}
    specs = [{"label": "paper/table4"}]
    assert [pair[1] for pair in side_by_side._plan(answers, specs, None)["pairs"]] == ["ruckig"]
    assert [pair[1] for pair in side_by_side._plan(answers, specs, ["ompl-nlp"])["pairs"]] == ["ompl-nlp"]
