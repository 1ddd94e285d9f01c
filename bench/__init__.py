"""The harness, one sub-package per role; imports point one way, ``judge`` <- ``sweep`` <-
``report`` <- ``perf`` <- ``cli``:

- ``bench.judge``: the judge and the certified lower bound (what every number depends on);
- ``bench.sweep``: suites, runs, executors (local, Dask), workers, the results store and files;
- ``bench.report``: the markdown report, figures, aggregates and exports;
- ``bench.perf``: planning-time benchmarks, calibration, scaling and the regression check;
- ``bench.cli``: the ``trajbench`` command line.

The public API is re-exported here: ``bench.judge(problem, trajectory) -> Verdict`` and
``bench.lower_bound(problem) -> float`` (s).
"""

from __future__ import annotations

from bench.judge import Verdict, judge, lower_bound

__all__ = ["Verdict", "judge", "lower_bound"]
