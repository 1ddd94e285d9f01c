"""The harness: suites, judge, lower bound, runner, results store, reports, perf, CLI."""

from __future__ import annotations

from bench.judge import Verdict, judge
from bench.lower_bound import lower_bound

__all__ = ["Verdict", "judge", "lower_bound"]
