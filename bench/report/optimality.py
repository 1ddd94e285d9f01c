"""The report's Optimality section: every optimiser of a B-spline family against the family's best
known duration per task (ranked, with where the paper's GA stands), the GA against its own NLP
polish, and the convergence figure. ``OptimalitySection(report).section()`` builds it."""

from __future__ import annotations

import statistics

import numpy as np

from bench.report import cells as cell
from bench.report import result_figures, styles
from bench.report import torque as torque_report
from bench.report import markdown as md
from bench.report.aggregate import spread
from bench.report.confidence import median_interval, sign_test
from bench.report.descriptions import PAPER_TASK
from bench.report.pairing import OPTIMISERS, best_known, excess_over_best_known, family, nlp_partner, per_seed_excess
from bench.sweep.folder import FIGURES_DIR

#: how to read the GA's excess over the NLP started from that GA's own solution
_OWN_POLISH = ("The NLP started from that seed's GA solution. Near 0: the GA's answer was already the optimum of "
               "its basin; above 0: how far short of it the GA stopped.")

#: a run this close (relative) to its partner or to its family's best known counts as having found it
GA_CLOSE = 0.005


class OptimalitySection:
    """The Optimality section of one report (a :class:`bench.report.document` report: its results,
    styles, figures folder, paper labels and torque tasks)."""

    def __init__(self, report):
        self.results, self.styles, self.figures_dir = report.results, report.styles, report.figures_dir
        self.paper_labels, self.torque_tasks = report.paper_labels, report.torque_tasks

    def section(self) -> str:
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
                cell.interval(median_interval([r["gap"] for r in ok], [r["task"] for r in ok], [r["seed"] for r in ok]),
                          md.percent),
                cell.iqr(gaps, md.percent), md.percent(gaps.best), md.percent(gaps.worst)]
            if self.torque_tasks:
                to_best = spread(torque_report.gap_to_best(results, row) for row in ok)
                cells.append(md.percent(to_best.median) if to_best else "—")
            rows.append([label, cell.rate(len(ok), len(runs)), *cells])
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
                cell.interval(median_interval(values, tasks, [seed for _, seed, _ in excess]), md.percent),
                cell.iqr(summary, md.percent), md.percent(summary.worst),
                f"{sum(v <= GA_CLOSE for v in values)}/{summary.n}", str(holds),
                cell.sign_test_cell(test) if test.above + test.below else "—"], summary.median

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
                    f"The paper's GA (`bspline-ga`, {md.percent(median)}, {cell.count(budget)} evaluations) has a larger "
                    "median excess than " + ", ".join(f"`{label}` ({md.percent(m)}, {cell.count(self._evaluations(label))} "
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
                                 cell.interval(median_interval(values, tasks, [seed for _, seed, _ in excess]), md.percent),
                                 cell.iqr(summary, md.percent), md.percent(summary.best), md.percent(summary.worst),
                                 f"{within}/{summary.n}", cell.sign_test_cell(test)]]), "",
                      f"Sign test over {len(units)} {unit}: {test.above} above 0, {test.below} below, "
                      f"{test.ties} tied; two-sided {cell.p_value(test.p_value)}: the median excess is "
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
                                                 self.figures_dir / f"{cell.file_safe(task)}_convergence.png")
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


def _family_title(of: tuple[int, bool]) -> str:
    """A family's name: "7-segment B-spline, one path for all joints"."""
    return f"{of[0]}-segment B-spline, {'a path per joint' if of[1] else 'one path for all joints'}"
