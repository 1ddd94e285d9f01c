"""``trajbench perf --against REV``: the planning time of a revision and of the working tree,
measured side by side in one run.

REV is checked out into a temporary git worktree (:mod:`bench.perf.git_revision`). Each round
starts one fresh timing process per side (:mod:`bench.perf.timing_worker`, each importing its
own tree's ``robots`` and ``methods`` with the same installed packages) and, task by task and
method by method, alternates the sides (old-new, new-old, ...) over ``warmup`` untimed plans,
then ``repeats`` timed samples each (a sample repeats the plan for :data:`SAMPLE_S`, at least
once). Per round and side the median time per plan is kept; the ratio and its interval come
from the paired rounds (:mod:`bench.perf.ratio_interval`). A method is a regression when the
interval's lower end is above ``time_factor``. Methods (or tasks) that only one side has are
timed on that side and reported as new or removed. The pipelines around obstacles
(``tasks.TASK_OF``) are left out unless named: on the gate's obstacle-free tasks they would time
a straight line (plain ``perf`` times them on their scene). Why, and what it measured: ``docs/perf.md``.
"""

from __future__ import annotations

import json
import os
import select
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import ExitStack
from pathlib import Path

from bench.errors import EnvironmentFailure, InputError
from bench.perf.git_revision import checkout_of, resolve, temporary_worktree, working_tree
from bench.perf.planning_time import machine_info
from bench.perf.ratio_interval import RESAMPLES, SEED, paired_ratio
from bench.perf.tasks import GATE_TASKS, TASK_OF
from bench.report import markdown as md
from bench.sweep.runner import terminate_as_interrupt

#: what a comparison's JSON file says it is, and the version of its layout
AGAINST_KIND, AGAINST_FORMAT = "trajbench-perf-against", 1
#: defaults of the command line
ROUNDS, REPEATS, WARMUP, TIME_FACTOR = 8, 3, 1, 1.3
#: the confidence of the ratio's interval
CONFIDENCE = 0.95
#: a timed sample repeats a plan until it lasts this long, s (a fast method's sample is the mean
#: of many plans, as in asv)
SAMPLE_S = 0.01
#: seconds a timing process may take to start or to answer one request
REQUEST_TIMEOUT_S = 300.0
#: the timing process's script
WORKER = Path(__file__).with_name("timing_worker.py")
SIDES = ("old", "new")


class TimingProcess:
    """A running timing worker of one source tree (see :mod:`bench.perf.timing_worker`).

    Parameters
    ----------
    tree : what the tree is, for messages ("revision 'HEAD~1' (1a2b3c4d5e)", "the working tree")
    root : the source tree, first on the worker's ``PYTHONPATH``
    specs : the perf tasks' specs
    """

    def __init__(self, tree: str, root: Path, specs: list[dict]):
        self.tree = tree
        path = os.pathsep.join([str(root), *filter(None, [os.environ.get("PYTHONPATH")])])
        try:
            self.log = tempfile.TemporaryFile()
            self.process = subprocess.Popen([sys.executable, "-P", str(WORKER)], cwd=root, bufsize=0,
                                            env={**os.environ, "PYTHONPATH": path}, stdin=subprocess.PIPE,
                                            stdout=subprocess.PIPE, stderr=self.log, start_new_session=True)
        except OSError as error:
            raise EnvironmentFailure(f"--against: cannot start a timing process: {error}") from error
        self._send({"root": str(root), "tasks": specs})

    def ready(self) -> dict:
        """The worker's {methods, tasks} once it has imported its code.

        Raises
        ------
        InputError
            when the tree's code cannot be imported here (the answer names why).
        """
        answer = self._receive("starting")
        if "error" in answer:
            raise InputError(f"--against: {self.tree} cannot be timed: {answer['error']}")
        return answer

    def time(self, task: str, method: str, min_seconds: float = 0.0) -> dict:
        """One sample: ``method`` planning ``task`` in a loop for ``min_seconds`` (at least once):
        {seconds per plan, plans, failed, error}."""
        self._send({"task": task, "method": method, "min_seconds": min_seconds})
        return self._receive(f"timing {method} on {task}")

    def close(self) -> None:
        """Stop the worker (at once) and drop its log."""
        if self.process.poll() is None:
            self.process.kill()
        self.process.wait()
        for stream in (self.process.stdin, self.process.stdout):
            stream.close()
        self.log.close()

    def _send(self, message: dict) -> None:
        try:
            self.process.stdin.write((json.dumps(message) + "\n").encode())
        except BrokenPipeError:
            pass  # it died: _receive says how

    def _receive(self, doing: str) -> dict:
        ready, _, _ = select.select([self.process.stdout], [], [], REQUEST_TIMEOUT_S)
        line = self.process.stdout.readline() if ready else b""
        if line:
            return json.loads(line)
        if ready:
            self.process.wait()
            what = f"ended (exit code {self.process.returncode})"
        else:
            what = f"did not answer within {REQUEST_TIMEOUT_S:g} s"
        raise EnvironmentFailure(f"--against: the timing process of {self.tree} {what} while {doing}: "
                                 f"{self._last_log_line()}")

    def _last_log_line(self) -> str:
        self.log.seek(0)
        lines = self.log.read().decode(errors="replace").strip().splitlines()
        return lines[-1] if lines else "no message"


