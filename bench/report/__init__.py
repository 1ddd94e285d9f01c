"""Presenting a results folder: ``document.render(DIR)`` writes ``report.md`` and its figures.

- ``document``: the markdown report;
- ``figures``: its PNG figures (matplotlib, Agg);
- ``aggregate``, ``pairing``: statistics over runs, and which method configs compare with which;
- ``markdown``: table and number formatting;
- ``controller_csv``: one run's trajectory as a CSV a controller can stream.

Reads what ``bench.sweep`` wrote (``results_file``, ``trajectory_file``); never runs anything.
"""
