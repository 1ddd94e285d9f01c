"""The binary genetic algorithm engine (methods/ga.py)."""

from __future__ import annotations

import numpy as np
import pytest

from methods import ga


def sphere(target):
    """Objective: minus the squared distance to ``target`` (fitness to maximise), all feasible."""
    def objective(values):
        return -np.sum((values - target) ** 2, axis=1), np.ones(len(values), dtype=bool)
    return objective


def test_decode_binary_and_gray():
    bits = np.array([[0, 0, 1, 1, 1, 1, 1, 1]], dtype=np.uint8)  # genes 0011 and 1111
    low, high = np.zeros(2), np.full(2, 15.0)
    np.testing.assert_allclose(ga.decode(bits, low, high, 4), [[3.0, 15.0]])
    np.testing.assert_allclose(ga.decode(bits, low, high, 4, "gray"), [[2.0, 10.0]])  # Gray 0011 = 2, 1111 = 10


def test_decode_spans_the_range():
    zeros, ones = np.zeros((1, 20), dtype=np.uint8), np.ones((1, 20), dtype=np.uint8)
    low, high = np.array([-1.0, 2.0]), np.array([1.0, 5.0])
    np.testing.assert_allclose(ga.decode(zeros, low, high, 10), [low])
    np.testing.assert_allclose(ga.decode(ones, low, high, 10), [high])


def test_gray_neighbours_differ_in_one_bit():
    table = ga._gray_to_binary(6)
    gray_of = np.argsort(table)  # integer -> its Gray code
    assert sorted(table) == list(range(64))
    flips = [bin(a ^ b).count("1") for a, b in zip(gray_of[:-1], gray_of[1:])]
    assert flips == [1] * 63


def test_adaptive_probability_is_eq_17():
    assert ga.adaptive_probability(0.6, 0) == pytest.approx(0.6)
    assert ga.adaptive_probability(0.6, 100) == pytest.approx(0.54)
    assert ga.adaptive_probability(0.01, 2000) == 0.0


def test_breed_without_crossover_or_mutation_copies_the_parents():
    rng = np.random.default_rng(0)
    parents = rng.integers(0, 2, (7, 12), dtype=np.uint8)
    children = ga.breed(parents, 0.0, 0.0, rng)
    assert children.shape == parents.shape
    assert {row.tobytes() for row in children} <= {row.tobytes() for row in parents}


def test_breed_crossover_keeps_every_bit_column_of_a_pair():
    rng = np.random.default_rng(1)
    parents = np.array([[0] * 10, [1] * 10], dtype=np.uint8)
    children = ga.breed(parents, 1.0, 0.0, rng)
    np.testing.assert_array_equal(children.sum(axis=0), np.ones(10))  # complementary children
    assert 0 < children[0].sum() < 10


def test_same_seed_same_result_and_another_seed_differs():
    settings = ga.GASettings(population=10, generations=8)
    low, high = np.full(3, -2.0), np.full(3, 2.0)
    objective = sphere(np.array([0.3, -0.7, 1.1]))
    first = ga.run(objective, low, high, settings, np.random.default_rng(5))
    again = ga.run(objective, low, high, settings, np.random.default_rng(5))
    other = ga.run(objective, low, high, settings, np.random.default_rng(6))
    np.testing.assert_array_equal(first.best_values, again.best_values)
    np.testing.assert_array_equal(first.history_fitness, again.history_fitness)
    assert not np.array_equal(first.history_values, other.history_values)


def test_tiny_budget_improves_on_the_first_generation():
    settings = ga.GASettings(population=12, generations=15, coding="gray")
    result = ga.run(sphere(np.array([0.3, -0.7, 1.1, 0.2])), np.full(4, -2.0), np.full(4, 2.0), settings,
                    np.random.default_rng(2))
    assert result.history_fitness[-1] > result.history_fitness[0]
    assert np.all(np.diff(result.history_fitness) >= 0)  # greedy selection keeps the best
    assert result.evaluations == 12 * 15
    assert len(result.history_values) == 15


def test_best_feasible_is_tracked_separately():
    def objective(values):  # the fitter half of the box is infeasible
        return values[:, 0], values[:, 0] < 0
    result = ga.run(objective, np.array([-1.0]), np.array([1.0]), ga.GASettings(population=10, generations=5),
                    np.random.default_rng(3))
    assert result.best_values[0] > 0
    assert result.best_feasible_values[0] < 0
    assert result.best_feasible_fitness == pytest.approx(result.best_feasible_values[0])
    # the best-so-far record: never worse from one generation to the next, the last one the result
    feasible = result.history_feasible_values[:, 0]
    assert np.all(feasible < 0) and np.all(np.diff(feasible) >= 0)
    assert feasible[-1] == result.best_feasible_values[0]


def test_history_counts_evaluations_and_the_clock_per_generation():
    def objective(values):  # nothing is feasible until a value above 0.9 turns up
        return values[:, 0], values[:, 0] > 0.9
    result = ga.run(objective, np.array([-1.0]), np.array([1.0]), ga.GASettings(population=6, generations=4),
                    np.random.default_rng(0))
    assert result.history_evaluations.tolist() == [6, 12, 18, 24]
    assert np.all(np.diff(result.history_elapsed_s) > 0) and result.history_elapsed_s[0] > 0
    found = ~np.isnan(result.history_feasible_values[:, 0])
    assert np.all(result.history_feasible_values[found, 0] > 0.9)
    assert not found.any() or np.all(found[np.argmax(found):])  # once found, kept


@pytest.mark.parametrize("settings", [dict(population=1), dict(generations=0), dict(bits=0),
                                      dict(crossover=1.5), dict(mutation=-0.1), dict(coding="ternary")])
def test_bad_settings_raise(settings):
    with pytest.raises(ValueError):
        ga.GASettings(**settings)
