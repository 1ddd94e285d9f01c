"""Trajectory files ``trajectories/<run_id>.npz``: a method's trajectory sampled uniformly.

Arrays: ``t`` (M,) s, uniform from 0 to the duration with a step of at most ``max_step``
(at least 2 samples; both 0 for a zero-duration motion); ``q``, ``qd``, ``qdd``, ``qddd``
(M, dof) in rad, rad/s, rad/s^2, rad/s^3, as the method's trajectory gives them (not
re-derived). Stored compressed (``numpy.savez_compressed``: about 0.35 MB for a 4 s motion
of 6 joints, 2.4 times smaller than uncompressed).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from bench.errors import InputError
from bench.sweep.files import write_atomic

#: array names, in order
ARRAYS = ("t", "q", "qd", "qdd", "qddd")
#: default largest step of the time grid, s
MAX_STEP_S = 1e-3
#: trajectories needing more samples than this are not written (an hour at 1 ms is 3.6e6)
MAX_SAMPLES = 4_000_000


def sample(trajectory, max_step: float = MAX_STEP_S) -> dict[str, np.ndarray]:
    """The trajectory on a uniform grid.

    Parameters
    ----------
    trajectory : Trajectory
    max_step : float > 0, s, largest step of the grid

    Returns
    -------
    dict with ``t`` (M,) s and ``q``, ``qd``, ``qdd``, ``qddd`` each (M, dof)

    Raises
    ------
    ValueError
        if the duration is not a finite non-negative number, the grid would be too large, or
        ``evaluate`` returns arrays of the wrong shape.
    """
    duration = float(trajectory.duration)
    if not np.isfinite(duration) or duration < 0:
        raise ValueError(f"cannot sample a trajectory of duration {duration} s")
    count = max(int(np.ceil(duration / max_step)) + 1, 2)
    if count > MAX_SAMPLES:
        raise ValueError(f"a duration of {duration:.6g} s needs {count} samples at {max_step:g} s, "
                         f"more than {MAX_SAMPLES}")
    t = np.linspace(0.0, duration, count)
    values = [np.asarray(v, dtype=float) for v in trajectory.evaluate(t)]
    if len(values) != 4 or values[0].ndim != 2 or any(v.shape != (count, values[0].shape[1]) for v in values):
        raise ValueError(f"evaluate returned arrays of shapes {[v.shape for v in values]}, "
                         f"expected four of ({count}, dof)")
    return dict(zip(ARRAYS, [t, *values]))


def encode(samples: dict[str, np.ndarray]) -> bytes:
    """The content of the trajectory file of ``samples`` (see :func:`sample`)."""
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **{name: samples[name] for name in ARRAYS})
    return buffer.getvalue()


def write_npz(path: Path, trajectory, max_step: float = MAX_STEP_S) -> Path:
    """Sample ``trajectory`` (see :func:`sample`) and write its file at ``path`` (atomically);
    returns ``path``."""
    return write_atomic(path, encode(sample(trajectory, max_step)))


def read_npz(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a trajectory file.

    Returns
    -------
    dict with ``t`` (M,) s and ``q``, ``qd``, ``qdd``, ``qddd`` each (M, dof)

    Raises
    ------
    InputError
        if the file cannot be read or is not a trajectory file (missing arrays, wrong shapes).
    """
    try:
        with np.load(path, allow_pickle=False) as data:
            if "t" in data and data["t"].size > MAX_SAMPLES:  # bound the memory before reading the rest
                raise InputError(f"{path}: {data['t'].size:,} samples, more than a trajectory file holds "
                                 f"({MAX_SAMPLES:,})")
            arrays = {name: data[name] for name in ARRAYS if name in data}
    except (OSError, ValueError, EOFError) as error:
        raise InputError(f"{path}: not a readable trajectory file: {error}") from None
    missing = [name for name in ARRAYS if name not in arrays]
    if missing:
        raise InputError(f"{path}: not a trajectory file, missing {', '.join(missing)}")
    t = arrays["t"]
    shapes = {name: arrays[name].shape for name in ARRAYS[1:]}
    if t.ndim != 1 or len(t) < 2 or any(len(s) != 2 or s[0] != len(t) for s in shapes.values()) \
            or len(set(shapes.values())) != 1:
        raise InputError(f"{path}: inconsistent shapes: t {t.shape}, "
                         + ", ".join(f"{name} {shape}" for name, shape in shapes.items()))
    return arrays
