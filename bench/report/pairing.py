"""Which method configurations of a results folder compare with which: the optimisers of one
B-spline family (GA, CMA-ES, DE, NLP) against the best known duration of that family, the GA
against the NLP that polishes it, and the NLP's segment-count family."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from bench.sweep.results_file import ResultSet
from methods import ga_layouts, ga_options
from methods.bspline_cmaes import BSplineCmaesOptions
from methods.bspline_de import BSplineDeOptions
from methods.nlp_options import INNER_GA_OPTIONS, BsplineNlpOptions

#: the options classes (with the defaults) of the methods that are paired
_OPTIONS = {"bspline-ga": ga_options.BSplineGAOptions, "bspline-nlp": BsplineNlpOptions,
            "bspline-cmaes": BSplineCmaesOptions, "bspline-de": BSplineDeOptions,
            "bspline-uniform": ga_options.BSplineSearchOptions, "bspline-random": ga_options.BSplineRandomOptions}

#: the methods that search a whole family of the clamped parametric B-spline (its segment count,
#: and one path for all joints or one per joint)
OPTIMISERS = ("bspline-ga", "bspline-cmaes", "bspline-de", "bspline-nlp")
#: methods whose motions are members of the 7-segment family with one path, searching part of it
#: (a fixed path): they can hold its best known duration, but are not its optimisers
SUBFAMILY = ("bspline-uniform", "bspline-random")


def option(results: ResultSet, label: str, key: str):
    """Option ``key`` of the config ``label``: the suite's value, else the method's default
    (None when neither knows it). Every B-spline method but the NLP has bspline-ga's 7 segments."""
    name = results.method_name(label)
    options = results.options(label)
    if key in options:
        return options[key]
    if name in OPTIMISERS + SUBFAMILY and name != "bspline-nlp" and key == "segments":
        return ga_layouts.SEGMENTS
    defaults = _OPTIONS.get(name)
    fields = {f.name: f.default for f in dataclasses.fields(defaults)} if defaults else {}
    return fields.get(key)


def nlp_labels(results: ResultSet, init: str) -> list[str]:
    """The bspline-nlp config labels started with ``init`` ("uniform" or "ga"), in suite order."""
    return [label for label in results.methods
            if results.method_name(label) == "bspline-nlp" and option(results, label, "init") == init]


def nlp_partner(results: ResultSet, ga: str, init: str) -> str | None:
    """The first bspline-nlp label over the same parametrization as the GA config ``ga``
    (segments, per_joint) started with ``init``; for ``init="ga"``, one whose inner GA is ``ga``
    itself (:func:`is_inner_ga`), so that it polishes that very GA's solution per seed."""
    for label in nlp_labels(results, init):
        same_family = all(option(results, label, key) == option(results, ga, key) for key in ("segments", "per_joint"))
        if same_family and (init != "ga" or is_inner_ga(results, ga, label)):
            return label
    return None


def is_inner_ga(results: ResultSet, ga: str, nlp: str) -> bool:
    """Whether the GA config ``ga`` runs exactly the GA that the ``init="ga"`` NLP config ``nlp``
    starts from: the options the NLP hands over equal, every other GA option at its default."""
    for field in dataclasses.fields(ga_options.BSplineGAOptions):
        handed = INNER_GA_OPTIONS.get(field.name)
        inner = option(results, nlp, handed) if handed else field.default
        if _comparable(option(results, ga, field.name)) != _comparable(inner):
            return False
    return True


def _comparable(value):
    """``value`` with lists as tuples (a suite's ``[0.5, 2.0]`` equals a default ``(0.5, 2.0)``)."""
    return tuple(value) if isinstance(value, list) else value


def per_seed_excess(ga_runs: list[dict], nlp_runs: list[dict]) -> list[tuple[str, int, float]]:
    """(task, seed, duration(ga) / duration(nlp) - 1) for every feasible GA run with a feasible
    NLP partner on its task: the NLP run of the same seed when the NLP is seeded
    (``init="ga"``), else its one run (seed 0). Sorted by task and seed."""
    seeded = any(row["stochastic"] for row in nlp_runs)
    partners = {(row["task"], row["seed"]): row for row in nlp_runs if row["feasible"]}
    pairs = []
    for row in sorted(ga_runs, key=lambda r: (r["task"], r["seed"])):
        partner = partners.get((row["task"], row["seed"] if seeded else 0))
        if row["feasible"] and partner is not None:
            pairs.append((row["task"], row["seed"], row["duration_s"] / partner["duration_s"] - 1))
    return pairs


