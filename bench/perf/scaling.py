"""The speed-up of a sweep with more workers: the wall time of one suite run with 1, 2, ...
worker processes (``trajbench perf --scaling SUITE``).

Each worker count runs the whole sweep afresh into its own folder (a temporary one unless
given), with nothing else changed, and the rows of every count are checked to be the same
(less their clock-dependent fields, :data:`bench.sweep.jobs.UNREPRODUCIBLE`): more workers must
only make the sweep faster. The wall time includes what a user waits for: starting the
workers, the lower bounds, judging and writing every run (not the report). On a machine shared
with other work the absolute times are noisy; the ratio is the figure, with the load average
recorded next to it.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

from bench.report import markdown as md
from bench.errors import InputError
from bench.sweep.jobs import STATUSES, reproducible
from bench.sweep.metadata import cpu_description
from bench.sweep.results_file import read_rows
from bench.sweep.runner import default_workers, run_sweep
from bench.sweep.suite import Suite


def run_scaling(suite: Suite, workers: list[int], seeds: int | None = None, executor: str = "local",
                folder: Path | None = None) -> dict:
    """Run ``suite`` once per entry of ``workers`` and time each sweep.

    Parameters
    ----------
    suite : the suite (``--methods`` applied)
    workers : worker counts, each >= 1, in the order to run them
    seeds : seeds per stochastic method; default the suite's
    executor : "local" or "dask" (a LocalCluster of that many workers)
    folder : where the results folders ``workers-<n>`` go (kept); default a temporary folder,
        removed at the end

    Returns
    -------
    dict (JSON-safe): suite, methods, seeds, runs, executor, machine {cpu, cores, load average
    before and after}, results (per worker count: workers, wall_s, speedup over the first
    count, counts per status), rows_identical (bool)

    Raises
    ------
    InputError
        for a bad worker count or any option ``run_sweep`` refuses.
    """
    if not workers or any(isinstance(n, bool) or not isinstance(n, int) or n < 1 for n in workers):
        raise InputError(f"--workers: expected positive worker counts, got {workers!r}")
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="trajbench-scaling-") as scratch:
        base = Path(folder) if folder is not None else Path(scratch)
        results, rows = [], []
        for count in workers:
            out = base / f"workers-{count}"
            started = time.perf_counter()
            summary = run_sweep(suite, out, seeds=seeds, workers=count, executor=executor, overwrite=True,
                                quiet=True, command=f"trajbench perf --scaling {suite.name}")
            wall_s = time.perf_counter() - started
            results.append({"workers": count, "wall_s": wall_s, "counts": {s: summary.counts[s] for s in STATUSES}})
            rows.append(sorted((reproducible(row) for row in read_rows(out)), key=lambda row: row["run_id"]))
    for entry in results:
        entry["speedup"] = results[0]["wall_s"] / entry["wall_s"]
    return {
        "suite": suite.name,
        "methods": [method.label for method in suite.methods],
        "seeds": suite.seeds if seeds is None else seeds,
        "runs": summary.total,
        "executor": executor,
        "machine": {"cpu": cpu_description(), "cores": default_workers(),
                    "load_average_before": list(load_before), "load_average_after": list(os.getloadavg())},
        "results": results,
        "rows_identical": all(other == rows[0] for other in rows[1:]),
    }


def format_scaling(result: dict) -> str:
    """A terminal table of :func:`run_scaling`'s result."""
    machine = result["machine"]
    load = ", ".join(f"{a:.2f} -> {b:.2f}" for a, b in zip(machine["load_average_before"], machine["load_average_after"]))
    lines = [f"trajbench perf --scaling: suite {result['suite']}, {result['runs']} runs "
             f"({len(result['methods'])} method configs, {result['seeds']} seeds), executor {result['executor']}",
             f"machine: {machine['cpu']}, {machine['cores']} cores for this process; load average "
             f"(1, 5, 15 min) before -> after: {load}", ""]
    rows = [[str(entry["workers"]), md.elapsed(entry["wall_s"]), f"{entry['speedup']:.2f}x",
             ", ".join(f"{entry['counts'][s]} {s}" for s in STATUSES if entry["counts"][s])]
            for entry in result["results"]]
    lines.append(md.table(["workers", "wall time", "speed-up", "runs"], rows))
    lines += ["", "rows identical across worker counts: " + ("yes" if result["rows_identical"] else
                                                              "NO (a method depends on where it runs)")]
    return "\n".join(lines)
