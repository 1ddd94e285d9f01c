"""Speed and regressions: planning-time benchmarks and the CI gate.

- ``planning_time``: ``trajbench perf``, each method's planning time on the paper's task;
- ``calibration``: a fixed NumPy workload timed beside it, so machines compare as ratios;
- ``scaling``: a whole sweep's wall time against the number of workers;
- ``check``: ``trajbench check BASELINE CURRENT``, regressions of quality or planning time.

Uses ``bench.sweep`` (to run suites and read results) and ``bench.report.markdown``.
"""
