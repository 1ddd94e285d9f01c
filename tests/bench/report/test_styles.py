"""Method styles: stable per label, distinct within every bundled suite, variants keep their
method's colour; the groups that share an axes hold at most six methods."""

from __future__ import annotations

import pytest

from bench.report import styles
from bench.report.styles import MAX_PER_AXES, groups, style
from bench.sweep.suite import load_suite


def test_a_label_always_gets_the_same_style():
    assert style("bspline-ga") == style("bspline-ga", "bspline-ga") == styles.Style(styles.FAMILY_COLORS["bspline-ga"])
    assert style("my-ga-variant", "bspline-ga") == style("my-ga-variant", "bspline-ga")


def test_a_variant_keeps_its_methods_colour_and_differs_in_line_style():
    base, variant = style("bspline-nlp"), style("bspline-nlp-torque", "bspline-nlp")
    assert variant.color == base.color and variant.dashes != base.dashes
    assert style("bspline-ga-literal", "bspline-ga").color == style("bspline-ga").color


def test_an_unknown_method_gets_a_stable_spare_colour():
    assert style("my-optimiser").color in styles.SPARE_COLORS
    assert style("my-optimiser") == style("my-optimiser")


def test_the_family_colours_are_distinct_and_not_spare_ones():
    assert {"bspline-cmaes", "bspline-de"} <= set(styles.FAMILY_COLORS)
    assert len(set(styles.FAMILY_COLORS.values())) == len(styles.FAMILY_COLORS)
    assert not set(styles.FAMILY_COLORS.values()) & set(styles.SPARE_COLORS)


def test_segment_count_variants_are_a_series():
    colors = [style(f"bspline-nlp-{n}seg", "bspline-nlp").color for n in (4, 7, 10, 15, 20, 30)]
    assert len(set(colors)) == 6


@pytest.mark.parametrize("suite", ["paper", "random", "segments", "quick", "robots"])
def test_every_bundled_suite_draws_its_methods_apart(suite):
    configs = load_suite(suite).methods
    drawn = {(style(c.label, c.name).color, style(c.label, c.name).dashes) for c in configs}
    assert len(drawn) == len(configs)


def test_groups_keep_the_order_and_at_most_six_per_axes():
    labels = [f"m{i}" for i in range(15)]
    cut = groups(labels, first=labels[:9])
    assert [len(group) for group in cut] == [5, 4, 6]
    assert sum(cut, []) == labels
    assert all(len(group) <= MAX_PER_AXES for group in groups(labels, first=[]))
    assert groups([], first=[]) == []
