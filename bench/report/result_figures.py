"""The report's figures of results (PNG): gap distributions, planning time vs gap, convergence
of the optimisers, duration vs segments.

Gaps are drawn on a symmetric-log axis in %: linear from 0 to 1 %, logarithmic above, so the
differences that matter (0-3 %) stay readable beside a method 100x worse. Like ``figures``,
nothing here computes a figure of merit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import matplotlib.pyplot as plt
from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, NullFormatter, NullLocator

from bench.report.aggregate import quantiles
from bench.report.figures import LINE_WIDTH, legend_handles, save
from bench.report.markdown import percent
from bench.report.styles import Style

#: gap axis: linear below this many %, logarithmic above
GAP_LINEAR_PERCENT = 1.0
_GAP_TICKS = (0, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000)


def gap_scale(ax, axis: str, top_percent: float) -> None:
    """Put the gap (%) on ``ax``'s ``axis`` ("x" or "y"): symmetric log, ticks up to ``top_percent``."""
    limit = max(top_percent, 2.0) * 1.25
    ticks = [tick for tick in _GAP_TICKS if tick <= limit]
    getattr(ax, f"set_{axis}scale")("symlog", linthresh=GAP_LINEAR_PERCENT, linscale=1.0)
    getattr(ax, f"set_{axis}lim")(-0.08, limit)
    target = getattr(ax, f"{axis}axis")
    target.set_major_locator(FixedLocator(ticks))
    target.set_minor_locator(NullLocator())
    target.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))


@dataclass(frozen=True)
class GapRow:
    """One method's row of the gap figure.

    Attributes
    ----------
    label : the method label
    gaps : gaps of its feasible runs (fractions)
    runs : all its runs
    """

    label: str
    gaps: np.ndarray
    runs: int


def gap_figure(panels: list[list[GapRow]], styles: dict[str, Style], path: Path) -> Path:
    """Gap to the bound per method: box (quartiles), whiskers (min, max), every run as a dot,
    the median written beside it; one panel per group of methods, one shared gap axis.

    Parameters
    ----------
    panels : per panel, its rows top to bottom
    """
    drawn = [row.gaps for rows in panels for row in rows if len(row.gaps)]
    top = 100 * max((float(np.max(g)) for g in drawn), default=1.0)
    heights = [len(rows) for rows in panels]
    figure, axes = plt.subplots(len(panels), 1, figsize=(9.5, 0.9 + 0.5 * sum(heights) + 0.35 * len(panels)),
                                sharex=True, squeeze=False, gridspec_kw={"height_ratios": heights})
    rng = np.random.default_rng(0)  # jitter of the dots only
    for ax, rows in zip(axes[:, 0], panels):
        for y, row in enumerate(rows):
            color = styles[row.label].color
            if not len(row.gaps):
                ax.text(0.0, y, f"  no feasible run (0/{row.runs})", va="center", fontsize=9, color="0.35",
                        style="italic")
                continue
            values = 100 * np.asarray(row.gaps, dtype=float)
            low, q25, median, q75, high = quantiles(values, [0, 0.25, 0.5, 0.75, 1])
            ax.plot([low, high], [y, y], color=color, lw=1.0)
            ax.add_patch(plt.Rectangle((q25, y - 0.28), q75 - q25, 0.56, facecolor=color, alpha=0.3,
                                       edgecolor=color, lw=1.0))
            ax.plot([median, median], [y - 0.32, y + 0.32], color=color, lw=2.4)
            ax.scatter(values, y + rng.uniform(-0.2, 0.2, len(values)), s=6, color=color, alpha=0.45, lw=0,
                       zorder=3)
            feasible = "" if len(values) == row.runs else f"  ({len(values)}/{row.runs} feasible)"
            ax.text(1.01, y, f"median {percent(median / 100)}{feasible}", transform=ax.get_yaxis_transform(),
                    va="center", fontsize=8.5)
        ax.set_yticks(range(len(rows)), [row.label for row in rows], fontsize=9)
        ax.set_ylim(len(rows) - 0.5, -0.5)
        ax.grid(alpha=0.3, axis="x")
        gap_scale(ax, "x", top)
    axes[-1, 0].set_xlabel("gap to the certified bound (%), linear to 1 %, logarithmic above")
    figure.subplots_adjust(left=0.2, right=0.76, top=0.98, bottom=0.5 / figure.get_figheight() + 0.04, hspace=0.12)
    return save(figure, path)


