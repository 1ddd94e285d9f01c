"""The referee: the judge and the certified lower bound, on which every reported number rests.

``judge(problem, trajectory) -> Verdict`` samples a trajectory densely and checks every limit,
the boundary state and the consistency of its derivatives, trusting nothing a method says about
itself; ``lower_bound(problem)`` is the certified minimum duration. Nothing here imports the
sweep, the report or perf. The rules, tolerances and their reasons: ``docs/judge.md``.

Modules: ``verdict`` (``Verdict`` and ``judge``), ``sampling`` (where the judge looks and how it
reads a trajectory), ``kinematic`` (the limit, boundary and consistency checks), ``bound`` (the
lower bound).
"""

from __future__ import annotations

from bench.judge.bound import lower_bound, per_joint_minimum_durations
from bench.judge.kinematic import POSITION_TOLERANCE, RELATIVE_TOLERANCE
from bench.judge.sampling import BREAKPOINT_OFFSET_S, MAX_DURATION_S, MAX_STEP_S, MIN_SPACING_S, sample_times
from bench.judge.verdict import CONSTRAINTS, Verdict, judge

__all__ = ["BREAKPOINT_OFFSET_S", "CONSTRAINTS", "MAX_DURATION_S", "MAX_STEP_S", "MIN_SPACING_S",
           "POSITION_TOLERANCE", "RELATIVE_TOLERANCE", "Verdict", "judge", "lower_bound",
           "per_joint_minimum_durations", "sample_times"]
