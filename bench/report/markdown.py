"""Markdown tables and number formatting for the report and the terminal."""

from __future__ import annotations

import math


def table(header: list[str], rows: list[list[str]], align: str | None = None) -> str:
    """A GitHub-flavoured markdown table.

    Parameters
    ----------
    header : column titles
    rows : cells as text, each row as long as ``header``
    align : one letter per column, "l" or "r" (default: first column left, the others right)
    """
    align = align or "l" + "r" * (len(header) - 1)
    rule = [":---" if a == "l" else "---:" for a in align]
    lines = [header, rule, *rows]
    return "\n".join("| " + " | ".join(_cell(c) for c in line) + " |" for line in lines)


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def seconds(value: float | None, digits: int = 4) -> str:
    """A duration in s with a fixed number of decimals; "—" for none."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if math.isinf(value):
        return "∞"
    return f"{value:.{digits}f}"


def percent(fraction: float | None, digits: int = 2, signed: bool = True) -> str:
    """A fraction as a percentage ("+2.31 %"); "—" for none, "∞" for infinity."""
    if fraction is None or (isinstance(fraction, float) and math.isnan(fraction)):
        return "—"
    if math.isinf(fraction):
        return "∞"
    return f"{100 * fraction:{'+' if signed else ''}.{digits}f} %"


def elapsed(value: float | None) -> str:
    """A planning time in the unit that keeps 3 significant digits readable (µs, ms or s)."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if value < 1e-3:
        return f"{value * 1e6:.1f} µs"
    if value < 1.0:
        return f"{value * 1e3:.2f} ms"
    return f"{value:.3f} s"


def ratio(value: float | None) -> str:
    """A limit ratio |x| / limit with 3 decimals; "—" for none."""
    return "—" if value is None else f"{value:.3f}"
