"""Checked planner options: a dataclass per planner, filled from keyword arguments, and the
range check of its numbers (:func:`check_ranges`; the bounds shared by several planners here)."""

from __future__ import annotations

import dataclasses
import sys
import typing


def build_options(options_class, given: dict):
    """An ``options_class`` instance from ``given``, with names and types checked.

    Parameters
    ----------
    options_class : a dataclass whose fields have simple annotations (int, float, bool, str,
        typing.Literal[...], list[X], tuple[X, ...], tuple[X, Y] (length and element types
        checked), or a union of those with None)
    given : dict, option name -> value

    Raises
    ------
    ValueError
        naming an unknown option (and listing the known ones) or an option of the wrong type.
    """
    hints = typing.get_type_hints(options_class)
    known = {f.name for f in dataclasses.fields(options_class)}
    for name, value in given.items():
        if name not in known:
            raise ValueError(f"unknown option {name!r}; known options: {', '.join(sorted(known)) or 'none'}")
        if not _matches(value, hints[name]):
            raise ValueError(f"option {name!r}: expected {_describe(hints[name])}, got {_short(value)}")
    return options_class(**given)


#: m, most clearance an obstacle option may ask for: beyond a manipulator's whole reach (about 1 m)
#: ten times over, so that no path could keep it
MAX_CLEARANCE_M = 10.0
#: collision samples per segment at most: the clearance test's time and memory grow with them (every
#: sample of every individual, or NLP rows); 256 is over 60 times the defaults (3-4)
MAX_COLLISION_SAMPLES = 256


def check_ranges(options, ranges: dict) -> None:
    """Raise ValueError for the first option outside its range, naming it and the range.

    Parameters
    ----------
    options : the options dataclass instance
    ranges : option name -> (low, high), both inclusive, either None for no bound
    """
    for name, (low, high) in ranges.items():
        value = getattr(options, name)
        if value is not None and ((low is not None and value < low) or (high is not None and value > high)):
            bounds = " <= ".join([*([_number(low)] if low is not None else []), name,
                                  *([_number(high)] if high is not None else [])])
            raise ValueError(f"option {name!r}: expected {bounds}, got {_number(value)}")


def _number(value) -> str:
    """An option's number for a message: an integer with thousands separators, a float by ``g``."""
    return f"{value:,}" if isinstance(value, int) else f"{value:g}"


#: integers of options fit in 64 bits (what NumPy and the solvers take)
_INT_RANGE = range(-2**63, 2**63)
#: an integer given for a float option must fit a float
_LARGEST_FLOAT = int(sys.float_info.max)


def _short(value) -> str:
    """``repr(value)`` for a message, an integer of more than 64 bits as its size."""
    if isinstance(value, int) and not isinstance(value, bool) and value not in _INT_RANGE:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits (more than 64 bits)"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _matches(value, hint) -> bool:
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        return value in typing.get_args(hint)
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return any(_matches(value, arg) for arg in typing.get_args(hint))
    if origin in (list, tuple):
        return isinstance(value, (list, tuple)) and _elements_match(value, hint)
    if hint is type(None):
        return value is None
    if hint is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool) and abs(value) <= _LARGEST_FLOAT
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool) and value in _INT_RANGE
    if isinstance(hint, type):
        return isinstance(value, hint)
    return True


def _elements_match(value, hint) -> bool:
    """Length and element types of a list or tuple ``value`` against ``list[X]``, ``tuple[X, ...]``
    or ``tuple[X, Y, ...]`` (fixed length); a bare ``list`` or ``tuple`` accepts any elements."""
    args = typing.get_args(hint)
    if not args:
        return True
    if typing.get_origin(hint) is list or (len(args) == 2 and args[1] is Ellipsis):
        return all(_matches(element, args[0]) for element in value)
    return len(value) == len(args) and all(_matches(element, arg) for element, arg in zip(value, args))


def _describe(hint) -> str:
    if typing.get_origin(hint) is typing.Literal:
        return " or ".join(repr(a) for a in typing.get_args(hint))
    if typing.get_origin(hint) in (list, tuple):
        return str(hint)
    return getattr(hint, "__name__", str(hint))