def time_gap_figure(panels: list[dict[str, tuple[np.ndarray, np.ndarray, int]]], styles: dict[str, Style],
                    path: Path) -> Path:
    """Planning time (log) against gap, one point per feasible run; one panel per group of methods.

    Parameters
    ----------
    panels : per panel, label -> (planning times (k,) s, gaps (k,) fractions, runs in all) of its
        feasible runs
    """
    times = [t for panel in panels for t, _, _ in panel.values() if len(t)]
    gaps = [g for panel in panels for _, g, _ in panel.values() if len(g)]
    top = 100 * max((float(np.max(g)) for g in gaps), default=1.0)
    span = (min(float(np.min(t)) for t in times) / 2, max(float(np.max(t)) for t in times) * 2) if times else (1e-4, 1)
    columns = len(panels)
    figure, axes = plt.subplots(1, columns, figsize=(1.0 + 4.3 * columns, 4.8), sharey=True, squeeze=False)
    for ax, panel in zip(axes[0], panels):
        # methods with few runs on top, so a deterministic method's one point is not buried
        for order, (label, (time, gap, _)) in enumerate(sorted(panel.items(), key=lambda item: -len(item[1][0]))):
            if len(time):
                ax.scatter(time, 100 * np.asarray(gap), s=26, color=styles[label].color, marker=styles[label].marker,
                           alpha=0.7, edgecolors="white", linewidths=0.5, zorder=2 + order)
        texts = {label: label if len(t) == runs else f"{label} ({len(t)}/{runs} feasible)"
                 for label, (t, _, runs) in panel.items()}
        ax.legend(handles=legend_handles(styles, list(panel), texts, markers=True), loc="upper center",
                  bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8, frameon=False)
        ax.set_xscale("log")
        ax.set_xlim(*span)
        # within two decades, label 1-2-5; wider, the decades only
        ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0) if span[1] / span[0] < 100 else (1.0,)))
        ax.xaxis.set_minor_formatter(NullFormatter())
        if span[1] / span[0] < 100:
            ax.xaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        ax.set_xlabel("planning time (s), log")
        ax.grid(alpha=0.3)
        gap_scale(ax, "y", top)
    axes[0, 0].set_ylabel("gap to the certified bound (%)")
    figure.subplots_adjust(left=0.75 / figure.get_figwidth() + 0.02, right=0.99, top=0.97, bottom=0.25, wspace=0.06)
    return save(figure, path)


