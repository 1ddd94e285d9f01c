"""Which GA config the report compares with which NLP config, on the paper suite's configs."""

from __future__ import annotations

import pytest

from bench.report.pairing import nlp_partner
from bench.sweep.results_file import ResultSet
from bench.sweep.suite import load_suite

from results_builder import write_rows


def _config_rows(configs) -> list[dict]:
    """One failed run per config: all that pairing reads is the label, the name and the options."""
    return [{"run_id": f"table4__{c.label}__s0", "task": "table4", "method": c.label, "seed": 0,
             "status": "failed", "feasible": False, "duration_s": None, "planning_time_s": 0.0,
             "stochastic": c.stochastic, "config": {"name": c.name, "options": c.options}}
            for c in configs]


@pytest.fixture(scope="module")
def paper_configs(tmp_path_factory) -> ResultSet:
    folder = tmp_path_factory.mktemp("pairing")
    write_rows(folder, _config_rows(load_suite("paper").methods))
    return ResultSet(folder)


@pytest.mark.parametrize("ga, init, partner", [
    ("bspline-ga", "ga", "bspline-nlp-from-ga"),
    ("bspline-ga", "uniform", "bspline-nlp"),
    ("bspline-ga-literal", "ga", None),  # binary, no time scaling, wide time genes: not the inner GA
    ("bspline-ga-literal", "uniform", "bspline-nlp"),  # the same family whatever the search options
    ("bspline-ga-per-joint", "ga", None),  # the suite has no per-joint NLP started from the GA
    ("bspline-ga-per-joint", "uniform", "bspline-nlp-per-joint"),
])
def test_paper_suite_pairs(paper_configs, ga, init, partner):
    assert nlp_partner(paper_configs, ga, init) == partner


def test_the_inner_ga_must_match_the_nlps_ga_budget_and_check(tmp_path):
    """A GA with the from-GA NLP's options but another budget, or another limit check, is not the
    GA the NLP starts from; with an explicit list equal to the default time range it is."""
    configs = {c.label: c for c in load_suite("paper").methods}
    nlp = configs["bspline-nlp-from-ga"]
    rows = _config_rows([nlp])
    for label, options in (("small", {"population": 10}), ("coarse", {"samples": 16}),
                           ("explicit", {"time_range": [0.95, 1.05], "coding": "gray"})):
        rows += _config_rows([type(nlp)(label=label, name="bspline-ga", options=options, stochastic=True)])
    write_rows(tmp_path, rows)
    results = ResultSet(tmp_path)
    assert nlp_partner(results, "small", "ga") is None
    assert nlp_partner(results, "coarse", "ga") is None
    assert nlp_partner(results, "explicit", "ga") == "bspline-nlp-from-ga"
