"""Checked planner options (methods/options.py)."""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Literal, Optional

import pytest

from methods import REGISTRY
from methods.options import build_options, check_ranges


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


def test_a_number_outside_its_range_is_rejected_naming_the_option_and_the_range():
    with pytest.raises(ValueError, match=r"^option 'count': expected 1 <= count <= 1,000, got 1,001$"):
        check_ranges(Example(count=1001), {"count": (1, 1000)})
    with pytest.raises(ValueError, match=r"^option 'scale': expected scale <= 2, got 2.5$"):
        check_ranges(Example(scale=2.5), {"scale": (None, 2.0), "limit": (0, 1)})  # limit None: not checked
    check_ranges(Example(count=1000, scale=2.0), {"count": (1, 1000), "scale": (None, 2.0)})


#: an absurd value of each kind of number an option can hold
_ABSURD = {int: 10**15, float: 1e300, tuple[float, float]: (1.0, 1e300), float | None: 1e300}


def _numeric_options():
    for name, planner in REGISTRY.items():
        hints = typing.get_type_hints(planner.Options)
        for option in dataclasses.fields(planner.Options):
            if hints[option.name] in _ABSURD:
                yield pytest.param(planner, option.name, _ABSURD[hints[option.name]], id=f"{name}-{option.name}")


@pytest.mark.parametrize("planner, name, value", list(_numeric_options()))
def test_every_numeric_option_of_every_method_is_bounded(planner, name, value):
    """An absurd but well-typed number (10^15, 1e300) is refused by the constructor, naming the option."""
    with pytest.raises(ValueError, match=name):
        planner(**{name: value})
