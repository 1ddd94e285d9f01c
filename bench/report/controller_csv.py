"""A stored trajectory as a CSV a robot controller can stream: time, joint positions, velocities.

The CSV is sampled on a uniform grid at ``rate_hz`` from ``t = 0``, and its last row is the
end of the motion, ``t = T`` exactly (the last step may be shorter than the others), so the
file always ends at the goal. Values between the stored samples (the npz holds one every
<= 1 ms) are cubic Hermite interpolations of the stored position and velocity (velocity: of the
stored velocity and acceleration), accurate to O(step^4).

A CSV is what a user streams to a real arm, so nothing is taken on trust: a run the judge
rejected is refused (unless ``allow_infeasible``), and so is a trajectory file with non-finite
samples, one that does not match its row, one outside the results folder, or one longer than
the judge accepts.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import robots
from bench.errors import InputError, os_failure
from bench.judge import MAX_DURATION_S
from bench.sweep.results_file import ResultSet, inside
from bench.sweep.trajectory_file import read_npz

#: highest export rate: the stored trajectories are sampled at 1 kHz or finer
MAX_RATE_HZ = 1000.0
#: most rows of a CSV: the longest trajectory the judge accepts at the highest rate, and its end
MAX_ROWS = int(MAX_DURATION_S * MAX_RATE_HZ) + 2


def write_csv(out_dir: Path, run_id: str, rate_hz: float, controller: bool = False,
              dest: Path | None = None, allow_infeasible: bool = False, overwrite: bool = False) -> Path:
    """Write the trajectory of run ``run_id`` as CSV.

    Columns: ``t_s``, ``q1_rad`` .. ``q<dof>_rad``, ``qd1_rad_per_s`` .. ``qd<dof>_rad_per_s``.

    Parameters
    ----------
    out_dir : a results folder with ``trajectories/``
    run_id : the run (see its ``results.jsonl``)
    rate_hz : sampling rate, 0 < rate_hz <= 1000
    controller : map the joints to the vendor controller's convention (``Robot.to_controller``,
        of the run's robot) instead of the model's convention
    dest : the CSV to write; default beside the npz: ``<run_id>[_controller]_<rate>hz.csv``
    allow_infeasible : export a run the judge rejected (for inspection, never for an arm)
    overwrite : replace ``dest`` where it exists (a file given by name is never replaced unasked;
        the default destination, trajbench's own file beside the npz, is rewritten)

    Returns
    -------
    the path written

    Raises
    ------
    InputError
        for an unknown run, a run the judge did not find feasible (without ``allow_infeasible``;
        the message gives the judge's reasons), a run without a stored trajectory, a trajectory
        file outside the folder, unreadable, with non-finite samples, not matching its row's
        duration or too long, a rate out of range, or ``controller`` when the run's robot is not
        recorded.
    """
    if not isinstance(rate_hz, (int, float)) or not 0 < rate_hz <= MAX_RATE_HZ:
        raise InputError(f"--rate: expected a rate in (0, {MAX_RATE_HZ:g}] Hz (the stored trajectory is "
                         f"sampled at 1 kHz), got {rate_hz!r}")
    results = ResultSet(Path(out_dir))
    row = next((r for r in results.rows if r["run_id"] == run_id), None)
    if row is None:
        known = ", ".join(r["run_id"] for r in results.rows[:3])
        raise InputError(f"{results.folder}: no run {run_id!r} (run ids look like: {known}, ...)")
    if not row["feasible"] and not allow_infeasible:
        reasons = "; ".join(row.get("reasons") or [row.get("message") or ""]) or "no reason recorded"
        raise InputError(f"run {run_id!r} is not judge-feasible (status {row['status']}: {reasons}); a CSV is what a "
                         "controller streams to an arm: pass --allow-infeasible to export it anyway")
    if row.get("trajectory") and inside(results.folder, row["trajectory"]) is None:
        raise InputError(f"run {run_id!r}: its trajectory {row['trajectory']!r} leads outside {results.folder}")
    npz = results.trajectory_file(row)
    if npz is None:
        raise InputError(f"run {run_id!r} has no stored trajectory (status {row['status']})")
    t, q, qd = resample(_checked(read_npz(npz), npz, row), rate_hz)
    if controller:
        robot_name = results.robot_of(row["task"])
        if not robot_name:
            raise InputError(f"{results.folder}: --controller needs the run's robot (metadata.json or the row)")
        q, qd = controller_convention(robots.load(robot_name), q, qd)
    if dest is None:
        suffix = "_controller" if controller else ""
        dest = npz.with_name(f"{run_id}{suffix}_{rate_hz:g}hz.csv")
    else:
        dest = Path(dest)
        if dest.exists() and not overwrite:
            raise InputError(f"{dest} exists; pass --overwrite to replace it (nothing written)")
    dof = q.shape[1]
    header = ",".join(["t_s", *(f"q{j}_rad" for j in range(1, dof + 1)),
                       *(f"qd{j}_rad_per_s" for j in range(1, dof + 1))])
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(dest, np.column_stack([t, q, qd]), delimiter=",", header=header, comments="",
                   fmt=["%.6f"] + ["%.9f"] * (2 * dof))
    except OSError as error:
        raise os_failure(error, f"{dest}: cannot write the CSV") from None
    return dest


def _checked(arrays: dict[str, np.ndarray], path: Path, row: dict) -> dict[str, np.ndarray]:
    """``arrays`` of the trajectory file ``path`` of ``row``, if they can be streamed: finite,
    from t = 0 increasing to the row's duration, at most the judge's longest duration."""
    t = arrays["t"]
    for name, values in arrays.items():
        if not np.all(np.isfinite(values)):
            raise InputError(f"{path}: {name} holds NaN or infinite samples; refusing to export them")
    duration = float(t[-1])
    steps = np.diff(t)
    if t[0] != 0 or np.any(steps < 0) or (duration > 0 and np.any(steps == 0)) or duration > MAX_DURATION_S:
        raise InputError(f"{path}: t must increase from 0 to at most {MAX_DURATION_S:g} s, got {t[0]:.6g} to "
                         f"{duration:.6g} s")
    expected = row.get("duration_s")
    if expected is not None and not np.isclose(duration, expected, rtol=1e-9, atol=1e-12):
        raise InputError(f"{path}: ends at t = {duration:.9g} s but its run {row['run_id']!r} lasts {expected:.9g} s: "
                         "the file does not belong to the run")
    return arrays


def resample(arrays: dict[str, np.ndarray], rate_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions and velocities at ``k / rate_hz`` before the end of the motion, and at its end.

    Parameters
    ----------
    arrays : a trajectory file's arrays (``t`` (M,) s; ``q``, ``qd``, ``qdd`` (M, dof))
    rate_hz : Hz

    Returns
    -------
    t : (K,) s, ``k / rate_hz`` for every k with ``k / rate_hz < duration``, then ``duration``
    q : (K, dof) rad
    qd : (K, dof) rad/s

    Raises
    ------
    InputError
        when K would exceed :data:`MAX_ROWS`.
    """
    stored = arrays["t"]
    duration = float(stored[-1])
    steps = math.ceil(duration * rate_hz * (1 - 1e-12))  # grid times strictly before the end
    if steps + 1 > MAX_ROWS:
        raise InputError(f"a {duration:.6g} s motion at {rate_hz:g} Hz needs {steps + 1:,} rows, more than {MAX_ROWS:,}")
    t = np.append(np.arange(steps) / rate_hz, duration)
    q = hermite(stored, arrays["q"], arrays["qd"], t)
    qd = hermite(stored, arrays["qd"], arrays["qdd"], t)
    return t, q, qd


def hermite(t: np.ndarray, y: np.ndarray, dy: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolation of samples ``y`` with slopes ``dy``.

    Parameters
    ----------
    t : (M,) increasing sample times, M >= 2
    y, dy : (M, dof) values and their time derivatives at ``t``
    x : (K,) times inside ``[t[0], t[-1]]``; for a zero-length ``t`` (all 0), the first sample

    Returns
    -------
    (K, dof)
    """
    i = np.clip(np.searchsorted(t, x, side="right") - 1, 0, len(t) - 2)
    h = (t[i + 1] - t[i])[:, None]
    s = np.divide((x - t[i])[:, None], h, out=np.zeros_like(h), where=h > 0)  # h = 0: a motionless file
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * y[i] + (s3 - 2 * s2 + s) * h * dy[i]
            + (3 * s2 - 2 * s3) * y[i + 1] + (s3 - s2) * h * dy[i + 1])


def controller_convention(robot, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities in the vendor controller's joint convention.

    ``Robot.to_controller`` maps positions (an affine map in general); velocities map by its
    linear part, ``to_controller(qd) - to_controller(0)``.

    Parameters
    ----------
    q : (K, dof) rad; qd : (K, dof) rad/s
    """
    return robot.to_controller(q), robot.to_controller(qd) - robot.to_controller(np.zeros(q.shape[1]))