#: options that only shape a free path (``per_joint`` and how the GA encodes it): twins may differ in them
_PATH_OPTIONS = {"per_joint", "joint_deviation"}


def straight_twin(results: ResultSet, label: str) -> str | None:
    """The straight-line twin of the free-path config ``label`` (``per_joint`` true): the first
    config of the same method with ``per_joint`` false and every other option equal (defaults
    resolved; :data:`_PATH_OPTIONS` aside); None when ``label`` is no free-path config or has
    no twin."""
    if option(results, label, "per_joint") is not True:
        return None
    name = results.method_name(label)
    for other in results.methods:
        if other == label or results.method_name(other) != name or option(results, other, "per_joint") is not False:
            continue
        keys = (set(results.options(label)) | set(results.options(other))) - _PATH_OPTIONS
        if all(_comparable(option(results, label, key)) == _comparable(option(results, other, key)) for key in keys):
            return other
    return None


def family(results: ResultSet, label: str) -> tuple[int, bool] | None:
    """The B-spline family that the config ``label`` searches or belongs to: (segments, one path
    per joint); None for a method outside every family."""
    if results.method_name(label) not in OPTIMISERS + SUBFAMILY:
        return None
    return int(option(results, label, "segments")), bool(option(results, label, "per_joint"))


def family_members(results: ResultSet, of: tuple[int, bool]) -> list[str]:
    """The config labels whose motions belong to the family ``of``: the same segment count, and
    one path for all joints or (when ``of`` has a path per joint) either kind: a shared path is
    one per-joint path too."""
    return [label for label in results.methods
            if (member := family(results, label)) is not None and member[0] == of[0] and (of[1] or not member[1])]


#: a run within this (relative) of the best known reaches it (solvers converge to ~1e-9)
SAME = 1e-6


@dataclass(frozen=True)
class BestKnown:
    """The shortest judge-feasible duration of a family on one task, and which runs reach it.

    Attributes
    ----------
    duration_s : s
    label, seed : the run that holds it (the first in suite order and seed order on a tie)
    reached_by : every label with a run within :data:`SAME` of it, in suite order
    """

    duration_s: float
    label: str
    seed: int
    reached_by: tuple[str, ...] = ()


def best_known(results: ResultSet, task: str, of: tuple[int, bool]) -> BestKnown | None:
    """The best known duration of the family ``of`` on ``task``: the minimum over every
    judge-feasible run of every member (:func:`family_members`) in the sweep; None without one."""
    best, shortest = None, {}
    for label in family_members(results, of):
        for row in sorted(results.runs(task, label), key=lambda r: r["seed"]):
            if row["feasible"]:
                shortest[label] = min(shortest.get(label, row["duration_s"]), row["duration_s"])
                if best is None or row["duration_s"] < best.duration_s:
                    best = BestKnown(row["duration_s"], label, row["seed"])
    if best is None:
        return None
    reached = tuple(label for label, value in shortest.items() if value <= best.duration_s * (1 + SAME))
    return BestKnown(best.duration_s, best.label, best.seed, reached)


def excess_over_best_known(results: ResultSet, label: str) -> list[tuple[str, int, float]]:
    """(task, seed, duration / best known of its family on that task - 1) for every feasible run
    of the config ``label`` (a family member), sorted by task and seed; 0 where it reaches it
    (within :data:`SAME`)."""
    of = family(results, label)
    best = {task: best_known(results, task, of) for task in results.tasks}
    excess = [(row["task"], row["seed"], row["duration_s"] / best[row["task"]].duration_s - 1)
              for row in sorted(results.runs(method=label), key=lambda r: (r["task"], r["seed"])) if row["feasible"]]
    return [(task, seed, 0.0 if value <= SAME else value) for task, seed, value in excess]
