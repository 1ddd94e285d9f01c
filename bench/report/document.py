"""The markdown report of a results folder: ``DIR/report.md`` and ``DIR/figures/*.png``.

Every duration, ratio and verdict in the report is the judge's, read from ``results.jsonl``;
planning times are the runner's measurements and the GA's convergence history is the method's
own bookkeeping (the report says so where it shows them). The same results give the same
``report.md``: nothing in it depends on the clock (only metadata's date is shown).
"""

from __future__ import annotations

import math
import re
import statistics
from pathlib import Path

import numpy as np

import robots
from bench.report import figures, result_figures, segment_cost, styles
from bench.report import torque as torque_report
from bench.report import markdown as md
from bench.report.aggregate import median_duration_run, method_aggregate, spread
from bench.report.confidence import median_interval, sign_test, wilson_interval
from bench.report.obstacles import obstacles_section
from bench.report.pairing import (OPTIMISERS, best_known, excess_over_best_known, family, nlp_labels,
                                  nlp_partner, option, per_seed_excess)
from bench.report.path_matters import path_section
from bench.report.per_robot import robots_section
from bench.sweep.files import write_atomic
from bench.sweep.folder import FIGURES_DIR, REPORT_FILE
from bench.sweep.results_file import STATUSES, ResultSet
from bench.sweep.trajectory_file import read_npz


#: the task of the paper's experiments (sec. 6.2)
PAPER_TASK = "table4"

#: motion times the paper reports, s, by method name: Table 4, and Table 3's last path-point
#: time for its published solution (the literal reading of the paper's method is the method
#: the paper ran, so it carries Table 4's 3.7341 s too)
PAPER_TIMES = {
    "bspline-ga": 3.7341,
    "bspline-ga-paper": 3.7341,
    "bspline-uniform": 3.9238,
    "bspline-random": 5.3460,
    "poly3": 3.9485,
    "poly5": 3.7954,
    "paper-table3": 3.73,
}

#: what kind of result each method gives, one or two sentences, by method name
METHOD_DESCRIPTIONS = {
    "bspline-ga": (
        "The paper's genetic algorithm over the 7-segment parametric cubic uniform B-spline, with the "
        "control points clamped so the motion starts and ends at rest; stochastic, one run per seed."),
    "bspline-ga-paper": (
        "The paper's method as literally written (path points interpolated with its eq. 9): that "
        "interpolation cannot give zero velocity and zero acceleration at both ends, so the judge "
        "is expected to find a jump from rest."),
    "bspline-uniform": (
        "Table 4, experiment 2: path points at uniformly spaced ratios along the joint line; the GA "
        "searches only the segment times."),
    "bspline-random": (
        "Table 4, experiment 3: path points at random ratios drawn from the seed; the GA searches "
        "only the segment times."),
    "poly3": (
        "Table 4, experiment 4: one cubic polynomial per joint from rest to rest, slowed until the "
        "limits hold; its acceleration jumps at t = 0 and T, an unbounded jerk, so no duration makes "
        "it jerk-feasible."),
    "poly5": (
        "Table 4, experiment 5: one quintic polynomial per joint from rest to rest (zero velocity "
        "and acceleration at both ends), the shortest duration that meets all three limits."),
    "paper-table3": (
        "The paper's own published solution (Table 3: path points and times, given to 2 decimals) "
        "rebuilt with the eq. 9 interpolation and rescored by the judge."),
    "bspline-nlp": (
        "CasADi (SQP with qpOASES, or IPOPT) over the same B-spline parameters as bspline-ga: a local "
        "optimum of the GA's own parametrization from its start (with starts > 1 the best of the uniform start "
        "and random ones drawn from the seed); with more segments it approaches the certified bound. Around "
        "obstacles its control points are free joint offsets and a collision block keeps its path clear at "
        "sample points (init \"ompl\": from ompl-nlp's solution of the same seed)."),
    "bspline-cmaes": (
        "CMA-ES (the cmaes package, restarts with a doubled population) over exactly bspline-ga's genes, box "
        "and fitness, with its 10,000 evaluations: the same family and budget searched by another optimiser."),
    "bspline-de": (
        "Differential evolution (SciPy, DE/rand/1/bin, vectorised) over exactly bspline-ga's genes, box and "
        "fitness, with its 10,000 evaluations."),
    "toppra": (
        "TOPP-RA: the velocity/acceleration-only time optimum on a fixed path (the straight joint "
        "line by default). It ignores the jerk limit, so the judge rejects it; it is a bound of a "
        "different kind, not a contender."),
    "ruckig": (
        "Ruckig: the exact jerk-limited time-optimal profile of every joint, synchronised so that all "
        "joints finish together (synchronization \"time\", the default, leaves the straight joint line; "
        "\"phase\" keeps to it); its duration is normally the slowest joint's optimum, i.e. the "
        "certified bound."),
    "drake-kto": (
        "Drake's KinematicTrajectoryOptimization: a B-spline path and its duration optimised "
        "together under velocity, acceleration and jerk bounds; it searches the path freely, not "
        "only the straight line (around obstacles with Drake's minimum-distance constraint, from the "
        "straight line or, init \"ompl\", from ompl-nlp's solution)."),
    "ompl-nlp": (
        "The MoveIt-style pipeline, path first and time second: OMPL's RRT-Connect and shortcutting, a "
        "collision-free B-spline through that path, and the jerk-limited time-optimal law along it (the NLP "
        "over the time control points only)."),
    "ompl-toppra": (
        "The same OMPL path and B-spline timed by TOPP-RA (velocity and acceleration only): the judge rejects "
        "it for jerk; it is the velocity/acceleration reference of the decoupled pipeline."),
}

