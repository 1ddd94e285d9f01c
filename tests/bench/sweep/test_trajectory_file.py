"""Trajectory files: uniform sampling at <= 1 ms, atomic writes, reading with checks."""

from __future__ import annotations

import numpy as np
import pytest

from bench.errors import InputError
from bench.sweep.files import write_atomic
from bench.sweep.trajectory_file import MAX_STEP_S, encode, read_npz, sample, write_npz
from methods import PiecewisePolynomial


def _line(duration: float) -> PiecewisePolynomial:
    """q = t (rad) on every joint for ``duration`` s."""
    return PiecewisePolynomial([0.0, duration], [[np.zeros(6), np.ones(6)]])


@pytest.mark.parametrize("duration", [0.0, 1e-4, 0.5, 3.4853])
def test_samples_are_uniform_at_most_one_millisecond(duration):
    samples = sample(_line(duration))
    t = samples["t"]
    assert t[0] == 0.0 and t[-1] == duration and len(t) >= 2
    assert duration / (len(t) - 1) <= MAX_STEP_S
    assert np.all(np.diff(t) <= MAX_STEP_S + 1e-15)  # linspace's rounding
    np.testing.assert_allclose(np.diff(t), np.diff(t)[0], atol=1e-12)
    for name in ("q", "qd", "qdd", "qddd"):
        assert samples[name].shape == (len(t), 6)
    np.testing.assert_allclose(samples["q"][:, 2], t)
    np.testing.assert_allclose(samples["qd"], 1.0)


def test_write_and_read(tmp_path):
    path = write_npz(tmp_path / "x.npz", _line(0.25))
    arrays = read_npz(path)
    assert sorted(arrays) == ["q", "qd", "qdd", "qddd", "t"]
    np.testing.assert_array_equal(arrays["t"], sample(_line(0.25))["t"])
    assert not list(tmp_path.glob(".*tmp"))


def test_sampling_refuses_bad_durations():
    for duration in (float("nan"), -1.0):
        bad = _line(1.0)
        bad.duration = duration
        with pytest.raises(ValueError, match="cannot sample"):
            sample(bad)
    with pytest.raises(ValueError, match="samples"):
        sample(_line(1e4))


def test_reading_a_file_that_is_not_a_trajectory(tmp_path):
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(InputError, match="not a readable trajectory file"):
        read_npz(tmp_path / "text.npz")
    write_atomic(tmp_path / "short.npz", encode({"t": np.zeros(3), "q": np.zeros((2, 6)), "qd": np.zeros((3, 6)),
                                                 "qdd": np.zeros((3, 6)), "qddd": np.zeros((3, 6))}))
    with pytest.raises(InputError, match="inconsistent shapes"):
        read_npz(tmp_path / "short.npz")
    np.savez(tmp_path / "other.npz", t=np.zeros(3))
    with pytest.raises(InputError, match="missing q, qd, qdd, qddd"):
        read_npz(tmp_path / "other.npz")