@dataclass
class ConvergencePanel:
    """One parametrisation: the optimisers searching it, and the durations to compare them with.

    Attributes
    ----------
    title : what is searched
    bound : the certified lower bound of the task, s
    runs : optimiser label -> per seed, (evaluations (k,), best-so-far duration (k,) s, NaN
        before the first feasible individual)
    best_known : (legend text, duration s, Style) of the family's best known duration, or None;
        with it the panel's axis is the excess over it, else the gap to the bound
    """

    title: str
    bound: float
    runs: dict[str, list[tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)
    best_known: tuple[str, float, Style] | None = None


#: the excess axis of a panel with a best known: linear within this many % of it, log beyond
EXCESS_LINEAR_PERCENT = 0.01
_EXCESS_TICKS = (0, 0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100, 300)


def convergence_figure(panels: list[ConvergencePanel], styles: dict[str, Style], path: Path) -> Path:
    """Every optimiser's best so far against evaluations (log): the median over seeds (line) and
    their interquartile range (band); one panel per parametrisation. A panel with a best known
    (a B-spline family's) draws the excess over it (%, linear within 0.01 %, log beyond, so the
    differences that decide between optimisers show), with the bound as the line a short way below 0;
    the families take the first row, wide, and the panels without one (the gap to the bound, %,
    linear to 1 %, log above) share the row below."""
    families = [panel for panel in panels if panel.best_known]
    others = [panel for panel in panels if not panel.best_known]
    rows = [(group, width, height) for group, width, height in ((families, 6.4, 4.0), (others, 4.0, 2.9)) if group]
    legend = [0.25 + 0.16 * max(-(-_entries(panel) // _legend_columns(panel)) for panel in group) for group, _, _ in rows]
    evaluations = np.concatenate([e for panel in panels for seeds in panel.runs.values() for e, _ in seeds])
    span = (float(evaluations.min()) / 1.3, float(evaluations.max()) * 1.3)
    heights = [height + 0.85 + extra for (_, _, height), extra in zip(rows, legend)]
    width = max(0.4 + w * len(group) for group, w, _ in rows)
    figure = plt.figure(figsize=(width, sum(heights)))
    subfigures = figure.subfigures(len(rows), 1, height_ratios=heights, squeeze=False)[:, 0]
    for subfigure, (group, _, height), extra, total in zip(subfigures, rows, legend, heights):
        axes = subfigure.subplots(1, len(group), squeeze=False)[0]
        for ax, panel in zip(axes, group):
            _convergence_panel(ax, panel, styles)
            ax.set_xlim(*span)
        subfigure.subplots_adjust(left=0.75 / width * len(group) ** 0 + 0.02, right=0.99, top=1 - 0.35 / total,
                                  bottom=(0.55 + extra) / total, wspace=0.22)
    return save(figure, path)


def _convergence_panel(ax, panel: ConvergencePanel, styles: dict[str, Style]) -> None:
    zero = panel.best_known[1] if panel.best_known else panel.bound
    top = 0.0
    for label, seeds in panel.runs.items():
        color, dashes = styles[label].color, styles[label].linestyle
        grid, quartiles = quantiles_over_seeds(seeds)
        low, median, high = (100 * (value / zero - 1) for value in quartiles)
        ax.fill_between(grid, low, high, color=color, alpha=0.18, lw=0, step="post")
        ax.plot(grid, median, color=color, linestyle=dashes, lw=2.0, drawstyle="steps-post",
                label=f"{label}: median, IQR of {len(seeds)} seeds")
        top = max(top, float(np.nanmax(high, initial=0.0)))
    bound = 100 * (panel.bound / zero - 1)
    if panel.best_known:
        text, _, reference = panel.best_known
        ax.axhline(0.0, color=reference.color, lw=1.3, linestyle=(0, (1.5, 1.5)), label=text)
    ax.axhline(bound, color="k", lw=1.1, linestyle="--", label=f"certified bound {panel.bound:.4f} s")
    if panel.best_known:
        _excess_scale(ax, bound, top)
        ax.set_ylabel("best so far: excess over the best known (%)", fontsize=9)
    else:
        gap_scale(ax, "y", top)
        ax.set_ylabel("best so far: gap to the bound (%)", fontsize=9)
    ax.set_xscale("log")
    ax.xaxis.set_major_locator(LogLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_title(panel.title, fontsize=9.5)
    ax.set_xlabel("fitness evaluations (log)", fontsize=9)
    ax.tick_params(labelsize=8)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False,
              ncol=_legend_columns(panel))


def _entries(panel: ConvergencePanel) -> int:
    """Legend entries of a convergence panel: its optimisers, the best known, the bound."""
    return len(panel.runs) + bool(panel.best_known) + 1


def _legend_columns(panel: ConvergencePanel) -> int:
    return 2 if _entries(panel) > 4 else 1


def _excess_scale(ax, bound_percent: float, top_percent: float) -> None:
    """The excess over the best known (%) on ``ax``'s y axis: linear within
    :data:`EXCESS_LINEAR_PERCENT` of 0, logarithmic beyond; below 0 linear again, compressed so that
    the bound's (negative) excess sits a short way under 0 (:func:`_excess_transform`)."""
    ax.set_yscale("function", functions=_excess_transform(bound_percent))
    limit = max(top_percent, 0.1) * 1.3
    ax.set_ylim(min(bound_percent, -EXCESS_LINEAR_PERCENT) * 1.25, limit)
    ticks = [round(bound_percent, 2)] + [tick for tick in _EXCESS_TICKS if tick <= limit]
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))


#: axis units (decades) of the linear part above 0, and from 0 down to the bound
_EXCESS_LINEAR_UNITS = 0.6


def _excess_transform(bound_percent: float):
    """(forward, inverse) of the excess axis, % -> axis units: linear on [0, L] (L =
    :data:`EXCESS_LINEAR_PERCENT`) onto [0, 0.6], one unit per decade above L, and below 0
    linear with the bound's excess at -0.6, so the empty space between 0 and the bound stays
    small whatever the family's gap to the bound."""
    low, units = EXCESS_LINEAR_PERCENT, _EXCESS_LINEAR_UNITS
    below = units / max(abs(bound_percent), low)

    def forward(y):
        y = np.asarray(y, dtype=float)
        above = np.where(y <= low, y / low * units, units + np.log10(np.maximum(y, low) / low))
        return np.where(y < 0, y * below, above)

    def inverse(u):
        u = np.asarray(u, dtype=float)
        with np.errstate(over="ignore"):
            above = np.where(u <= units, u / units * low, low * 10.0 ** (np.minimum(u, 300.0) - units))
        return np.where(u < 0, u / below, above)

    return forward, inverse


def quantiles_over_seeds(seeds: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, tuple]:
    """The 25th, 50th and 75th percentile of the best so far over seeds, on the union of their
    evaluation counts (each seed's value held until its next record; +inf before its first
    feasible individual, so a quantile is NaN, not drawn, while the seeds it needs have none).

    Returns
    -------
    grid : (k,) evaluations ;  (q25, median, q75) : each (k,) s
    """
    grid = np.unique(np.concatenate([evaluations for evaluations, _ in seeds]))
    held = []
    for evaluations, best in seeds:
        index = np.searchsorted(evaluations, grid, side="right") - 1
        value = np.where(index >= 0, np.asarray(best)[np.maximum(index, 0)], np.nan)
        held.append(np.where(np.isnan(value), np.inf, value))
    held = np.array(held)
    # +inf (no feasible individual yet) sorts last; the quartiles are order statistics (the band
    # widened to the next one), so no inf - inf is ever interpolated
    values = (np.quantile(held, 0.25, axis=0, method="lower"), np.median(held, axis=0),
              np.quantile(held, 0.75, axis=0, method="higher"))
    return grid, tuple(np.where(np.isinf(v), np.nan, v) for v in values)


def segments_figure(series: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]], bound: float | None,
                    styles: dict[str, Style], path: Path) -> Path:
    """Duration vs number of segments, the bound as a line; infeasible runs as crosses.

    Parameters
    ----------
    series : name -> (segments (k,), duration (k,) s, feasible (k,) bool), sorted by segments
    """
    figure, ax = plt.subplots(figsize=(7, 4.5))
    for name, (segments, duration, feasible) in series.items():
        ax.plot(segments, duration, color=styles[name].color, linestyle=styles[name].linestyle, lw=LINE_WIDTH,
                marker=styles[name].marker, label=name)
        if not feasible.all():
            ax.scatter(segments[~feasible], duration[~feasible], color="red", marker="x", s=60, zorder=3,
                       label=f"{name}: judge-infeasible")
    if bound is not None:
        ax.axhline(bound, color="k", ls="--", lw=1.0, label=f"certified bound {bound:.4f} s")
    ax.set_xlabel("segments")
    ax.set_ylabel("duration (s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=9)
    figure.subplots_adjust(left=0.11, right=0.98, bottom=0.12, top=0.97)
    return save(figure, path)