#: how each method treats torque limits, added to its description where a task has them
TORQUE_NOTES = {
    "bspline-ga": "Under torque limits every individual's time law is scaled onto them too (gravity does not "
                  "scale with time: closed form per sample, tau(c) = g + (tau - g) / c^2).",
    "bspline-uniform": "Under torque limits its time scaling includes them, as bspline-ga's.",
    "bspline-random": "Under torque limits its time scaling includes them, as bspline-ga's.",
    "bspline-cmaes": "Under torque limits its time scaling includes them: it is bspline-ga's fitness.",
    "bspline-de": "Under torque limits its time scaling includes them: it is bspline-ga's fitness.",
    "bspline-ga-paper": "It ignores torque limits (no time scaling): its penalty has no torque term.",
    "bspline-nlp": "Under torque limits the torques (CasADi RNEA, payload included) are constrained at its "
                   "collocation points; with per_joint = true it searches the path too.",
    "toppra": "Under torque limits it times its path with them too (toppra's JointTorqueConstraint on the same "
              "inverse dynamics): the velocity/acceleration/torque optimum on the straight line.",
    "ruckig": "It knows no torques; with torque = \"scale\" its optimum is slowed uniformly by the smallest "
              "factor that fits the torque limits (what a practitioner does today).",
    "drake-kto": "Under torque limits Drake's AddEffortBoundsAtNormalizedTimes bounds the torques (payload in "
                 "Drake's plant) at effort_samples (default 50) uniform normalised times; between them the judge "
                 "may find more.",
    "poly3": "It ignores torque limits; the judge reports any violation.",
    "poly5": "It ignores torque limits; the judge reports any violation.",
    "paper-table3": "It ignores torque limits; the judge reports any violation.",
}

#: how to read the GA's excess over the NLP started from that GA's own solution
_OWN_POLISH = ("The NLP started from that seed's GA solution. Near 0: the GA's answer was already the optimum of "
               "its basin; above 0: how far short of it the GA stopped.")

#: a run this close (relative) to its partner or to its family's best known counts as having found it
GA_CLOSE = 0.005

#: most samples per curve in a figure (the npz holds one per ms)
PLOT_SAMPLES = 600

#: most groups listed under Failures
FAILURE_GROUPS = 30

_HOW_TO_READ = """\
How to read this:
- **gap** = duration / certified bound − 1; the bound (the slowest joint's own jerk-limited optimum, computed by Ruckig) is a duration no motion can beat, so a gap is ≥ 0 for every feasible run.
- **feasible** = passed the independent judge (velocity, acceleration, jerk, rest at both ends, consistent derivatives, joint range); status `ok` means feasible.
- **95 % CI** = the 95 % bootstrap interval of a median: 2000 resamples that draw the tasks and, independently, the seeds with replacement (a seed draws the same random numbers on every task, so the runs of one seed are no more independent than those of one task); fixed seed, so the same results give the same interval; none when there are fewer than 6 tasks and fewer than 6 seeds. A rate such as `20/20 (83.9–100.0 %)` carries its 95 % Wilson interval over runs. Why these: `docs/report.md` of trajbench.
- Every duration, ratio and verdict is the judge's, computed from the trajectory; planning times are the wall time of `plan`, measured by the harness (not the method's own claim). Figures show angles in degrees; everything else is SI (rad, s)."""


def render(out_dir: Path) -> Path:
    """Write ``out_dir/report.md`` and ``out_dir/figures/*.png`` from the stored results.

    Parameters
    ----------
    out_dir : a results folder (``results.jsonl``; ``metadata.json`` and ``trajectories/``
        where present)

    Returns
    -------
    the path of report.md

    Raises
    ------
    InputError
        if the folder holds no readable results.
    """
    results = ResultSet(Path(out_dir))
    report = _Report(results)
    sections = [
        report.header(),
        report.paper_reproduction(),
        report.optimality(),
        path_section(results),
        report.obstacles(),
        report.segments(),
        report.planning_time(),
        report.aggregates(),
        report.robots(),
        report.failures(),
    ]
    path = results.folder / REPORT_FILE
    write_atomic(path, "\n\n".join(s for s in sections if s) + "\n")
    return path