def run_against(revision: str, folder: Path | None = None, methods: list[str] | None = None,
                rounds: int = ROUNDS, repeats: int = REPEATS, warmup: int = WARMUP,
                time_factor: float = TIME_FACTOR, progress=None) -> dict:
    """Time REV and the working tree of ``folder``'s checkout side by side.

    Parameters
    ----------
    revision : a commit of the checkout (hash, branch, tag, ``HEAD~1`` ...)
    folder : a folder inside the checkout (default the current directory)
    methods : method names (default: every method of either side)
    rounds : fresh process pairs, >= 2
    repeats : timed samples per method, side and round, >= 1
    warmup : untimed plans before them, >= 0
    time_factor : the limit on the lower end of the ratio's interval, >= 1
    progress : callable(text) told about each finished round (default: nothing)

    Returns
    -------
    JSON-safe dict (see :func:`format_against` and the README): old, new, settings, machine,
    tasks, results (one per task and method) and regressions

    Raises
    ------
    InputError
        for a bad revision, option or method name, or code that cannot be imported;
    EnvironmentFailure
        when git is missing, the worktree cannot be made or a timing process dies.
    """
    for name, value, least in (("rounds", rounds, 2), ("repeats", repeats, 1), ("warmup", warmup, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < least:
            raise InputError(f"--{name}: expected an integer >= {least}, got {value!r}")
    if isinstance(time_factor, bool) or not isinstance(time_factor, (int, float)) or not time_factor >= 1:
        raise InputError(f"--time-factor: expected a number >= 1, got {time_factor!r}")
    root = checkout_of(Path.cwd() if folder is None else Path(folder))
    old = resolve(root, revision)
    new = working_tree(root)
    specs = [task.spec() for task in GATE_TASKS]
    load_before = os.getloadavg()
    started = time.perf_counter()
    with terminate_as_interrupt(), temporary_worktree(root, old.commit) as old_root:
        trees = {"old": (f"revision {old.name!r} ({old.commit[:10]})", old_root), "new": ("the working tree", root)}
        plan, times = None, {}
        for index in range(rounds):
            with ExitStack() as stack:
                workers = {}
                for side in SIDES:
                    workers[side] = TimingProcess(*trees[side], specs)
                    stack.callback(workers[side].close)
                answers = {side: worker.ready() for side, worker in workers.items()}
                plan = plan or _plan(answers, specs, methods)
                _time_round(workers, plan, index, repeats, warmup, times)
            if progress:
                progress(f"round {index + 1}/{rounds} done ({time.perf_counter() - started:.0f} s)")
    results = [_result(task, method, sides, times.get((task, method), {}), time_factor)
               for task, method, sides in plan["pairs"]]
    return {
        "kind": AGAINST_KIND,
        "format": AGAINST_FORMAT,
        "old": {"revision": old.name, "commit": old.commit, "subject": old.subject},
        "new": {"folder": str(root), "head": new["commit"], "uncommitted_changes": new["changes"]},
        "rounds": rounds, "repeats": repeats, "warmup": warmup, "sample_s": SAMPLE_S, "time_factor": time_factor,
        "confidence": CONFIDENCE, "bootstrap": {"resamples": RESAMPLES, "seed": SEED},
        "machine": {**machine_info(), "load_average_before": list(load_before),
                    "load_average_after": list(os.getloadavg())},
        "wall_s": time.perf_counter() - started,
        "tasks": plan["tasks"],
        "results": results,
        "regressions": [f"{r['method']} on {r['task']}" for r in results if r["verdict"] == "regression"],
    }


def _plan(answers: dict, specs: list[dict], chosen: list[str] | None) -> dict:
    """What to time: {tasks: [{label, old, new}] (None or why that side cannot state the task),
    pairs: [(task, method, the sides that have the method and can state the task)], without the
    methods a task skips (:attr:`bench.perf.tasks.PerfTask.skip`)}.

    Raises
    ------
    InputError
        for a chosen method that neither side has.
    """
    registries = {side: answers[side]["methods"] for side in SIDES}
    every = list(dict.fromkeys(registries["new"] + registries["old"]))
    if chosen is not None:
        unknown = [name for name in chosen if name not in every]
        if unknown:
            raise InputError(f"unknown method(s) {', '.join(unknown)}; registered (in either revision): "
                             f"{', '.join(every)}")
        every = list(dict.fromkeys(chosen))
    else:
        every = [method for method in every if method not in TASK_OF]
    tasks = [{"label": spec["label"], **{side: answers[side]["tasks"][spec["label"]] for side in SIDES}}
             for spec in specs]
    skip = {task.label: task.skip for task in GATE_TASKS}
    pairs = [(task["label"], method, tuple(side for side in SIDES
                                           if task[side] is None and method in registries[side]))
             for task in tasks for method in every if method not in skip.get(task["label"], ())]
    return {"tasks": tasks, "pairs": [pair for pair in pairs if pair[2]]}


def _time_round(workers: dict, plan: dict, index: int, repeats: int, warmup: int, times: dict) -> None:
    """Time every (task, method) of ``plan`` once more on its sides, the sides alternating
    old-new, new-old, ... (the other way round in odd rounds) from the first warm-up plan on;
    append to ``times`` {(task, method): {side: [[sample answer, one per repeat], one per round]}}."""
    for task, method, sides in plan["pairs"]:
        answers = {side: [] for side in sides}
        for k in range(warmup + repeats):
            for side in sides if (k + index) % 2 == 0 else sides[::-1]:
                answer = workers[side].time(task, method, SAMPLE_S if k >= warmup else 0.0)
                if k >= warmup:
                    answers[side].append(answer)
        for side in sides:
            times.setdefault((task, method), {}).setdefault(side, []).append(answers[side])


def _side_figures(rounds: list[list[dict]]) -> dict:
    """{median_s (over every timed sample), round_medians_s (None for a round without one),
    samples, plans, failed (plans not "ok"), error (the first)} of one side's answers, s per plan."""
    seconds = [answer["seconds"] for answers in rounds for answer in answers if answer["seconds"] is not None]
    per_round = [[a["seconds"] for a in answers if a["seconds"] is not None] for answers in rounds]
    errors = [answer["error"] for answers in rounds for answer in answers if answer["error"]]
    return {
        "median_s": statistics.median(seconds) if seconds else None,
        "round_medians_s": [statistics.median(values) if values else None for values in per_round],
        "samples_s": per_round,
        "samples": sum(len(answers) for answers in rounds),
        "plans": sum(answer["plans"] for answers in rounds for answer in answers),
        "failed": sum(answer["failed"] for answers in rounds for answer in answers),
        "error": errors[0] if errors else None,
    }


def _result(task: str, method: str, sides: tuple, times: dict, time_factor: float) -> dict:
    """One row: {task, method, old, new (figures or None), ratio, low, high, round_ratios,
    verdict: regression (the interval above ``time_factor``) | faster (below its inverse) | ok |
    new | removed | not timed (no round with a time on both sides)}."""
    figures = {side: _side_figures(times[side]) if side in times else None for side in SIDES}
    row = {"task": task, "method": method, **figures, "ratio": None, "low": None, "high": None,
           "round_ratios": None}
    if sides != SIDES:
        row["verdict"] = "new" if sides == ("new",) else "removed"
        return row
    pairs = [(old, new) for old, new in zip(figures["old"]["round_medians_s"], figures["new"]["round_medians_s"])
             if old and new]
    if not pairs:
        row["verdict"] = "not timed"
        return row
    interval = paired_ratio(*zip(*pairs), confidence=CONFIDENCE)
    row.update(ratio=interval.ratio, low=interval.low, high=interval.high, round_ratios=list(interval.round_ratios))
    row["verdict"] = ("regression" if interval.low > time_factor else
                      "faster" if interval.high < 1 / time_factor else "ok")
    return row


def format_against(result: dict) -> str:
    """The comparison as text: what was compared, how, a table, the verdict."""
    old, new, machine = result["old"], result["new"], result["machine"]
    head = new["head"][:10] if new["head"] else "no commit yet"
    changes = " + uncommitted changes" if new["uncommitted_changes"] else ""
    load = ", ".join(f"{a:.2f} -> {b:.2f}" for a, b in zip(machine["load_average_before"],
                                                            machine["load_average_after"]))
    subject = old["subject"] if len(old["subject"]) <= 60 else old["subject"][:59] + "…"
    lines = [f"trajbench perf --against {old['revision']}: old = {old['commit'][:10]} ({subject})",
             f"new = the working tree of {new['folder']} ({head}{changes})",
             f"{result['rounds']} rounds, each a fresh process per side; per method and side "
             f"{result['warmup']} warm-up plan(s), then {result['repeats']} timed samples alternating "
             f"old/new (a sample: the plan repeated for {result['sample_s'] * 1e3:g} ms, at least once)",
             f"machine: {machine['cpu']}, Python {machine['python']}; load average (1, 5, 15 min) "
             f"before -> after: {load}; {result['wall_s']:.0f} s",
             ""]
    rows = []
    for row in result["results"]:
        interval = f"{row['low']:.2f} – {row['high']:.2f}" if row["low"] is not None else ""
        rows.append([row["task"], row["method"],
                     *(md.elapsed(row[side]["median_s"]) if row[side] else "—" for side in SIDES),
                     f"{row['ratio']:.2f}" if row["ratio"] is not None else "",
                     interval, row["verdict"]])
    percent = f"{result['confidence']:.0%}".replace("%", " %")
    lines.append(md.table(["task", "method", "old (median)", "new (median)", "new/old", f"{percent} interval",
                           "verdict"], rows, "llrrrrl"))
    for task in result["tasks"]:
        for side in SIDES:
            if task[side]:
                lines.append(f"note: the {side} side cannot state {task['label']}: {task[side]}")
    for row in result["results"]:
        for side in SIDES:
            figures = row[side]
            if figures and figures["failed"]:
                error = f" ({figures['error']})" if figures["error"] else ""
                lines.append(f"note: {row['method']} on {row['task']}: {figures['failed']} of {figures['plans']} "
                             f"{side} plans did not return ok{error}")
    lines.append("")
    limit = f"the lower end of the interval of new/old above {result['time_factor']:g}"
    if result["regressions"]:
        lines.append(f"{len(result['regressions'])} regression(s) ({limit}): {', '.join(result['regressions'])}")
    else:
        lines.append(f"no regression (none with {limit})")
    return "\n".join(lines)
