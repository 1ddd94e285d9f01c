"""A fixed, deterministic workload timed in the same process as the planners.

Planning times measured on different machines (or on one busy machine at different moments)
compare as ratios to this workload's time. It mixes what the planners spend their time on:
vectorised NumPy arithmetic over a population of splines, batched small matrix products,
sorting, and interpreted Python scalar code (solver callbacks, bookkeeping). It uses no BLAS
threading-sensitive large products, so the figure follows single-core speed.
"""

from __future__ import annotations

import time

import numpy as np

_SEED = 20240601
_POPULATION, _SEGMENTS, _SAMPLES, _DOF = 100, 7, 32, 6


def workload() -> float:
    """Run the workload once; returns a checksum (the same on every call and machine, up to
    floating-point rounding), so that the work cannot be skipped."""
    rng = np.random.default_rng(_SEED)
    coefficients = rng.standard_normal((_POPULATION, _SEGMENTS, 4, _DOF))
    u = np.linspace(0.0, 1.0, _SAMPLES)[None, None, :, None]
    total = 0.0
    for _ in range(8):
        c = coefficients[:, :, :, None, :]
        value = ((c[:, :, 0] * u + c[:, :, 1]) * u + c[:, :, 2]) * u + c[:, :, 3]
        slope = (3 * c[:, :, 0] * u + 2 * c[:, :, 1]) * u + c[:, :, 2]
        ratio = np.abs(value) / (np.abs(slope) + 1.0)
        total += float(np.max(ratio, axis=(1, 2)).sum())
        order = np.argsort(ratio.reshape(_POPULATION, -1), axis=1)
        total += float(order[:, :3].sum()) * 1e-6
        coefficients = coefficients * 0.999 + 1e-3 * np.tanh(coefficients)
    frames = rng.standard_normal((4000, 4, 4))
    chain = frames[0]
    for frame in frames[1:200]:
        chain = chain @ frame / np.linalg.norm(chain)
    total += float(np.einsum("nij,njk->nik", frames, frames).trace(axis1=1, axis2=2).sum()) * 1e-3
    total += float(np.abs(chain).sum())
    x = 0.5
    for k in range(20000):
        x = (x * 3.9 * (1.0 - x)) if k % 7 else (x + 0.1) % 1.0
    return total + x


def timed(function):
    """``(function(), wall time of the call in s)``."""
    start = time.perf_counter()
    value = function()
    return value, time.perf_counter() - start


def calibration_times(repeats: int = 5) -> list[float]:
    """Wall times of ``repeats`` runs of :func:`workload` after one warm-up run, s."""
    return [seconds for _, seconds in (timed(workload) for _ in range(repeats + 1))][1:]
