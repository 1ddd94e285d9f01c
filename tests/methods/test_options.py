"""Checked planner options (methods/options.py)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Optional

import pytest

from methods.options import build_options


@dataclass(frozen=True)
class Example:
    count: int = 1
    scale: float = 1.0
    mode: Literal["a", "b"] = "a"
    pair: tuple[float, float] = (0.0, 1.0)
    many: tuple[int, ...] = ()
    names: list[str] = field(default_factory=list)
    limit: Optional[float] = None


@pytest.mark.parametrize("given", [dict(count=2), dict(scale=3), dict(mode="b"), dict(pair=[1, 2.5]),
                                   dict(pair=(0.5, 2.0)), dict(many=(1, 2, 3)), dict(many=[]),
                                   dict(names=["x", "y"]), dict(limit=None), dict(limit=2.0)])
def test_well_typed_options_are_accepted(given):
    options = build_options(Example, given)
    for name, value in given.items():
        assert getattr(options, name) == value


@pytest.mark.parametrize("given, name", [(dict(count=1.5), "count"), (dict(count=True), "count"),
                                         (dict(scale="1"), "scale"), (dict(mode="c"), "mode"),
                                         (dict(pair=[1, "a"]), "pair"), (dict(pair=(1.0,)), "pair"),
                                         (dict(pair=(1.0, 2.0, 3.0)), "pair"), (dict(pair=1.0), "pair"),
                                         (dict(many=(1, 2.5)), "many"), (dict(names=["x", 1]), "names"),
                                         (dict(limit="none"), "limit")])
def test_ill_typed_options_are_rejected_naming_the_option(given, name):
    with pytest.raises(ValueError, match=f"option '{name}'"):
        build_options(Example, given)


def test_unknown_options_are_rejected_listing_the_known_ones():
    with pytest.raises(ValueError, match="unknown option 'colour'.*count"):
        build_options(Example, dict(colour="red"))
