"""Where the judge looks: its sample times, and reading a trajectory it does not trust.

``sample_times`` gives the judge's samples (uniform, plus both sides of every breakpoint), with
a step and an offset scaled down for short motions (:func:`step`, :func:`resolution`), so that
every motion has samples inside it and is resolved as finely, relative to its duration, as a
1 s (a 1 ms) one; ``read_duration``, ``read_breakpoints`` and ``evaluate_checked`` read a
trajectory and raise :class:`Unusable`, with the reason in words, for anything that cannot be
judged (a non-finite or negative duration, values of the wrong shape, NaN or inf, an
``evaluate`` that raises). See ``docs/judge.md`` for why the offsets and steps are what they are.
"""

from __future__ import annotations

import numpy as np

#: largest step of the uniform sampling, s
MAX_STEP_S = 1e-3
#: distance of the two samples on either side of a breakpoint, s. Large enough that float noise
#: in a continuous derivative (~1e-12 of its size) changes its finite difference by far less
#: than the tolerance; small enough that a jump shows: a jump in qdd of more than
#: jerk limit * 2e-6 s exceeds the jerk limit.
BREAKPOINT_OFFSET_S = 1e-6
#: samples closer than this to the previous sample are dropped, s (scaled like the offset)
MIN_SPACING_S = BREAKPOINT_OFFSET_S / 2
#: the judge refuses longer trajectories (no rest-to-rest arm motion takes an hour), s
MAX_DURATION_S = 3600.0
#: samples evaluated at once (bounds the memory for long trajectories)
CHUNK_SAMPLES = 1 << 16
#: a motion shorter than this is sampled with a step scaled to its duration (at least 1000
#: steps inside every motion), s
STEP_REFERENCE_S = 1.0
#: a motion shorter than this has its breakpoint offset (the judge's resolution) scaled to its
#: duration, 1e-3 of it, s
OFFSET_REFERENCE_S = 1e-3


def step(duration: float) -> float:
    """The largest step of the uniform sampling of a motion of ``duration`` s: :data:`MAX_STEP_S`,
    scaled down for motions shorter than :data:`STEP_REFERENCE_S`."""
    return MAX_STEP_S * min(1.0, duration / STEP_REFERENCE_S)


def resolution(duration: float) -> float:
    """The judge's resolution for a motion of ``duration`` s, s: the offset of the samples on
    either side of a breakpoint (:data:`BREAKPOINT_OFFSET_S`, scaled down for motions shorter
    than :data:`OFFSET_REFERENCE_S`), half the width over which a jump is seen, and the
    narrowest interval the consistency check splits."""
    return BREAKPOINT_OFFSET_S * min(1.0, duration / OFFSET_REFERENCE_S)


class Unusable(Exception):
    """The trajectory cannot be judged; the message says why."""


def sample_times(duration: float, breakpoints: np.ndarray) -> np.ndarray:
    """The judge's sample times: uniform with step <= :data:`MAX_STEP_S` from 0 to ``duration``,
    plus ``b -+ BREAKPOINT_OFFSET_S`` for every breakpoint ``b`` inside, no two closer than
    :data:`MIN_SPACING_S` (both ends always kept); the step scaled by :func:`step`, the offset and
    the spacing by :func:`resolution` for short motions.

    Parameters
    ----------
    duration : float >= 0, s
    breakpoints : (K,) s

    Returns
    -------
    (M,) s, increasing, ``[0, ..., duration]`` (just ``[0]`` for a zero duration)
    """
    if duration == 0:
        return np.zeros(1)
    offset = resolution(duration)
    spacing = offset * (MIN_SPACING_S / BREAKPOINT_OFFSET_S)
    grid = np.linspace(0.0, duration, int(np.ceil(duration / step(duration))) + 1)
    sides = np.concatenate([breakpoints - offset, breakpoints + offset])
    sides = sides[(sides >= spacing) & (sides <= duration - spacing)]
    t = np.unique(np.concatenate([grid, sides]))
    keep = np.diff(t, prepend=-np.inf) >= spacing
    keep[-1] = True
    return t[keep]


def read_duration(trajectory) -> float:
    try:
        duration = float(trajectory.duration)
    except Exception as error:  # the judge must survive any bad trajectory
        raise Unusable(f"cannot read the duration: {type(error).__name__}: {error}") from None
    if not np.isfinite(duration):
        raise Unusable(f"the duration is {duration} s, not a finite number")
    if duration < 0:
        raise Unusable(f"the duration is {duration:.6g} s, negative")
    if duration > MAX_DURATION_S:
        raise Unusable(f"the duration is {duration:.6g} s, longer than the judge accepts "
                        f"({MAX_DURATION_S:.0f} s)")
    return duration


def read_breakpoints(trajectory) -> np.ndarray:
    try:
        breakpoints = np.asarray(getattr(trajectory, "breakpoints", ()), dtype=float).ravel()
    except Exception as error:  # the judge must survive any bad trajectory
        raise Unusable(f"cannot read the breakpoints: {type(error).__name__}: {error}") from None
    if not np.all(np.isfinite(breakpoints)):
        raise Unusable("the breakpoints contain NaN or inf")
    return breakpoints


def evaluate_checked(trajectory, t: np.ndarray, dof: int) -> np.ndarray:
    """``trajectory.evaluate(t)`` checked: (4, M, dof) finite floats, or Unusable saying why."""
    try:
        values = tuple(trajectory.evaluate(t.copy()))  # a copy: the judge's samples stay its own
    except Exception as error:  # the judge must survive any bad trajectory
        raise Unusable(f"trajectory.evaluate raised {type(error).__name__}: {error}") from None
    symbols = ("q", "qd", "qdd", "qddd")
    if len(values) != 4:
        raise Unusable(f"trajectory.evaluate returned {len(values)} arrays, expected 4 (q, qd, qdd, qddd)")
    arrays = []
    for symbol, value in zip(symbols, values):
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as error:
            raise Unusable(f"trajectory.evaluate returned a {symbol} that is not numeric: {error}") from None
        if array.shape != (len(t), dof):
            raise Unusable(f"trajectory.evaluate returned {symbol} of shape {array.shape}, "
                            f"expected {(len(t), dof)}")
        bad = np.argwhere(~np.isfinite(array))
        if bad.size:
            i, j = bad[0]
            raise Unusable(f"trajectory.evaluate returned {array[i, j]} in {symbol} on joint {j + 1} "
                            f"at t = {t[i]:.4f} s")
        arrays.append(array)
    return np.stack(arrays)
