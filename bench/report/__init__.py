"""Presenting a results folder: ``document.render(DIR)`` writes ``report.md`` and its figures.

- ``document``: the markdown report;
- ``figures``, ``result_figures``: its PNG figures (matplotlib, Agg); ``styles``: one style per
  method label and the groups that share an axes;
- ``aggregate``, ``confidence``, ``pairing``: statistics over runs, their intervals and tests, and
  which method configs compare with which;
- ``markdown``: table and number formatting;
- ``controller_csv``: one run's trajectory as a CSV a controller can stream;
- ``planner_arena``: a results folder as an OMPL Planner Arena database.

Reads what ``bench.sweep`` wrote (``results_file``, ``trajectory_file``); never runs anything.
"""
