"""``trajbench check BASELINE CURRENT``: the regression gate.

Two results (folders or ``results.jsonl`` files) regress when:

- a run (task, method, seed) of the baseline is missing from the current results;
- a run that was feasible is not;
- a deterministic method's duration rose by more than :data:`DETERMINISTIC_TOLERANCE`
  (relative; runs feasible in both);
- a stochastic method's median duration over seeds, per task, rose by more than
  :data:`STOCHASTIC_TOLERANCE` (over the seeds feasible in both).

Planning time is not compared between results (they carry no calibration; a note says so): it
is gated via perf JSON files. Two perf JSON files (``trajbench perf --json``) regress when a
method is missing, fails where it did not, or its median planning time (the wall time of
``plan``, measured by the harness) normalised by the calibration rose by more than
``time_factor``. A results folder holding a ``perf.json`` stands for it when the other side is
a perf file. New runs and new methods are fine. The medians, the in-run calibration and the
wide factor keep the gate from flaking on a shared machine.
"""

from __future__ import annotations

import json
import math
import statistics
from dataclasses import dataclass, field
from pathlib import Path

from bench.report import markdown as md
from bench.errors import InputError
from bench.perf.planning_time import PERF_KIND
from bench.sweep.results_file import read_rows, run_key

#: relative rise of a deterministic method's duration that counts as a regression
DETERMINISTIC_TOLERANCE = 1e-6
#: relative rise of a stochastic method's median duration that counts as a regression
STOCHASTIC_TOLERANCE = 0.005
#: name of a perf file inside a results folder
PERF_FILE = "perf.json"


@dataclass(frozen=True)
class Regression:
    """One regression.

    Attributes
    ----------
    kind : "missing", "feasibility", "duration", "median duration", "planning time" or "failures"
    subject : what regressed, e.g. "table4 / bspline-ga / seed 3"
    baseline, current : the two values, as text
    change : the change, as text
    """

    kind: str
    subject: str
    baseline: str
    current: str
    change: str


@dataclass
class CheckResult:
    """The outcome of :func:`compare`.

    Attributes
    ----------
    regressions : list of Regression (empty: the gate passes)
    compared : what was compared, in words
    notes : remarks (e.g. what could not be compared)
    """

    regressions: list = field(default_factory=list)
    compared: str = ""
    notes: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.regressions

    def format(self) -> str:
        """A table of the regressions (or a one-line pass), with the notes."""
        lines = [f"compared {self.compared}"]
        if self.regressions:
            lines += [f"{len(self.regressions)} regression(s):", "",
                      md.table(["kind", "subject", "baseline", "current", "change"],
                               [[r.kind, r.subject, r.baseline, r.current, r.change] for r in self.regressions],
                               "lllll")]
        else:
            lines.append("no regression")
        lines += [f"note: {note}" for note in self.notes]
        return "\n".join(lines)


def compare(baseline: Path, current: Path, time_factor: float = 2.0) -> CheckResult:
    """Compare ``current`` with ``baseline``.

    Parameters
    ----------
    baseline, current : results folders, ``results.jsonl`` files, or perf JSON files (both
        results, or both perf; a folder with a ``perf.json`` may stand for a perf file)
    time_factor : a normalised planning time may grow by this factor (>= 1) before it regresses

    Raises
    ------
    InputError
        for inputs that are not results or perf files, or one of each.
    """
    if isinstance(time_factor, bool) or not isinstance(time_factor, (int, float)) or not time_factor >= 1:
        raise InputError(f"--time-factor: expected a number >= 1, got {time_factor!r}")
    baseline, current = Path(baseline), Path(current)
    base_perf, current_perf = _read_perf(baseline), _read_perf(current)
    if (base_perf is None) != (current_perf is None):
        base_perf = base_perf or _read_perf(baseline / PERF_FILE)
        current_perf = current_perf or _read_perf(current / PERF_FILE)
        if base_perf is None or current_perf is None:
            raise InputError(f"cannot compare {baseline} with {current}: one is a perf file, the other is not")
    if base_perf is not None:
        return compare_perf(base_perf, current_perf, time_factor)
    return compare_results(read_rows(baseline), read_rows(current))


def _read_perf(path: Path) -> dict | None:
    """The perf JSON at ``path``; None when ``path`` is not a perf file (a folder, JSON lines).

    Raises
    ------
    InputError
        for a file that claims to be a perf file but lacks its fields.
    """
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    if not isinstance(data, dict) or data.get("kind") != PERF_KIND:
        return None
    _check_perf(data, path)
    return data


def _check_perf(data: dict, path: Path) -> None:
    """Every field of a perf file the gate reads, checked before any comparison.

    Raises
    ------
    InputError
        naming the first field that is missing or of the wrong type (NaN and infinities
        included): ``calibration_s`` a positive number; ``methods`` an object whose entries have
        ``failed`` (an integer >= 0) and ``planning_time_s`` (null, or median / min / max in s,
        numbers >= 0).
    """
    def fail(field: str, expected: str, value) -> None:
        got = "nothing (missing)" if value is _MISSING else json.dumps(value)[:60]
        raise InputError(f"{path}: {field}: expected {expected}, got {got}")

    if not _number(data.get("calibration_s")) or data["calibration_s"] <= 0:
        fail("calibration_s", "a positive number of seconds", data.get("calibration_s", _MISSING))
    methods = data.get("methods", _MISSING)
    if not isinstance(methods, dict):
        fail("methods", "an object of methods", methods)
    for name, entry in methods.items():
        where = f"methods.{name}"
        if not isinstance(entry, dict):
            fail(where, "an object", entry)
        failed = entry.get("failed", _MISSING)
        if not isinstance(failed, int) or isinstance(failed, bool) or failed < 0:
            fail(f"{where}.failed", "an integer >= 0", failed)
        times = entry.get("planning_time_s", _MISSING)
        if times is None:
            continue
        if not isinstance(times, dict):
            fail(f"{where}.planning_time_s", "null or an object with median, min and max (s)", times)
        for key in ("median", "min", "max"):
            if not _number(times.get(key)) or times[key] < 0:
                fail(f"{where}.planning_time_s.{key}", "a number of seconds >= 0", times.get(key, _MISSING))


