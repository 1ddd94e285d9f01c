"""Speed and regressions: planning-time benchmarks and the CI gate.

- ``tasks``: the tasks planning time is measured on (one entry per task);
- ``planning_time``: ``trajbench perf``, each method's planning time on the paper's task;
- ``calibration``: a fixed NumPy workload timed beside it, so machines compare as ratios;
- ``side_by_side``: ``trajbench perf --against REV``, the planning-time gate: REV and the
  working tree timed alternately in one run (with ``git_revision``, ``timing_worker`` and
  ``ratio_interval``);
- ``scaling``: a whole sweep's wall time against the number of workers;
- ``check``: ``trajbench check BASELINE CURRENT``, regressions of quality or planning time.

Uses ``bench.sweep`` (to run suites and read results) and ``bench.report.markdown``.
"""