class _Report:
    """The sections of one report; figures are written as the sections that show them are built."""

    def __init__(self, results: ResultSet):
        self.results = results
        self.styles = {label: styles.style(label, results.method_name(label)) for label in results.methods}
        self.paper_labels = [label for label in results.methods if results.method_name(label) in PAPER_TIMES]
        self.aggregated = [method_aggregate(label, results.runs(method=label)) for label in results.methods]
        self.figures_dir = results.folder / FIGURES_DIR
        self._robots: dict[str, robots.Robot | None] = {}
        self.torque_tasks = set(results.torque_tasks)
        #: the ratios the tables show: the kinematic ones, and torque where some task has torque limits
        self.ratio_names = ("velocity", "acceleration", "jerk") + (("torque",) if self.torque_tasks else ())

    # ---------------------------------------------------------------------------------- header
    def header(self) -> str:
        results, metadata = self.results, self.results.metadata
        lines = [f"# trajbench report: {results.suite}", ""]
        if metadata is None:
            lines.append("`metadata.json` not found: robot, date, versions and machine are unknown; "
                         "this report is built from `results.jsonl` alone.")
        else:
            packages = ", ".join(f"{name} {version}" for name, version in sorted((metadata.get("packages") or {}).items()))
            facts = [
                ("suite", results.suite),
                ("robot", ", ".join(results.robots) or metadata.get("robot")),
                ("date", metadata.get("date")),
                ("commit", f"`{metadata['git_commit']}`" if metadata.get("git_commit") else "unknown"),
                ("trajbench", metadata.get("trajbench_version")),
                ("packages", packages),
                ("CPU", metadata.get("cpu")),
                ("Python", metadata.get("python")),
                ("command", f"`{metadata['command']}`" if metadata.get("command") else None),
            ]
            lines.append(md.table(["", ""], [[name, str(value)] for name, value in facts if value], "ll"))
        lines += ["", f"{len(results.rows)} runs: {len(results.tasks)} task(s) x {len(results.methods)} "
                      f"method configuration(s) x seeds.", ""]
        if self.torque_tasks:
            header, bounds = torque_report.bound_rows(results)
        else:
            header, bounds = ["task", "certified lower bound (s)"], [[task, md.seconds(results.lower_bound(task))]
                                                                     for task in results.tasks]
        bound_table = md.table(header, bounds, "lr" + "lrl"[:len(header) - 2])
        if len(bounds) > 10:
            what = "Lower bound and best known" if self.torque_tasks else "Lower bound"
            bound_table = f"<details><summary>{what} per task ({len(bounds)} tasks)</summary>\n\n{bound_table}\n\n</details>"
        lines += [bound_table, "", _HOW_TO_READ]
        if self.torque_tasks:
            lines += ["", torque_report.BOUND_NOTE]
        return "\n".join(lines)

    # ------------------------------------------------------------------------ paper reproduction
    def paper_reproduction(self) -> str | None:
        results = self.results
        if PAPER_TASK not in results.tasks:
            return None
        setting = self._paper_setting(PAPER_TASK)
        paper = self.paper_labels if setting else []
        peers = [label for label in results.methods if label not in paper]
        bound = results.lower_bound(PAPER_TASK)
        lines = [
            f"## Paper reproduction (task `{PAPER_TASK}`)" if setting else
            f"## The paper's task (`{PAPER_TASK}`) under this suite's limits",
            "",
            ("The paper's Table 4 beside the judge's figures on the same task. " if paper else
             "The judge's figures on the paper's task (no method of the paper's Table 4 was run). " if setting else
             "The paper's start and goal with this suite's limits, not the paper's, so the paper's Table 4 does not "
             "apply. ")
            + "*ours*: the judged duration, "
            "median and [min, max] over seeds, of the feasible runs (of all runs, marked \\*, when none is "
            f"feasible), with the 95 % CI of that median; the ratios are "
            "max |x| / limit over the whole motion and the worst of those runs (≤ 1 holds the limit); the gap "
            "is the median duration's.",
            "",
        ]
        if paper:
            header = ["method", "paper (s)", "ours (s)", "95 % CI (s)", "feasible", *self.ratio_names, "gap",
                      *self._gap_to_best_header]
            rows = [[self._display(label), md.seconds(PAPER_TIMES[results.method_name(label)])]
                    + self._judged_cells(label, bound) for label in paper]
            lines += [md.table(header, rows), ""]
            lines += self._why_not_feasible(paper) + self._descriptions(paper)
        if peers:
            if paper:
                lines += ["### Peers", "",
                          "The methods a robotics engineer would pick instead, on the same task and judge.", ""]
            header = ["method", "ours (s)", "95 % CI (s)", "feasible", *self.ratio_names, "gap",
                      *self._gap_to_best_header]
            lines += [md.table(header, [[self._display(label)] + self._judged_cells(label, bound) for label in peers]), ""]
            lines += self._why_not_feasible(peers) + self._descriptions(peers)
        lines += self._joint_figures(PAPER_TASK)
        return "\n".join(lines).rstrip()

    def _display(self, label: str) -> str:
        """The label, with the method name and options when they are not the defaults."""
        name, options = self.results.method_name(label), self.results.options(label)
        if name == "paper-table3":
            return f"{label} (paper, Table 3, as published)"
        extras = ([name] if name != label else []) + [f"{k}={v}" for k, v in sorted(options.items())]
        return f"{label} ({', '.join(extras)})" if extras else label

    def _judged_cells(self, label: str, bound: float | None) -> list[str]:
        runs = self.results.runs(PAPER_TASK, label)
        feasible = [row for row in runs if row["feasible"]]
        chosen = feasible or [row for row in runs if row["duration_s"] is not None]
        mark = "" if feasible or not chosen else " \\*"
        durations = [row["duration_s"] for row in chosen]
        if not durations:
            timing = "—"
        elif len(durations) == 1:
            timing = md.seconds(durations[0]) + mark
        else:
            timing = f"{md.seconds(statistics.median(durations))} [{md.seconds(min(durations))}, {md.seconds(max(durations))}]{mark}"
        ratios = [_worst(chosen, name) for name in self.ratio_names]
        # no gap from infeasible durations: a starred duration is shown, its gap is not
        gap = statistics.median(durations) / bound - 1 if feasible and bound else None
        best = self.results.best_known(PAPER_TASK)
        to_best = [md.percent(statistics.median(durations) / best - 1 if feasible and best else None)]
        return [timing, _interval(median_interval(durations, seeds=[row["seed"] for row in chosen]), md.seconds),
                _rate(len(feasible), len(runs)),
                *(md.ratio(r) for r in ratios), md.percent(gap), *(to_best if self.torque_tasks else [])]

    @property
    def _gap_to_best_header(self) -> list[str]:
        return ["gap to best"] if self.torque_tasks else []

    def _paper_setting(self, task: str) -> bool:
        """Whether ``task`` runs under the paper's limits (the robot's, no torque limits), so that
        the paper's Table 4 applies; assumed when the task's definition is unknown."""
        definition, robot = self.results.task_definition(task), self.robot(task)
        if definition is None or robot is None:
            return True
        return "torque" not in definition and all(
            np.array_equal(np.asarray(definition[name], dtype=float), getattr(robot.limits, name))
            for name in ("velocity", "acceleration", "jerk"))

    def _why_not_feasible(self, labels: list[str]) -> list[str]:
        lines = []
        for label in labels:
            rejected = [row for row in self.results.runs(PAPER_TASK, label) if not row["feasible"]]
            if rejected:
                row = median_duration_run(rejected) or rejected[0]
                lines.append(f"- **{label}** not feasible in {len(rejected)} run(s); {_verdict_words(row)}")
        return ["Why not feasible (the judge's words, for the median run):", "", *lines, ""] if lines else []

    def _descriptions(self, labels: list[str]) -> list[str]:
        """One bullet per method name, naming every label (config) of it."""
        by_name: dict[str, list[str]] = {}
        for label in labels:
            by_name.setdefault(self.results.method_name(label), []).append(label)
        notes = TORQUE_NOTES if self.torque_tasks else {}
        lines = [f"- {', '.join(f'**{label}**' for label in group)}: {METHOD_DESCRIPTIONS.get(name, 'no description.')}"
                 + (f" {notes[name]}" if name in notes else "") for name, group in by_name.items()]
        return ["What each row is:", "", *lines, ""]

    def _representatives(self, task: str) -> dict[str, dict]:
        """label -> arrays of the median-duration run of ``task`` that has a stored trajectory."""
        curves = {}
        for label in self.results.methods:
            stored = [row for row in self.results.runs(task, label) if self.results.trajectory_file(row)]
            row = median_duration_run(stored)
            if row is not None:
                arrays = read_npz(self.results.trajectory_file(row))
                stride = max(1, math.ceil(len(arrays["t"]) / PLOT_SAMPLES))
                keep = np.unique(np.r_[np.arange(0, len(arrays["t"]), stride), len(arrays["t"]) - 1])
                curves[label] = {key: np.asarray(value)[keep] for key, value in arrays.items()}
        return curves

    def _joint_figures(self, task: str) -> list[str]:
        definition = self.results.task_definition(task)
        robot = self.robot(task)
        if definition is None or robot is None:
            return ["*Joint and flange figures not drawn: `metadata.json` (the task's limits and the robot) is missing.*"]
        curves = self._representatives(task)
        if not curves:
            return ["*Joint and flange figures not drawn: no trajectory file is stored for this task.*"]
        limits = {name: np.asarray(definition[name], dtype=float) for name in ("velocity", "acceleration", "jerk")}
        lines = ["### Figures", "",
                 "Each method's trajectory (for a stochastic method, its median-duration seed), one column per "
                 "joint: the position in degrees, then velocity, acceleration and jerk divided by the joint's "
                 "limit, so the dashed ±1 lines are the limits and every joint shares one scale; values beyond "
                 f"±{figures.LIMIT_VIEW:g} x the limit are clipped. At most {styles.MAX_PER_AXES} methods per "
                 "figure, grouped as in the tables above; a method has the same colour and line style in every "
                 "figure.", ""]
        stem = _file_safe(task)
        named = self._named_groups(list(curves))
        for key, title, group in named:
            path = figures.profile_figure({label: curves[label] for label in group}, limits, self.styles,
                                          self.figures_dir / f"{stem}_profiles_{key}.png")
            lines += [f"![profiles: {title}]({FIGURES_DIR}/{path.name})", "",
                      f"*Figure: {title}: joint position, velocity, acceleration and jerk vs time.*", ""]
        if task in self.torque_tasks:
            lines += self._torque_figures(task, definition, robot, curves, named)
        paths = [{label: flange_positions(robot, curves[label]["q"]) for label in group}
                 for _, _, group in named]
        path = figures.flange_path_figure(paths, self.styles, self.figures_dir / f"{stem}_flange_path.png")
        lines += [f"![flange path]({FIGURES_DIR}/{path.name})", "",
                  "*Figure: the flange's path in 3-D (base frame, m), one panel per group of methods (the same "
                  "groups and axes), from Drake's forward kinematics (a MultibodyPlant of the robot's URDF). "
                  "Methods on the straight joint line share one curve (drawn wider for the earlier methods so "
                  "that coinciding lines stay visible); the others search the path.*", ""]
        return lines

    def _torque_figures(self, task: str, definition: dict, robot, curves: dict, named: list) -> list[str]:
        """The torque figure of each group of methods: |tau| / limit per joint against time."""
        loaded = torque_report.with_torques(robot, definition, curves)
        limits = {"torque": torque_report.torque_limit(definition)}
        lines = []
        for key, title, group in named:
            path = figures.profile_figure({label: loaded[label] for label in group}, limits, self.styles,
                                          self.figures_dir / f"{_file_safe(task)}_torque_{key}.png",
                                          rows=figures.TORQUE, height=3.4)
            lines += [f"![torques: {title}]({FIGURES_DIR}/{path.name})", "",
                      f"*Figure: {title}: joint torque divided by the joint's torque limit vs time (±1 dashed: the "
                      "limits), by the judge's inverse dynamics of the plotted samples with the task's payload; the "
                      "tables give the judge's maxima over all its samples.*", ""]
        return lines

    def _named_groups(self, labels: list[str]) -> list[tuple[str, str, list[str]]]:
        """``labels`` in the groups that share an axes (:func:`styles.groups`), each with a file
        name key and a title ("paper-2", "the paper's rows (2 of 2)"; "peers", "the peers")."""
        cut = styles.groups(labels, self.paper_labels)
        named = []
        for key, title, members in (("paper", "the paper's rows", [g for g in cut if g[0] in self.paper_labels]),
                                    ("peers", "the peers", [g for g in cut if g[0] not in self.paper_labels])):
            for i, group in enumerate(members):
                several = len(members) > 1
                named.append((f"{key}-{i + 1}" if several else key,
                              f"{title} ({i + 1} of {len(members)})" if several else title, group))
        return named

    def robot(self, task: str):
        """The model of ``task``'s robot, None when unknown or no longer loadable."""
        reference = self.results.robot_of(task)
        if reference not in self._robots:
            try:
                self._robots[reference] = robots.load(reference) if reference else None
            except ValueError:
                self._robots[reference] = None
        return self._robots[reference]

    # ---------------------------------------------------------------------------- optimality
    def optimality(self) -> str:
        results = self.results
        lines = ["## Optimality", "",
                 "Gap to the certified bound of every feasible run, pooled over tasks and seeds. An infeasible "
                 "run has no gap (a motion that breaks a limit can beat the bound); its count is in the "
                 "*feasible* column. *95 % CI*: of the median gap (see How to read this).", ""]
        rows, gap_rows = [], []
        for label in results.methods:
            runs = results.runs(method=label)
            ok = [row for row in runs if row["status"] == "ok" and row.get("gap") is not None]
            gaps = spread(row["gap"] for row in ok)
            cells = ["—"] * 5 if gaps is None else [
                md.percent(gaps.median),
                _interval(median_interval([r["gap"] for r in ok], [r["task"] for r in ok], [r["seed"] for r in ok]),
                          md.percent),
                _iqr(gaps, md.percent), md.percent(gaps.best), md.percent(gaps.worst)]
            if self.torque_tasks:
                to_best = spread(torque_report.gap_to_best(results, row) for row in ok)
                cells.append(md.percent(to_best.median) if to_best else "—")
            rows.append([label, _rate(len(ok), len(runs)), *cells])
            gap_rows.append(result_figures.GapRow(label, np.array([row["gap"] for row in ok]), len(runs)))
        lines += [md.table(["method", "feasible", "median gap", "95 % CI", "IQR", "best", "worst",
                            *(["median gap to best"] if self.torque_tasks else [])], rows), ""]
        if any(len(row.gaps) > 1 for row in gap_rows):
            by_label = {row.label: row for row in gap_rows}
            panels = [[by_label[label] for label in group] for group in styles.groups(results.methods, self.paper_labels)]
            path = result_figures.gap_figure(panels, self.styles, self.figures_dir / "gap.png")
            lines += [f"![gap per method]({FIGURES_DIR}/{path.name})", "",
                      "*Figure: the gap to the certified bound of every feasible run (dots), per method: box from "
                      "the 25th to the 75th percentile, thick bar at the median (written on the right), whiskers "
                      "to the best and worst run; the axis is linear up to 1 % and logarithmic above, so a method "
                      "far from the bound does not flatten the others. Grouped as in the tables (paper rows, "
                      "peers).*", ""]
        lines += self._against_best_known()
        lines += self._ga_vs_own_polish()
        lines += self._convergence()
        return "\n".join(lines).rstrip()

    def _families(self) -> list[tuple[int, bool]]:
        """The B-spline families that have an optimiser in this sweep, in suite order."""
        found = [family(self.results, label) for label in self.results.methods
                 if self.results.method_name(label) in OPTIMISERS]
        return list(dict.fromkeys(f for f in found if f is not None))

    def _against_best_known(self) -> list[str]:
        """Every optimiser of a B-spline family against the best known duration of that family."""
        results = self.results
        lines = []
        for of in self._families():
            title = _family_title(of)
            holders = {task: best_known(results, task, of) for task in results.tasks}
            held = [h for h in holders.values() if h is not None]
            if not held:
                continue
            optimisers = [label for label in results.methods
                          if family(results, label) == of and results.method_name(label) in OPTIMISERS]
            lines += [f"### Best known of the family: {title}", "",
                      "The **best known** duration of the family on a task is the shortest judge-feasible duration "
                      "of any of its methods in this sweep (every optimiser, NLP start and seed"
                      + (", and the one-path methods, whose motions are members too" if of[1] else "")
                      + "). Below, every optimiser of the family against it: the excess of each of its runs over "
                      "the best known of that run's task, ≥ 0 by construction (*holds it*: on how many tasks one of "
                      "its runs is within 1e-6 of it). An excess near 0 means the optimiser reliably finds the best "
                      "its family is known to give; an NLP from one start finds one local optimum, which need not "
                      "be that.", ""]
            if len(results.tasks) == 1:
                task, holder = next(iter(holders.items()))
                others = [f"`{label}`" for label in holder.reached_by if label != holder.label]
                lines += [f"Best known on `{task}`: {md.seconds(holder.duration_s)} s, held by `{holder.label}`"
                          + (f" (seed {holder.seed})" if self._stochastic(holder.label) else "")
                          + (f"; also reached by {', '.join(others)}." if others else "."), ""]
            else:
                counts: dict[str, int] = {}
                for h in held:
                    counts[h.label] = counts.get(h.label, 0) + 1
                lines += ["Best known held by: " + ", ".join(f"`{label}` on {n} of {len(held)} tasks"
                                                              for label, n in sorted(counts.items(), key=lambda kv: -kv[1]))
                          + ".", ""]
                rows = [[task, md.seconds(h.duration_s), f"{h.label}" + (f" s{h.seed}" if self._stochastic(h.label) else "")]
                        for task, h in holders.items() if h is not None]
                lines += [f"<details><summary>Best known per task ({len(rows)} tasks)</summary>", "",
                          md.table(["task", "best known (s)", "held by"], rows, "lrl"), "", "</details>", ""]
            table, ranking = [], []
            for label in optimisers:
                excess = excess_over_best_known(results, label)
                cells, median = self._excess_cells(excess, holders, label)
                table.append([label, *cells])
                if median is not None:
                    values = [value for _, _, value in excess]
                    ranking.append((median, label, median_interval(values, [t for t, _, _ in excess],
                                                                   [seed for _, seed, _ in excess])))
            lines += [md.table(["method", "runs", "median excess", "95 % CI", "IQR", "worst",
                                f"within {md.percent(GA_CLOSE, 1, False)}", "holds it", "sign test"], table), ""]
            lines += self._verdict(ranking)
        return lines

    def _excess_cells(self, excess, holders, label) -> tuple[list[str], float | None]:
        """Table cells of one optimiser's excesses over the best known, and their median."""
        values = [value for _, _, value in excess]
        summary = spread(values)
        holds = sum(1 for h in holders.values() if h is not None and label in h.reached_by)
        if summary is None:
            return ["0", "—", "—", "—", "—", "—", str(holds), "—"], None
        tasks = [task for task, _, _ in excess]
        test = sign_test(self._units(excess))
        return [str(summary.n), md.percent(summary.median),
                _interval(median_interval(values, tasks, [seed for _, seed, _ in excess]), md.percent),
                _iqr(summary, md.percent), md.percent(summary.worst),
                f"{sum(v <= GA_CLOSE for v in values)}/{summary.n}", str(holds),
                _sign_test_cell(test) if test.above + test.below else "—"], summary.median

    def _units(self, excess) -> list[float]:
        """Independent units for a sign test: one value per task (its median over seeds) when there
        are several tasks, one per seed on a single task."""
        if len(self.results.tasks) <= 1:
            return [value for _, _, value in excess]
        tasks = dict.fromkeys(task for task, _, _ in excess)
        return [statistics.median(v for t, _, v in excess if t == task) for task in tasks]

    def _verdict(self, ranking: list[tuple]) -> list[str]:
        """The ranking by median excess, in words, and where the paper's GA stands in it.

        ``ranking``: (median excess, label, its 95 % interval or None) per optimiser."""
        if len(ranking) < 2:
            return []
        ranking = sorted(ranking, key=lambda item: item[:2])
        lines = ["Ranked by median excess over the best known: "
                 + ", ".join(f"`{label}` {md.percent(median)}" for median, label, _ in ranking) + "."]
        paper = next((item for item in ranking if item[1] == "bspline-ga"), None)
        if paper is not None:
            median, _, interval = paper
            rivals = [item for item in ranking if item[0] < median and self.results.method_name(item[1]) != "bspline-nlp"]
            budget = self._evaluations("bspline-ga")
            apart = [label for _, label, other in rivals if interval and other and other[1] < interval[0]]
            if not rivals:
                lines.append("No other evolutionary optimiser of this family has a smaller median excess than the "
                             "paper's GA (`bspline-ga`).")
            else:
                lines.append(
                    f"The paper's GA (`bspline-ga`, {md.percent(median)}, {_count(budget)} evaluations) has a larger "
                    "median excess than " + ", ".join(f"`{label}` ({md.percent(m)}, {_count(self._evaluations(label))} "
                                                      "evaluations)" for m, label, _ in rivals)
                    + (f"; the 95 % intervals are apart for {', '.join(f'`{label}`' for label in apart)}: as an "
                       "optimiser of its own family the paper's GA is not a good choice." if apart else
                       "; the 95 % intervals overlap (or there are too few runs for them), so this sweep does not "
                       "separate them."))
        return [" ".join(lines), ""]

    def _evaluations(self, label: str) -> int | None:
        """The median number of fitness evaluations of ``label``'s runs, where it counts them."""
        counts = [row["stats"]["evaluations"] for row in self.results.runs(method=label)
                  if isinstance((row.get("stats") or {}).get("evaluations"), (int, float))]
        return int(statistics.median(counts)) if counts else None

    def _stochastic(self, label: str) -> bool:
        return any(row["stochastic"] for row in self.results.runs(method=label))

    def _ga_vs_own_polish(self) -> list[str]:
        """Each GA config against the NLP started from that very GA's solution, seed by seed."""
        results = self.results
        lines = []
        several = len(results.tasks) > 1
        for ga in (label for label in results.methods if results.method_name(label) == "bspline-ga"):
            nlp = nlp_partner(results, ga, "ga")
            if nlp is None:
                continue
            excess = per_seed_excess(results.runs(method=ga), results.runs(method=nlp))
            lines += [f"### GA vs NLP: `{ga}` against its own polish (`{nlp}`)", "",
                      f"Per seed and task: duration({ga}) / duration({nlp}) − 1, both judge-feasible. {_OWN_POLISH}", ""]
            values = [value for _, _, value in excess]
            summary = spread(values)
            if summary is None:
                lines += ["No pair of feasible runs to compare.", ""]
                continue
            within = sum(v <= GA_CLOSE for v in values)
            tasks = [task for task, _, _ in excess]
            units = self._units(excess)
            test = sign_test(units)
            unit = "tasks (each its median over seeds)" if several else "seeds"
            lines += [md.table(["pairs", "median", "95 % CI", "IQR", "best", "worst",
                                f"within {md.percent(GA_CLOSE, 1, False)}", "sign test"],
                               [[str(summary.n), md.percent(summary.median),
                                 _interval(median_interval(values, tasks, [seed for _, seed, _ in excess]), md.percent),
                                 _iqr(summary, md.percent), md.percent(summary.best), md.percent(summary.worst),
                                 f"{within}/{summary.n}", _sign_test_cell(test)]]), "",
                      f"Sign test over {len(units)} {unit}: {test.above} above 0, {test.below} below, "
                      f"{test.ties} tied; two-sided {_p_value(test.p_value)}: the median excess is "
                      + ("significantly " + ("above" if test.above > test.below else "below") + " 0 at the 5 % level."
                         if test.significant else "not significantly different from 0 at the 5 % level."), ""]
            if len(excess) <= 40:
                lines += ["Per seed: " + ", ".join(f"{task} s{seed} {md.percent(value)}"
                                                   for task, seed, value in excess) + ".", ""]
        return lines

    def _convergence(self) -> list[str]:
        results = self.results
        task = PAPER_TASK if PAPER_TASK in results.tasks else results.tasks[0]
        panels: dict = {}
        derived = False
        bound = results.lower_bound(task)
        if bound is None:
            return []
        for label in results.methods:
            seeds = [_best_so_far(row) for row in results.runs(task, label)]
            # a seed whose optimiser never accepted an individual has nothing to draw
            seeds = [series for series in seeds if series is not None and np.isfinite(series[1]).any()]
            if not seeds:
                continue
            derived |= any(exact is False for _, _, exact in seeds)
            # an optimiser shares its family's panel; a fixed-path method keeps its own
            of = family(results, label) if results.method_name(label) in OPTIMISERS else None
            key = of or label
            if key not in panels:
                title = _family_title(of) if of else f"{label}: its own parametrisation"
                panels[key] = result_figures.ConvergencePanel(title, bound)
                if of and (best := best_known(results, task, of)) is not None:
                    holder = best.label + (f" s{best.seed}" if self._stochastic(best.label) else "")
                    panels[key].best_known = (f"best known of the family {best.duration_s:.4f} s ({holder})",
                                              best.duration_s, self.styles[best.label])
            panels[key].runs[label] = [(evaluations, best) for evaluations, best, _ in seeds]
        if not panels:
            return []
        path = result_figures.convergence_figure(list(panels.values()), self.styles,
                                                 self.figures_dir / f"{_file_safe(task)}_convergence.png")
        what = ("the duration of the best individual the optimiser's own limit check accepted so far"
                if not derived else "the duration of each generation's fittest individual (some of these results "
                "predate the best-so-far record)")
        return [f"### Convergence (task `{task}`)", "",
                f"![convergence]({FIGURES_DIR}/{path.name})", "",
                f"*Figure: {what}, against fitness evaluations (log): the median over seeds (line) and the "
                "interquartile range (band) of every optimiser, one panel per parametrisation. A B-spline family's "
                "panel shows the excess over the family's best known duration (judged, over every method and seed "
                "of the sweep; dotted, in its holder's colour), on an axis linear within 0.01 % and logarithmic "
                "beyond, with the certified bound (dashed) below it (the axis below 0 is compressed: the bound's "
                "tick gives its excess); a panel of its own shows the gap to the bound. "
                "An optimiser's curve is its own bookkeeping, with the same margin as its judged result (its check "
                "can accept a motion the judge rejects: bspline-ga-paper's jump from rest); the judged results are "
                "in the tables above.*", ""]

    # ------------------------------------------------------------------------------ segments
    def segments(self) -> str | None:
        """Duration vs segment count for bspline-nlp configs that differ only in ``segments``
        (a curve: at least 3 segment counts; two, as in the dynamics suite's families, are
        compared in its tables)."""
        results = self.results
        nlp = nlp_labels(results, "uniform")
        if len({option(results, label, "segments") for label in nlp}) < 3:
            return None
        lines = ["## Duration vs number of segments", ""]
        for task in results.tasks:
            series, rows = {}, []
            for per_joint in (False, True):
                family = sorted((label for label in nlp if option(results, label, "per_joint") == per_joint),
                                key=lambda label: option(results, label, "segments"))
                points = []
                for label in family:
                    run = median_duration_run(results.runs(task, label))
                    if run is not None:
                        points.append((option(results, label, "segments"), run["duration_s"], run["feasible"]))
                        rows.append([label, str(points[-1][0]), md.seconds(run["duration_s"]),
                                     "yes" if run["feasible"] else "no", md.percent(run.get("gap"))])
                if len(points) >= 2:
                    segments, durations, feasible = (np.array(column) for column in zip(*points))
                    series["bspline-nlp" + (" per joint" if per_joint else "")] = (segments, durations, feasible.astype(bool))
            if not series:
                continue
            bound = results.lower_bound(task)
            series_styles = {name: styles.style(name.replace(" ", "-"), "bspline-nlp") for name in series}
            path = result_figures.segments_figure(series, bound, series_styles,
                                           self.figures_dir / f"{_file_safe(task)}_segments.png")
            lines += [f"### Task `{task}`", "", md.table(["method", "segments", "duration (s)", "feasible", "gap"], rows), "",
                      f"![duration vs segments]({FIGURES_DIR}/{path.name})", "",
                      "*Figure: the NLP's judged duration vs the number of B-spline segments, the certified bound "
                      "dashed (red crosses: judge-infeasible). It tests the paper's claim (its ref. 18) that 7 "
                      "segments suffice.*", ""]
        if len(lines) <= 2:
            return None
        return "\n".join(lines + segment_cost.section(results.folder, self.figures_dir)).rstrip()

    # ------------------------------------------------------------------------- planning time
    def planning_time(self) -> str:
        rows = []
        for aggregate in self.aggregated:
            runs = self.results.runs(method=aggregate.method)
            times = aggregate.planning_time
            evaluations = [row["stats"]["evaluations"] for row in runs
                           if isinstance((row.get("stats") or {}).get("evaluations"), (int, float))]
            rows.append([aggregate.method, str(len(runs)),
                         md.elapsed(times.median) if times else "—",
                         _interval(aggregate.time_interval, md.elapsed),
                         _iqr(times, md.elapsed) if times else "—",
                         f"{statistics.median(evaluations):.0f}" if evaluations else "—"])
        lines = ["## Planning time", "",
                 "Wall time of `plan` per run, measured by the harness, not the method's own claim "
                 "(it includes any one-time set-up the method does in that call); fitness evaluations where the "
                 "method counts them; *95 % CI*: of the median. "
                 "`trajbench perf` measures planning time properly (warm-up, repeats, calibration).", "",
                 md.table(["method", "runs", "median", "95 % CI", "IQR", "evaluations (median)"], rows), ""]
        lines += self._time_vs_gap()
        return "\n".join(lines).rstrip()

    def _time_vs_gap(self) -> list[str]:
        """The trade-off a user picks a planner by: planning time against gap, one point per run."""
        results = self.results
        points = {}
        for label in results.methods:
            runs = results.runs(method=label)
            ok = [row for row in runs if row["status"] == "ok" and row.get("gap") is not None
                  and row["planning_time_s"] is not None]
            points[label] = (np.array([row["planning_time_s"] for row in ok]), np.array([row["gap"] for row in ok]),
                             len(runs))
        if not any(len(times) for times, _, _ in points.values()):
            return []
        panels = [{label: points[label] for label in group} for group in styles.groups(results.methods, self.paper_labels)]
        path = result_figures.time_gap_figure(panels, self.styles, self.figures_dir / "time_vs_gap.png")
        return [f"![planning time vs gap]({FIGURES_DIR}/{path.name})", "",
                "*Figure: planning time (log axis) against the gap to the certified bound, one point per "
                "judge-feasible run (over every task and seed); the legend counts the feasible runs where some "
                "are not. Lower left is better: fast and near the optimum. The gap axis is linear up to 1 % "
                "and logarithmic above. Grouped as in the tables (paper rows, peers).*", ""]

    # ---------------------------------------------------------------------------- aggregates
    def aggregates(self) -> str:
        results = self.results
        rows = [[a.method, str(a.n), *(str(a.counts[s]) for s in STATUSES),
                 md.percent(a.success, 1, signed=False) + (f" ({_percent_range(a.success_interval)})" if a.n > 1 else ""),
                 md.percent(a.gap.median), _interval(a.gap_interval, md.percent), _iqr(a.gap, md.percent),
                 md.percent(a.gap.worst)]
                for a in self.aggregated]
        return "\n".join([
            "## Aggregates", "",
            f"Per method over all {len(results.tasks)} task(s) and seeds, in the OMPL / Planner Arena "
            "spirit: failures are counted, not dropped. A run without a feasible motion counts as an "
            "infinite gap (∞), so the median is ∞ when more than half the runs failed. *95 % CI*: of the "
            "median gap, ∞ counted.", "",
            md.table(["method", "n", *STATUSES, "success", "median gap", "95 % CI", "IQR", "worst"], rows)])

    # ----------------------------------------------------------------------------- obstacles
    def obstacles(self) -> str | None:
        return obstacles_section(self.results, self.robot, self.figures_dir, self.styles)

    # -------------------------------------------------------------------------------- robots
    def robots(self) -> str | None:
        return robots_section(self.results, self.figures_dir, self._joint_figures, self.styles, self.paper_labels)

    # ------------------------------------------------------------------------------ failures
    def failures(self) -> str:
        groups: dict[tuple, list[dict]] = {}
        for row in self.results.rows:
            if row["status"] != "ok":
                key = (row["method"], row["status"], tuple(row.get("violated") or ()))
                groups.setdefault(key, []).append(row)
        if not groups:
            return "## Failures\n\nNone: every run is judge-feasible."
        lines = ["## Failures", "",
                 f"{sum(len(rows) for rows in groups.values())} run(s) are not ok, grouped by method, status and "
                 "violated constraints; the example is the group's first run.", ""]
        order = self.results.methods
        ranked = sorted(groups.items(), key=lambda item: (order.index(item[0][0]), STATUSES.index(item[0][1]),
                                                          -len(item[1]), item[0][2]))
        table_rows = []
        for (method, status, violated), rows in ranked[:FAILURE_GROUPS]:
            table_rows.append([method, status, ", ".join(violated) or "—", str(len(rows)),
                               f"`{rows[0]['run_id']}`: {_first_reason(rows[0])}"])
        lines.append(md.table(["method", "status", "violated", "runs", "example"], table_rows, "lllrl"))
        if len(groups) > FAILURE_GROUPS:
            lines += ["", f"({len(groups) - FAILURE_GROUPS} more groups not listed.)"]
        return "\n".join(lines)


