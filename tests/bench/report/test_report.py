"""The markdown report: sections, the judge's numbers, figures referenced and written, determinism,
graceful degradation without metadata or trajectories, GA vs NLP and segments arithmetic."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from bench.report import markdown as md
from bench.errors import InputError
from bench.report.descriptions import METHOD_DESCRIPTIONS, PAPER_TIMES
from bench.report.document import render
from methods import Problem
from methods.bspline_ga import BSplineGAPlanner
from methods.ruckig_planner import RuckigPlanner
from methods.toppra_planner import ToppraPlanner

from harness_helpers import FailingPlanner
from results_builder import build_folder, hand_row as _hand, write_rows

CONFIGS = [
    ("bspline-ga", BSplineGAPlanner, {"population": 10, "generations": 5}),
    ("ga-broken", FailingPlanner, {}),  # a FAILED plan
    ("toppra", ToppraPlanner, {}),
    ("ruckig", RuckigPlanner, {}),
]


@pytest.fixture(scope="module")
def folder(tmp_path_factory, robot, paper_problem):
    folder = tmp_path_factory.mktemp("results")
    short = Problem(robot, [0.0, 0.3, 0.6, -0.2, 0.4, 0.0], [0.2, 0.1, 0.9, 0.1, 0.3, 0.4])
    rows = build_folder(folder, "handmade", {"table4": paper_problem, "short": short}, CONFIGS, seeds=3)
    render(folder)
    return folder, rows


def _row(rows, run_id):
    return next(row for row in rows if row["run_id"] == run_id)


def test_report_has_every_section_and_the_paper_rows(folder):
    path, rows = folder
    text = (path / "report.md").read_text()
    for title in ("# trajbench report: handmade", "## Paper reproduction (task `table4`)", "### Peers",
                  "## Optimality", "## Planning time", "## Aggregates", "## Failures", "How to read this"):
        assert title in text
    assert re.search(r"^\| bspline-ga \(generations=5, population=10\) \| 3\.7341 \|", text, re.M)
    assert METHOD_DESCRIPTIONS["toppra"] in text and METHOD_DESCRIPTIONS["ruckig"] in text
    # the bound of each task, from the metadata
    assert "| table4 | 3.4853 |" in text


def test_numbers_are_the_judges(folder):
    path, rows = folder
    text = (path / "report.md").read_text()
    ruckig = _row(rows, "table4__ruckig__s0")
    assert ruckig["status"] == "ok"
    line = next(line for line in text.splitlines() if line.startswith("| ruckig | "))
    assert f"| {md.seconds(ruckig['duration_s'])} | — | 1/1 |" in line  # one run: no interval
    assert md.percent(ruckig["gap"]) in line
    toppra = _row(rows, "table4__toppra__s0")
    line = next(line for line in text.splitlines() if line.startswith("| toppra | "))
    assert f"{md.seconds(toppra['duration_s'])} \\* | — | 0/1 |" in line  # shown, but not feasible
    assert line.rstrip().endswith("| — |")  # but no gap from an infeasible duration
    assert f"**toppra** not feasible in 1 run(s); violates {', '.join(toppra['violated'])}" in text


def test_failed_and_infeasible_runs_are_counted_and_listed(folder):
    path, rows = folder
    text = (path / "report.md").read_text()
    assert "| ga-broken | 2 | 0 | 0 | 2 | 0 | 0 | 0.0 % (0.0–65.8 %) | ∞ |" in text  # aggregates: 2 failed of 2, Wilson
    assert "**ga-broken** not feasible in 1 run(s); failed: no solution found (toy)" in text
    failures = text.split("## Failures")[1]
    assert "| ga-broken | failed |" in failures and "no solution found (toy)" in failures
    not_ok = sum(row["status"] != "ok" for row in rows)
    assert f"{not_ok} run(s) are not ok" in failures


def test_every_figure_is_written_referenced_and_explained(folder):
    path, _ = folder
    text = (path / "report.md").read_text()
    referenced = re.findall(r"!\[[^\]]*\]\((figures/[^)]+\.png)\)\n\n\*Figure: [^*]+\*", text)
    assert {"figures/table4_profiles_paper.png", "figures/table4_profiles_peers.png",
            "figures/table4_flange_path.png", "figures/table4_convergence.png", "figures/gap.png",
            "figures/time_vs_gap.png"} <= set(referenced)
    assert len(referenced) == text.count("![")
    written = {f"figures/{p.name}" for p in (path / "figures").glob("*.png")}
    assert written == set(referenced)
    assert all((path / name).stat().st_size > 5000 for name in referenced)


def test_report_from_results_jsonl_alone_and_deterministic(folder, tmp_path):
    path, _ = folder
    shutil.copy(path / "results.jsonl", tmp_path / "results.jsonl")
    text = render(tmp_path).read_text()
    assert "`metadata.json` not found" in text
    assert "figures not drawn" in text
    assert "## Aggregates" in text and "| table4 | 3.4853 |" in text  # bounds from the rows
    assert render(tmp_path).read_text() == text  # the same results give the same report


def test_a_folder_without_results_is_input_error(tmp_path):
    with pytest.raises(InputError, match="no results"):
        render(tmp_path)
    (tmp_path / "results.jsonl").write_text('{"run_id": "x"}\n')
    with pytest.raises(InputError, match="missing"):
        render(tmp_path)




def test_the_family_against_its_best_known_and_the_ga_against_its_own_polish(tmp_path):
    ga = [_hand("table4", "bspline-ga", s, d, stochastic=True) for s, d in enumerate([3.60, 3.5632, 3.70])]
    ga.append(_hand("table4", "bspline-ga", 3, 3.4, feasible=False, stochastic=True))  # not compared
    nlp = [_hand("table4", "bspline-nlp", 0, 3.5640)]
    cmaes = [_hand("table4", "bspline-cmaes", s, d, stochastic=True) for s, d in enumerate([3.5633, 3.5650, 3.5700])]
    polish = [_hand("table4", "nlp-from-ga", s, d, name="bspline-nlp", options={"init": "ga"}, stochastic=True)
              for s, d in enumerate([3.5632, 3.5632, 3.60])]
    other = [_hand("table4", "bspline-ga-per-joint", 0, 3.50, name="bspline-ga", options={"per_joint": True})]
    write_rows(tmp_path, ga + nlp + cmaes + polish + other)
    text = render(tmp_path).read_text()
    section = text.split("### Best known of the family: 7-segment B-spline, one path for all joints")[1].split("###")[0]
    # the per-joint GA's 3.50 s is not in the one-path family; the shared family's best is the GA's seed 1
    assert "Best known on `table4`: 3.5632 s, held by `bspline-ga` (seed 1); also reached by `nlp-from-ga`." in section
    assert "| bspline-ga | 3 | +1.03 % | — | +0.52 % – +2.44 % | +3.84 % | 1/3 | 1 |" in section
    assert "| bspline-nlp | 1 | +0.02 % |" in section and "| bspline-cmaes | 3 | +0.05 % |" in section
    assert ("Ranked by median excess over the best known: `nlp-from-ga` +0.00 %, `bspline-nlp` +0.02 %, "
            "`bspline-cmaes` +0.05 %, `bspline-ga` +1.03 %.") in section
    assert "has a larger median excess than `bspline-cmaes` (+0.05 %" in section  # the NLPs are not its rivals
    per_joint = text.split("### Best known of the family: 7-segment B-spline, a path per joint")[1].split("###")[0]
    assert "Best known on `table4`: 3.5000 s, held by `bspline-ga-per-joint`." in per_joint
    own = text.split("### GA vs NLP: `bspline-ga` against its own polish (`nlp-from-ga`)")[1].split("##")[0]
    assert "table4 s0 +1.03 %, table4 s1 +0.00 %, table4 s2 +2.78 %." in own
    assert "| 3 | +1.03 % | — |" in own and "| 1/3 |" in own  # pairs, median, no CI of 3; within 0.5 %
    assert "Sign test over 3 seeds: 2 above 0, 0 below, 1 tied; two-sided p = 0.5: the median excess is not " \
           "significantly different from 0" in own


def test_two_segment_counts_are_no_curve(tmp_path):
    rows = [_hand("table4", f"nlp-{n}", 0, d, name="bspline-nlp", options={"segments": n})
            for n, d in [(7, 3.5632), (10, 3.5019)]]
    write_rows(tmp_path, rows)
    assert "## Duration vs number of segments" not in render(tmp_path).read_text()


def test_segments_section_draws_duration_vs_segments(tmp_path):
    rows = [_hand("table4", f"nlp-{n}", 0, d, name="bspline-nlp", options={"segments": n})
            for n, d in [(4, 3.70), (7, 3.5632), (20, 3.49)]]
    rows.append(_hand("table4", "nlp-30", 0, 3.48, feasible=False, name="bspline-nlp", options={"segments": 30}))
    write_rows(tmp_path, rows)
    text = render(tmp_path).read_text()
    section = text.split("## Duration vs number of segments")[1].split("\n## ")[0]
    assert "| nlp-4 | 4 | 3.7000 | yes |" in section and "| nlp-30 | 30 | 3.4800 | no |" in section
    assert "![duration vs segments](figures/table4_segments.png)" in section
    assert (tmp_path / "figures" / "table4_segments.png").is_file()


def test_paper_times_are_table_4():
    assert PAPER_TIMES["bspline-ga"] == 3.7341 and PAPER_TIMES["bspline-random"] == 5.3460
    assert json.dumps(PAPER_TIMES)  # plain numbers


def test_segments_section_shows_the_segment_scaling_perf_file(tmp_path):
    """Planning time and iterations against the segment count, from `perf --scaling segments`
    saved in the folder; a hint how to measure them when the file is absent."""
    from bench.perf.segments import run_segment_scaling
    from bench.report.segment_cost import SEGMENT_PERF_FILE

    rows = [_hand("table4", f"nlp-{n}", 0, d, name="bspline-nlp", options={"segments": n})
            for n, d in [(4, 3.70), (7, 3.5632), (10, 3.5019)]]
    write_rows(tmp_path, rows)
    assert f"--json {tmp_path}/{SEGMENT_PERF_FILE}" in render(tmp_path).read_text()
    result = run_segment_scaling(repeats=1, warmup=0, counts=(4, 5))
    assert {row["label"] for row in result["rows"]} == {"bspline-nlp sqp", "bspline-nlp ipopt", "drake-kto",
                                                            "drake-kto uniform"}
    assert all(row["failed"] == 0 and row["iterations"] for row in result["rows"] if row["method"] == "bspline-nlp")
    (tmp_path / SEGMENT_PERF_FILE).write_text(json.dumps(result))
    section = render(tmp_path).read_text().split("### Planning time vs segments")[1]
    assert "| 4 | 7 |" in section and "| 5 | 8 |" in section
    assert "![planning time vs segments](figures/segments_planning_time.png)" in section
    assert (tmp_path / "figures" / "segments_planning_time.png").is_file()
