"""The paper's binary genetic algorithm (sec. 5): coding, decoding, greedy selection, eq. (17).

The whole population is handled as arrays: genomes are a (pop, genes * bits) bit matrix, the
objective is called once per generation on the decoded (pop, genes) values.

Reading of the paper where it is silent:

- Coding: every gene is an unsigned ``bits``-bit integer k (most significant bit first),
  decoded linearly onto its range: x = low + (high - low) k / (2^bits - 1). The bits are
  either k in plain binary or k's Gray code (``coding="gray"``; neighbouring values then
  differ in one bit, so a single mutation can always make the smallest step).
- Greedy parent selection: the parents of a generation are the ``population`` fittest of the
  previous parents and their offspring together ((mu + lambda) truncation selection). It is
  greedy (only the best survive to breed) and elitist, which is the paper's "retaining the
  optimal solution" (sec. 5.3). The parents are paired at random (a seeded permutation).
- Crossover: single-point on the whole bit string, applied to a pair with probability P_c;
  mutation: every bit flips independently with probability P_m. Both follow eq. (17):
  P = (1000 - d) / 1000 * base, d the generation number (0 for the random initial population).
- Budget: the initial population and ``generations - 1`` generations of ``population``
  offspring each, i.e. ``population * generations`` fitness evaluations (10,000 at the
  paper's settings).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np


@dataclass(frozen=True)
class GASettings:
    """Settings of :func:`run`, the paper's values as defaults.

    Attributes
    ----------
    population : individuals per generation
    generations : generations, the random initial one included
    crossover, mutation : base probabilities PC, PM of eq. (17)
    bits : bits per gene
    coding : "binary" (plain) or "gray" (reflected Gray code)
    """

    population: int = 100
    generations: int = 100
    crossover: float = 0.6
    mutation: float = 0.01
    bits: int = 10
    coding: str = "binary"

    def __post_init__(self):
        if self.population < 2 or self.generations < 1 or not 1 <= self.bits <= 52:
            raise ValueError("need population >= 2, generations >= 1 and 1 <= bits <= 52")
        if not (0 <= self.crossover <= 1 and 0 <= self.mutation <= 1):
            raise ValueError("crossover and mutation are probabilities in [0, 1]")
        if self.coding not in ("binary", "gray"):
            raise ValueError(f"coding must be 'binary' or 'gray', got {self.coding!r}")


@dataclass
class GAResult:
    """Outcome of :func:`run`.

    Attributes
    ----------
    best_values : (genes,) decoded genes of the fittest individual seen
    best_fitness : its fitness
    best_feasible_values : (genes,) the fittest individual the objective called feasible, or None
    best_feasible_fitness : its fitness (-inf if none)
    history_fitness : (generations,) best fitness after each generation
    history_values : (generations, genes) the best individual after each generation
    history_feasible_values : (generations, genes) the fittest individual the objective called
        feasible up to each generation (best so far); NaN rows before the first one
    history_evaluations : (generations,) objective evaluations up to each generation
    history_elapsed_s : (generations,) s since the start of :func:`run`, at each generation's end
    evaluations : number of objective evaluations (individuals)
    """

    best_values: np.ndarray
    best_fitness: float
    best_feasible_values: np.ndarray | None
    best_feasible_fitness: float
    history_fitness: np.ndarray
    history_values: np.ndarray
    history_feasible_values: np.ndarray
    history_evaluations: np.ndarray
    history_elapsed_s: np.ndarray
    evaluations: int = field(default=0)


def adaptive_probability(base: float, generation: int) -> float:
    """Eq. (17): ``(1000 - d) / 1000 * base`` at generation ``d`` (never below 0)."""
    return max(0.0, (1000 - generation) / 1000) * base


def decode(genomes: np.ndarray, low: np.ndarray, high: np.ndarray, bits: int, coding: str = "binary") -> np.ndarray:
    """Binary genomes to real genes.

    Parameters
    ----------
    genomes : (pop, genes * bits) of 0/1
    low, high : (genes,) decoding range of every gene
    bits : bits per gene
    coding : "binary" or "gray" (see the module doc)

    Returns
    -------
    (pop, genes) in [low, high]
    """
    low = np.asarray(low, dtype=float)
    high = np.asarray(high, dtype=float)
    integers = genomes.reshape(len(genomes), len(low), bits) @ _bit_weights(bits)  # exact in float64
    if coding == "gray":
        integers = _gray_to_binary(bits)[integers.astype(np.intp)]
    return low + (high - low) * integers / (2.0**bits - 1)


@functools.lru_cache(maxsize=None)
def _bit_weights(bits: int) -> np.ndarray:
    """(bits,) 2^(bits - 1) .. 1 as floats (a float product is a BLAS call, an integer one is not)."""
    return 2.0 ** np.arange(bits - 1, -1, -1)


@functools.lru_cache(maxsize=None)
def _gray_to_binary(bits: int) -> np.ndarray:
    """(2^bits,) table: the integer (as a float) whose reflected Gray code is the index."""
    codes = np.arange(2**bits)
    return np.argsort(codes ^ (codes >> 1)).astype(float)


def breed(parents: np.ndarray, crossover: float, mutation: float, rng: np.random.Generator) -> np.ndarray:
    """Offspring of randomly paired parents: single-point crossover, then bit-flip mutation.

    Parameters
    ----------
    parents : (pop, L) uint8 bits
    crossover : probability that a pair is crossed
    mutation : probability that a bit flips
    rng : the run's generator

    Returns
    -------
    (pop, L) uint8 bits
    """
    count, length = parents.shape
    order = rng.permutation(count)
    if count % 2:
        order = np.append(order, rng.integers(count))
    first, second = parents[order[0::2]], parents[order[1::2]]
    crossed = rng.random(len(first)) < crossover
    cut = rng.integers(1, max(length, 2), size=len(first))
    # the bits from the cut on are swapped: XOR both parents with their difference there
    swapped = (first ^ second) & _tail_masks(length)[np.where(crossed, cut, length)]
    children = np.concatenate([first ^ swapped, second ^ swapped])[:count]
    # independent flips with probability ``mutation``: a binomial number of them at distinct
    # uniformly drawn positions (the same distribution, without a random number per bit)
    flips = rng.choice(children.size, size=rng.binomial(children.size, mutation), replace=False)
    children.reshape(-1)[flips] ^= 1
    return children


@functools.lru_cache(maxsize=None)
def _tail_masks(length: int) -> np.ndarray:
    """(length + 1, length) uint8: row k is 1 from bit k on (row ``length``: all 0)."""
    return np.triu(np.ones((length + 1, length), dtype=np.uint8))


def run(objective: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], low, high,
        settings: GASettings, rng: np.random.Generator) -> GAResult:
    """Maximise ``objective`` over the box [low, high] with the paper's binary GA.

    Parameters
    ----------
    objective : callable, (pop, genes) values -> (fitness (pop,), feasible (pop,) bool);
        called once per generation with the whole population
    low, high : (genes,) decoding ranges
    settings : GASettings
    rng : numpy Generator; the same generator state gives the same result

    Returns
    -------
    GAResult
    """
    start = time.perf_counter()
    low = np.asarray(low, dtype=float)
    high = np.asarray(high, dtype=float)
    size = settings.population
    length = len(low) * settings.bits

    def evaluate(genomes):
        values = decode(genomes, low, high, settings.bits, settings.coding)
        fitness, feasible = objective(values)
        return values, np.asarray(fitness, dtype=float), np.asarray(feasible, dtype=bool)

    genomes = rng.integers(0, 2, size=(size, length), dtype=np.uint8)
    values, fitness, feasible = evaluate(genomes)
    evaluations = size
    best_feasible_values, best_feasible_fitness = None, -np.inf
    history_fitness, history_values, history_feasible, history_evaluations, history_elapsed = [], [], [], [], []
    for generation in range(settings.generations):
        if generation:
            children = breed(genomes, adaptive_probability(settings.crossover, generation),
                             adaptive_probability(settings.mutation, generation), rng)
            child_values, child_fitness, child_feasible = evaluate(children)
            evaluations += size
            genomes = np.concatenate([genomes, children])
            values = np.concatenate([values, child_values])
            fitness = np.concatenate([fitness, child_fitness])
            feasible = np.concatenate([feasible, child_feasible])
            survivors = np.argsort(-fitness, kind="stable")[:size]
            genomes, values, fitness, feasible = (x[survivors] for x in (genomes, values, fitness, feasible))
        best = int(np.argmax(fitness))
        history_fitness.append(fitness[best])
        history_values.append(values[best])
        feasible_fitness = np.where(feasible, fitness, -np.inf)
        candidate = int(np.argmax(feasible_fitness))
        if feasible_fitness[candidate] > best_feasible_fitness:
            best_feasible_fitness = float(feasible_fitness[candidate])
            best_feasible_values = values[candidate].copy()
        history_feasible.append(np.full(len(low), np.nan) if best_feasible_values is None else best_feasible_values)
        history_evaluations.append(evaluations)
        history_elapsed.append(time.perf_counter() - start)
    return GAResult(best_values=history_values[-1].copy(), best_fitness=float(history_fitness[-1]),
                    best_feasible_values=best_feasible_values, best_feasible_fitness=best_feasible_fitness,
                    history_fitness=np.array(history_fitness), history_values=np.array(history_values),
                    history_feasible_values=np.array(history_feasible),
                    history_evaluations=np.array(history_evaluations), history_elapsed_s=np.array(history_elapsed),
                    evaluations=evaluations)