def flange_positions(robot, q: np.ndarray) -> np.ndarray:
    """Flange positions by Drake's forward kinematics of ``robot.plant()``.

    Parameters
    ----------
    robot : robots.Robot
    q : (M, dof) rad

    Returns
    -------
    (M, 3) m, in the base (world) frame
    """
    plant = robot.plant()
    context = plant.CreateDefaultContext()
    flange, world = plant.GetFrameByName(robot.flange_frame_name), plant.world_frame()
    out = np.empty((len(q), 3))
    for i, qi in enumerate(q):  # Drake's FK takes one configuration at a time
        plant.SetPositions(context, qi)
        out[i] = plant.CalcRelativeTransform(context, world, flange).translation()
    return out


def _best_so_far(row: dict) -> tuple[np.ndarray, np.ndarray, bool] | None:
    """A run's convergence record: (evaluations (k,), best-so-far duration (k,) s, NaN before the
    first feasible individual, whether it is the best-so-far record); None without a history.

    Results written before the best-so-far record (``best_feasible_duration_s``, ``evaluations``
    per generation) give each generation's fittest individual, and evaluations counted as one
    population per generation (``exact`` False)."""
    stats = row.get("stats") or {}
    history = stats.get("history") or {}
    best = history.get("best_feasible_duration_s")
    exact = best is not None
    best = best if exact else history.get("best_duration_s")
    if not best:
        return None
    best = np.array([np.nan if value is None else value for value in best], dtype=float)
    evaluations = history.get("evaluations")
    if evaluations is None:
        if not isinstance(stats.get("evaluations"), (int, float)):
            return None
        evaluations = np.arange(1, len(best) + 1) * (stats["evaluations"] / len(best))
        exact = False
    return np.asarray(evaluations, dtype=float), best, exact


