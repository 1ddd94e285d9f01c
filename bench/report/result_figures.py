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
    bound : the certified lower bound of the task, s (the gap axis is relative to it)
    runs : optimiser label -> per seed, (evaluations (k,), best-so-far duration (k,) s, NaN
        before the first feasible individual)
    references : (legend text, duration s, Style) horizontal lines besides the bound
    """

    title: str
    bound: float
    runs: dict[str, list[tuple[np.ndarray, np.ndarray]]] = field(default_factory=dict)
    references: list[tuple[str, float, Style]] = field(default_factory=list)


def convergence_figure(panels: list[ConvergencePanel], styles: dict[str, Style], path: Path) -> Path:
    """Every seed's best-so-far gap to the bound against evaluations (thin), the median over
    seeds (thick), the references as horizontal lines; one panel per parametrisation, log
    evaluations, one gap axis for all panels."""
    columns = min(len(panels), 3)
    rows = -(-len(panels) // columns)
    figure, axes = plt.subplots(rows, columns, figsize=(0.6 + 4.6 * columns, 0.5 + 3.8 * rows), squeeze=False,
                                sharex=True, sharey=True)
    top = 0.0
    for ax, panel in zip(axes.flat, panels):
        for label, seeds in panel.runs.items():
            color, dashes = styles[label].color, styles[label].linestyle
            for evaluations, best in seeds:
                gap = 100 * (np.asarray(best) / panel.bound - 1)
                ax.plot(evaluations, gap, color=color, lw=0.6, alpha=0.35, drawstyle="steps-post")
                top = max(top, float(np.nanmax(gap, initial=0.0)))
            grid, median = _median_over_seeds(seeds)
            ax.plot(grid, 100 * (median / panel.bound - 1), color=color, linestyle=dashes, lw=2.0,
                    drawstyle="steps-post", label=f"{label}: median of {len(seeds)} seeds")
        for text, value, reference in panel.references:
            ax.axhline(100 * (value / panel.bound - 1), color=reference.color, lw=1.2, linestyle=(0, (1.5, 1.5)),
                       label=text)
        ax.axhline(0.0, color="k", lw=1.1, linestyle="--", label=f"certified bound {panel.bound:.4f} s")
        ax.set_xscale("log")
        ax.set_title(panel.title, fontsize=9.5)
        ax.set_xlabel("fitness evaluations (log)", fontsize=9)
        ax.tick_params(labelsize=8, labelbottom=True)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="lower left", bbox_to_anchor=(0.0, 0.05))
    for ax in axes[:, 0]:
        ax.set_ylabel("best so far: gap to the bound (%)", fontsize=9)
    for ax in axes.flat:
        gap_scale(ax, "y", top)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    figure.subplots_adjust(left=0.7 / figure.get_figwidth() + 0.01, right=0.99,
                           top=1 - 0.35 / figure.get_figheight(), bottom=0.55 / figure.get_figheight(),
                           wspace=0.08, hspace=0.38)
    return save(figure, path)


def _median_over_seeds(seeds: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """The median best-so-far over seeds on the union of their evaluation counts (each seed's
    value held until its next record; +inf before its first feasible individual)."""
    grid = np.unique(np.concatenate([evaluations for evaluations, _ in seeds]))
    held = []
    for evaluations, best in seeds:
        index = np.searchsorted(evaluations, grid, side="right") - 1
        value = np.where(index >= 0, np.asarray(best)[np.maximum(index, 0)], np.nan)
        held.append(np.where(np.isnan(value), np.inf, value))
    median = np.median(np.array(held), axis=0)  # +inf (no feasible individual yet) sorts last
    return grid, np.where(np.isinf(median), np.nan, median)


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