_MISSING = object()


def _number(value) -> bool:
    """Whether ``value`` is a finite int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def compare_results(baseline: list[dict], current: list[dict]) -> CheckResult:
    """Compare two lists of result rows (see the module docstring for the rules).

    Parameters
    ----------
    baseline, current : rows as read by :func:`bench.sweep.results_file.read_rows`
    """
    now = {run_key(row): row for row in current}
    result = CheckResult(compared=f"{len(baseline)} baseline runs with {len(current)} current runs")
    pairs = []
    for row in baseline:
        other = now.get(run_key(row))
        if other is None:
            result.regressions.append(Regression("missing", _subject(row), _state(row), "absent", "run missing"))
            continue
        pairs.append((row, other))
        if row["feasible"] and not other["feasible"]:
            reason = (other.get("reasons") or [other.get("message") or ""])[0]
            result.regressions.append(Regression("feasibility", _subject(row), _state(row), _state(other),
                                                 f"no longer feasible: {reason}" if reason else "no longer feasible"))
        elif not row["stochastic"] and _both_feasible(row, other):
            rise = other["duration_s"] / row["duration_s"] - 1
            if rise > DETERMINISTIC_TOLERANCE:
                result.regressions.append(Regression("duration", _subject(row), md.seconds(row["duration_s"], 6),
                                                     md.seconds(other["duration_s"], 6), md.percent(rise, 4)))
    result.regressions += _median_regressions(pairs)
    result.notes.append("planning time not compared: it is gated via perf JSON files "
                        "(trajbench perf --json, then trajbench check on two of them)")
    return result


def _median_regressions(pairs: list[tuple[dict, dict]]) -> list[Regression]:
    groups: dict[tuple, list[tuple[dict, dict]]] = {}
    for row, other in pairs:
        if row["stochastic"] and _both_feasible(row, other):
            groups.setdefault((row["task"], row["method"]), []).append((row, other))
    regressions = []
    for (task, method), group in groups.items():
        before = statistics.median(row["duration_s"] for row, _ in group)
        after = statistics.median(other["duration_s"] for _, other in group)
        rise = after / before - 1
        if rise > STOCHASTIC_TOLERANCE:
            regressions.append(Regression("median duration", f"{task} / {method} ({len(group)} seeds)",
                                          md.seconds(before), md.seconds(after), md.percent(rise)))
    return regressions


def _time_regression(method: str, before_s: float, before_calibration: float, after_s: float,
                     after_calibration: float, time_factor: float) -> Regression | None:
    """A "planning time" regression when after/after_calibration > factor x before/before_calibration."""
    before, after = before_s / before_calibration, after_s / after_calibration
    if before > 0 and after / before > time_factor:
        return Regression("planning time", method, f"{md.elapsed(before_s)} ({before:.4g} x cal.)",
                          f"{md.elapsed(after_s)} ({after:.4g} x cal.)", f"x {after / before:.2f} (limit x {time_factor:g})")
    return None


def compare_perf(baseline: dict, current: dict, time_factor: float = 2.0) -> CheckResult:
    """Compare two perf results (see :func:`bench.perf.planning_time.run_perf`)."""
    result = CheckResult(compared=f"perf of {len(baseline['methods'])} baseline methods with "
                                  f"{len(current['methods'])} current methods (calibration "
                                  f"{md.elapsed(baseline['calibration_s'])} -> {md.elapsed(current['calibration_s'])})")
    for method, entry in baseline["methods"].items():
        other = current["methods"].get(method)
        if other is None:
            result.regressions.append(Regression("missing", method, "measured", "absent", "method missing"))
            continue
        if other["failed"] > entry["failed"]:
            result.regressions.append(Regression("failures", method, f"{entry['failed']} failed",
                                                 f"{other['failed']} failed", "more failed runs"))
        if entry["planning_time_s"] and other["planning_time_s"]:
            regression = _time_regression(method, entry["planning_time_s"]["median"], baseline["calibration_s"],
                                          other["planning_time_s"]["median"], current["calibration_s"], time_factor)
            if regression:
                result.regressions.append(regression)
    return result


def _both_feasible(row: dict, other: dict) -> bool:
    return (row["feasible"] and other["feasible"] and row["duration_s"] is not None
            and other["duration_s"] is not None and row["duration_s"] > 0)


def _subject(row: dict) -> str:
    return f"{row['task']} / {row['method']} / seed {row['seed']}"


def _state(row: dict) -> str:
    if row["feasible"]:
        return f"feasible, {md.seconds(row['duration_s'])} s"
    return row["status"]
