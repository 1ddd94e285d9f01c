"""Table cells of the report: counts, intervals, rates, p-values, each as the text a cell shows."""

from __future__ import annotations

import re

from bench.report.confidence import wilson_interval


def count(n: int | None) -> str:
    """An evaluation count with thousands separators, "?" when unknown."""
    return "?" if n is None else f"{n:,}"


def interval(interval: tuple[float, float] | None, form) -> str:
    """A confidence interval as "low – high", each formatted by ``form``; "—" for none."""
    return "—" if interval is None else f"{form(interval[0])} – {form(interval[1])}"


def rate(successes: int, n: int) -> str:
    """"k/n", with the Wilson interval of the rate when there are several runs."""
    return f"{successes}/{n}" + (f" ({percent_range(wilson_interval(successes, n))})" if n > 1 else "")


def percent_range(interval: tuple[float, float]) -> str:
    return f"{100 * interval[0]:.1f}–{100 * interval[1]:.1f} %"


def p_value(p: float) -> str:
    return f"p = {p:.2g}" if p >= 1e-4 else f"p = {p:.1e}"


def sign_test_cell(test) -> str:
    return f"{p_value(test.p_value)}, {'significant' if test.significant else 'not significant'}"


def iqr(summary, form) -> str:
    """The interquartile range of a Spread as "q25 – q75", each formatted by ``form``."""
    return f"{form(summary.q25)} – {form(summary.q75)}"


def file_safe(name: str) -> str:
    """``name`` with every character a file name should not hold replaced by "_"."""
    return re.sub(r"[^A-Za-z0-9._+-]", "_", name)