def _count(n: int | None) -> str:
    """An evaluation count with thousands separators, "?" when unknown."""
    return "?" if n is None else f"{n:,}"


def _family_title(of: tuple[int, bool]) -> str:
    """A family's name: "7-segment B-spline, one path for all joints"."""
    return f"{of[0]}-segment B-spline, {'a path per joint' if of[1] else 'one path for all joints'}"


def _interval(interval: tuple[float, float] | None, form) -> str:
    """A confidence interval as "low – high", each formatted by ``form``; "—" for none."""
    return "—" if interval is None else f"{form(interval[0])} – {form(interval[1])}"


def _rate(successes: int, n: int) -> str:
    """"k/n", with the Wilson interval of the rate when there are several runs."""
    return f"{successes}/{n}" + (f" ({_percent_range(wilson_interval(successes, n))})" if n > 1 else "")


def _percent_range(interval: tuple[float, float]) -> str:
    return f"{100 * interval[0]:.1f}–{100 * interval[1]:.1f} %"


def _p_value(p: float) -> str:
    return f"p = {p:.2g}" if p >= 1e-4 else f"p = {p:.1e}"


def _sign_test_cell(test) -> str:
    return f"{_p_value(test.p_value)}, {'significant' if test.significant else 'not significant'}"


def _iqr(summary, form) -> str:
    """The interquartile range of a Spread as "q25 – q75", each formatted by ``form``."""
    return f"{form(summary.q25)} – {form(summary.q75)}"


def _worst(rows: list[dict], name: str) -> float | None:
    values = [(row.get("max_ratio") or {}).get(name) for row in rows]
    values = [v for v in values if v is not None]
    return max(values) if values else None


def _first_reason(row: dict) -> str:
    reasons = row.get("reasons") or []
    text = reasons[0] if reasons else (row.get("message") or "no reason recorded")
    more = f" (+{len(reasons) - 1} more)" if len(reasons) > 1 else ""
    return text + more


def _verdict_words(row: dict) -> str:
    if row.get("violated"):
        return f"violates {', '.join(row['violated'])}: {_first_reason(row)}"
    return f"{row['status']}: {_first_reason(row)}"


def _file_safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name)
