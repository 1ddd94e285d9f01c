"""Running suites: suite files, the runs they expand to, where the runs execute and where their
results go.

- ``suite``, ``tasks``: suite files (TOML) and the seeded generator of the random suite;
- ``jobs``: one run (task x method config x seed) and the results row it becomes;
- ``runner``: ``run_sweep``, a whole suite into a results folder, resumable;
- ``executor``, ``dask_executor``, ``worker``: in-process, local process pool, Dask cluster, and
  what a worker does with one run (plan, judge, encode);
- ``store``, ``results_file``, ``trajectory_file``, ``metadata``: the results folder's files;
- ``lock``, ``files``, ``progress``: plumbing (folder lock, atomic writes, the progress line).

Imports ``bench.judge``; never ``bench.report`` or ``bench.perf``.
"""
