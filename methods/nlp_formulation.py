"""The bspline-nlp problem in CasADi symbols: decision variables, objective, constraint blocks.

The variables are those of ``bspline-ga``: the positive increments of the time control points
and the free interior ratio control points (one per control point shared by every joint, or
one per joint with ``per_joint``); with ``joint_space`` the free control points are joint
offsets from q_start (rad) instead, so a path may leave the span of q_goal - q_start (around
obstacles); with ``fixed_path`` they are parameters, not variables (the time law of a given
path). The objective is the duration. The constraints are a tuple
of :class:`ConstraintBlock` (rows, and how to bound them for a Problem): :func:`kinematic_limits`
(velocity, acceleration, jerk at the sample points) and :func:`joint_range`. A new block
(torque at the sample points, collision) is one more function of :class:`SplineVariables`
returning a ConstraintBlock, with its own problem data as extra parameters; the solvers
(:mod:`methods.nlp_solvers`) see only the assembled :class:`Formulation`.

Time derivatives are written from the local increments (:data:`methods.bspline.INCREMENT_BASIS`),
so every row depends on the 3
increments and 4 ratio control points of its own segment: the Jacobian and the Hessian are
banded. Why and what it changed: ``docs/methods.md#bspline-nlp``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Callable

import casadi
import numpy as np

from methods import bspline
from methods.problem import Problem
from methods.torque_scaling import torque_time_scale

#: lower bound of every time-control-point increment, s (keeps dt/du > 0 strictly)
MIN_INCREMENT_S = 1e-3


@dataclass(frozen=True)
class NlpShape:
    """What the CasADi problem depends on (everything else is a parameter or a bound)."""

    dof: int
    segments: int
    samples: int
    per_joint: bool
    joint_space: bool = False
    fixed_path: bool = False
    #: what extra blocks depend on (e.g. the collision block's spec), hashable
    extra: tuple = ()

    @property
    def free(self) -> int:
        """Free interior control points."""
        return self.segments - 3

    @property
    def ratio_columns(self) -> int:
        return self.dof if self.per_joint or self.joint_space else 1

    @property
    def increments(self) -> int:
        return self.segments + 2

    @property
    def path_variables(self) -> int:
        """Decision variables of the path (0 for a fixed path)."""
        return 0 if self.fixed_path else self.free * self.ratio_columns

    @property
    def variables(self) -> int:
        return self.increments + self.path_variables


@dataclass(frozen=True)
class SplineVariables:
    """The decision variables and the problem data of one shape, as CasADi symbols.

    Attributes
    ----------
    shape : NlpShape
    increments : SX (increments,) s
    ratios : SX (free, ratio_columns), the free ratio control points (joint offsets from q_start,
        rad, with ``joint_space``)
    data : SX (5 dof,) = [q_start; q_goal; velocity; acceleration; jerk]
    """

    shape: NlpShape
    increments: casadi.SX
    ratios: casadi.SX
    data: casadi.SX

    @classmethod
    def of(cls, shape: NlpShape) -> SplineVariables:
        return cls(shape, casadi.SX.sym("increments", shape.increments),
                   casadi.SX.sym("ratios", shape.free, shape.ratio_columns), casadi.SX.sym("data", 5 * shape.dof))

    @property
    def x(self) -> casadi.SX:
        """The decision vector: increments, then the ratios column-major (none for a fixed path)."""
        if self.shape.fixed_path:
            return self.increments
        return casadi.vertcat(self.increments, casadi.vec(self.ratios))

    @property
    def path_parameters(self) -> casadi.SX:
        """The ratios column-major as parameters (for a fixed path; empty otherwise)."""
        return casadi.vec(self.ratios) if self.shape.fixed_path else casadi.SX(0, 1)

    def data_rows(self) -> list[casadi.SX]:
        """q_start, q_goal, velocity, acceleration, jerk, each an SX row (1, dof)."""
        dof = self.shape.dof
        return [self.data[i * dof:(i + 1) * dof].T for i in range(5)]

    def duration(self) -> casadi.SX:
        """The motion time, s (linear in the increments)."""
        T = bspline.time_control_points(self.increments)
        return (T[-3] + 4 * T[-2] + T[-1]) / 6

    def segment(self, index: int) -> SegmentExpressions:
        """The power-basis coefficients of segment ``index`` (time from its 3 local increments,
        ratios from its 4 control points), from which derivatives at any u follow."""
        time = [sum(bspline.INCREMENT_BASIS[r, j] * self.increments[index + j] for j in range(3)) for r in range(3)]
        return SegmentExpressions(time, bspline.BASIS @ self.ratio_control_points()[index:index + 4, :])

    def ratio_control_points(self) -> casadi.SX:
        """Every ratio control point, SX (n, ratio_columns): three at 0, the free ones, three at
        the goal's (1, or q_goal - q_start with ``joint_space``)."""
        k = self.shape.ratio_columns
        if not self.shape.joint_space:
            return bspline.clamped_control_points(np.zeros(k), np.ones(k), self.ratios)
        q_start, q_goal = self.data_rows()[:2]
        return casadi.vertcat(casadi.SX.zeros(3, k), self.ratios, casadi.repmat(q_goal - q_start, 3, 1))

    def unit(self) -> casadi.SX:
        """(1, dof) the joint motion per unit of ratio: q_goal - q_start, or 1 rad with ``joint_space``."""
        q_start, q_goal = self.data_rows()[:2]
        return casadi.SX.ones(1, self.shape.dof) if self.shape.joint_space else q_goal - q_start

    def positions(self, index: int, u: float) -> casadi.SX:
        """The joint angles at ``u`` of segment ``index``, SX (1, dof) rad."""
        ratio = bspline.power_derivatives(bspline.BASIS @ self.ratio_control_points()[index:index + 4, :], u)[0]
        q_start = self.data_rows()[0]
        to_joints = np.ones((1, self.shape.dof)) if self.shape.ratio_columns == 1 else np.eye(self.shape.dof)
        return q_start + (ratio @ to_joints) * self.unit()

    def interior_positions(self) -> casadi.SX:
        """The free joint control points, SX (free, dof) rad."""
        q_start = self.data_rows()[0]
        free, dof = self.shape.free, self.shape.dof
        to_joints = np.ones((1, dof)) if self.shape.ratio_columns == 1 else np.eye(dof)
        return casadi.repmat(q_start, free, 1) + (self.ratios @ to_joints) * casadi.repmat(self.unit(), free, 1)


@dataclass(frozen=True)
class SegmentExpressions:
    """One segment's coefficients: ``time`` [c3, c2, c1] of t(u) (SX scalars, s) and ``ratio``
    (4, ratio_columns), rows u^3, u^2, u, 1 of rho(u)."""

    time: list
    ratio: casadi.SX

    def position(self, u: float):
        """The ratio at ``u``: SX (1, ratio_columns)."""
        return bspline.power_derivatives(self.ratio, u)[0]

    def derivatives(self, u: float):
        """Velocity, acceleration, jerk at ``u`` in ratio units (per unit of q_goal - q_start):
        each SX (1, ratio_columns)."""
        c3, c2, c1 = self.time
        t1, t2, t3 = 3 * c3 * u * u + 2 * c2 * u + c1, 6 * c3 * u + 2 * c2, 6 * c3
        return bspline.parametric_derivatives(t1, t2, t3, *bspline.power_derivatives(self.ratio, u)[1:])


@dataclass(frozen=True)
class ConstraintBlock:
    """Rows of the constraint vector g with their bounds.

    Attributes
    ----------
    name : what the rows constrain, e.g. "kinematic limits"
    rows : SX (m,), functions of the decision vector, the shape's data and ``parameters``
    bounds : (problem, margin) -> (lower (m,), upper (m,))
    time_orders : (m,) int, k where the row scales exactly as 1/c^k when every time control
        point is multiplied by c (velocity 1, acceleration 2, jerk 3), or None when it does not
        (a torque row: gravity does not scale with time)
    parameters : SX (extra,), problem data only this block needs (default none)
    values : problem -> (extra,) the values of ``parameters``
    static_rows : SX (m,) or None: for rows that are a part fixed under time scaling plus a part
        that scales as 1/c^2 (torque: gravity plus the inertial torque), the fixed part
    common_time_rows : (m,) int or None: per row, where every increment is equal (phase 1), the
        row of this block that imposes the same constraint: itself, an identical row, or -1 where
        the rows kept imply it (None: every row is its own)
    """

    name: str
    rows: casadi.SX
    bounds: Callable[[Problem, float], tuple[np.ndarray, np.ndarray]]
    time_orders: np.ndarray | None = None
    parameters: casadi.SX = field(default_factory=lambda: casadi.SX(0, 1))
    values: Callable[[Problem], np.ndarray] = lambda problem: np.zeros(0)
    static_rows: casadi.SX | None = None
    common_time_rows: np.ndarray | None = None


def sample_points(shape: NlpShape) -> list[list[tuple[float, tuple[int, ...]]]]:
    """Per segment, the sample u values and which derivatives (0 V, 1 A, 2 J) are imposed there.

    The jerk jumps at the knots, so it is imposed at both ends of every segment. Velocity and
    acceleration are continuous, so a knot is imposed once (as u = 0 of the later segment: a
    repeated row would make the active constraints linearly dependent), and not at the two
    ends of the motion, where both are zero by the clamping.
    """
    u = np.linspace(0.0, 1.0, shape.samples)
    return [[(float(value), (0, 1, 2) if 0 < i < len(u) - 1 or (i == 0 and segment > 0) else (2,))
             for i, value in enumerate(u)]
            for segment in range(shape.segments)]


def kinematic_limits(variables: SplineVariables) -> ConstraintBlock:
    """|V|, |A|, |J| <= (1 - margin) x limit at :func:`sample_points`, normalised by the limits.

    Rows: every velocity row, then every acceleration row, then every jerk row (sample-major
    within each). With shared ratios joint j's velocity is ``V_rho (q_goal_j - q_start_j)``,
    so one row per sample, scaled by ``max_j |q_goal_j - q_start_j| / limit_j``, is the same
    constraint as one row per joint; with ``per_joint`` (or ``joint_space``) there is one row per joint.

    Where every increment is equal t(u) is linear, so the jerk is constant on a segment (its rows
    there are identical: the one at u = 0 stands for all) and the acceleration linear (the knot
    rows imply the interior ones; at both ends of the motion it is zero): ``common_time_rows``.
    """
    shape = variables.shape
    q_start, q_goal, *limits = variables.data_rows()
    displacement = variables.unit()  # (1, dof): joint motion per unit of ratio
    if shape.ratio_columns > 1:
        scales = [displacement / limit for limit in limits]  # (1, dof) each
    else:
        scales = [casadi.mmax(casadi.fabs(displacement) / limit) for limit in limits]
    rows, common = ([], [], []), ([], [], [])  # per order: the rows, and the row index standing for each
    for segment, sampled in enumerate(sample_points(shape)):
        expressions = variables.segment(segment)
        for index, (u, orders) in enumerate(sampled):
            derivatives = expressions.derivatives(u)
            for order in orders:
                own = len(rows[order])
                common[order].append({0: own, 1: own if index == 0 else -1}.get(order, own - index))
                rows[order].append(derivatives[order] * scales[order])
    columns = [casadi.vec(casadi.vertcat(*r)) for r in rows]
    time_orders = np.concatenate([np.full(c.shape[0], order + 1) for order, c in enumerate(columns)])
    common_time_rows, offset = [], 0
    for order, stands in enumerate(common):  # rows are column-major: ratio column, then sample
        stands, count = np.array(stands, dtype=int), len(stands)
        for column in range(shape.ratio_columns):
            common_time_rows.append(np.where(stands < 0, -1, stands + offset + column * count))
        offset += count * shape.ratio_columns

    def bounds(problem: Problem, margin: float):
        return np.full(len(time_orders), margin - 1.0), np.full(len(time_orders), 1.0 - margin)

    return ConstraintBlock("kinematic limits", casadi.vertcat(*columns), bounds, time_orders,
                           common_time_rows=np.concatenate(common_time_rows))


def joint_range(variables: SplineVariables) -> ConstraintBlock:
    """The free joint control points inside the joint range (sufficient for the whole path by
    the convex-hull property); rows (free x dof), column-major."""
    free = variables.shape.free

    def bounds(problem: Problem, margin: float):
        limits = problem.robot.limits
        return np.repeat(limits.position_lower, free), np.repeat(limits.position_upper, free)

    return ConstraintBlock("joint range", casadi.vec(variables.interior_positions()), bounds)


#: the blocks of bspline-nlp, in the order of g
BLOCKS: tuple[Callable[[SplineVariables], ConstraintBlock], ...] = (kinematic_limits, joint_range)


@dataclass(frozen=True)
class Formulation:
    """The assembled NLP: minimise ``f`` over ``x`` subject to the blocks' rows ``g``.

    Attributes
    ----------
    variables : SplineVariables
    blocks : tuple of ConstraintBlock, in the order of g
    x, p, f, g : SX decision vector, parameters (the shape's data, then every block's
        parameters), objective (s) and constraint rows
    """

    variables: SplineVariables
    blocks: tuple[ConstraintBlock, ...]
    x: casadi.SX
    p: casadi.SX
    f: casadi.SX
    g: casadi.SX

    @classmethod
    def build(cls, shape: NlpShape, block_builders=BLOCKS) -> Formulation:
        """The formulation of ``shape`` with the blocks ``block_builders`` make; with a fixed path
        only the blocks whose rows depend on the times are kept."""
        variables = SplineVariables.of(shape)
        blocks = tuple(build(variables) for build in block_builders)
        if shape.fixed_path:
            blocks = tuple(block for block in blocks if casadi.depends_on(block.rows, variables.increments))
        p = casadi.vertcat(variables.data, variables.path_parameters, *(block.parameters for block in blocks))
        return cls(variables, blocks, variables.x, p, variables.duration(), casadi.vertcat(*(b.rows for b in blocks)))

    @property
    def shape(self) -> NlpShape:
        return self.variables.shape

    def common_time(self, reduced: bool = False) -> tuple[casadi.SX, casadi.SX, casadi.SX]:
        """Phase 1's (x, f, g): every increment equal to one variable ``step``; with ``reduced``
        only the rows :meth:`common_time_rows` keeps (the same feasible set)."""
        step = casadi.SX.sym("step")
        g = self.g[self.common_time_rows().tolist()] if reduced else self.g
        f, g = casadi.substitute([self.f, g], [self.variables.increments], [casadi.repmat(step, self.shape.increments, 1)])
        path = casadi.SX(0, 1) if self.shape.fixed_path else casadi.vec(self.variables.ratios)
        return casadi.vertcat(step, path), f, g

    @functools.cached_property
    def _common_time_map(self) -> np.ndarray:
        """(m,) int: per row of g, the row of g that imposes it in phase 1, or -1 (implied); built
        once per formulation (every plan of its shape asks for it)."""
        stands, start = [], 0
        for block in self.blocks:
            count = block.rows.shape[0]
            own = np.arange(count) if block.common_time_rows is None else block.common_time_rows
            stands.append(np.where(own < 0, -1, own + start))
            start += count
        return np.concatenate(stands) if stands else np.zeros(0, dtype=int)

    def common_time_rows(self) -> np.ndarray:
        """The rows of g (indices, ascending) that phase 1 needs: where every increment is equal the
        others repeat or are implied by them (:attr:`ConstraintBlock.common_time_rows`)."""
        stands = self._common_time_map
        return np.flatnonzero(stands == np.arange(len(stands)))

    def common_time_multipliers(self, lam: np.ndarray) -> np.ndarray:
        """Multipliers of every row of g from those of phase 1's reduced rows ``lam`` (kept,): each
        shared equally among the identical rows it stands for, 0 on implied rows."""
        stands = self._common_time_map
        kept = self.common_time_rows()
        position = np.full(len(stands), -1)
        position[kept] = np.arange(len(kept))
        owner = np.where(stands < 0, -1, position[np.maximum(stands, 0)])
        shares = np.bincount(owner[owner >= 0], minlength=len(kept))
        full = np.zeros(len(stands))
        full[owner >= 0] = (np.asarray(lam, dtype=float) / np.maximum(shares, 1))[owner[owner >= 0]]
        return full

    def parameters(self, problem: Problem, path: np.ndarray | None = None) -> np.ndarray:
        """The value of ``p`` for ``problem``; ``path`` (free, ratio_columns) the ratios of a fixed path."""
        data = [problem.q_start, problem.q_goal, problem.velocity, problem.acceleration, problem.jerk]
        fixed = [np.asarray(path, dtype=float).ravel(order="F")] if self.shape.fixed_path else []
        return np.concatenate(data + fixed + [block.values(problem) for block in self.blocks])

    def bounds(self, problem: Problem, margin: float) -> dict:
        """lbx, ubx, lbg, ubg of the free-time problem."""
        lower, upper = zip(*(block.bounds(problem, margin) for block in self.blocks))
        shape = self.shape
        ratio_count = shape.path_variables
        return {"lbx": np.concatenate([np.full(shape.increments, MIN_INCREMENT_S), np.full(ratio_count, -np.inf)]),
                "ubx": np.full(shape.variables, np.inf),
                "lbg": np.concatenate(lower), "ubg": np.concatenate(upper)}

    @property
    def static(self) -> casadi.SX:
        """The blocks' ``static_rows``, stacked in block order (empty when none has them)."""
        return casadi.vertcat(casadi.SX(0, 1), *(b.static_rows for b in self.blocks if b.static_rows is not None))

    def time_scale(self, g: np.ndarray, margin: float, static: np.ndarray | None = None) -> float:
        """The factor c on every increment that puts the time-scalable rows of ``g`` (evaluated at
        some x) exactly on their limit (1 - margin): c = max_k (|g_k| / (1 - margin))^(1 /
        order_k) over the rows with ``time_orders``, and for blocks with ``static_rows`` (their
        values at x in ``static``, stacked as :attr:`static`) the closed form of
        :func:`methods.torque_scaling.torque_time_scale`. Rows of other blocks are left out."""
        start, stacked, factor = 0, 0, 0.0
        for block in self.blocks:
            count = block.rows.shape[0]
            if block.time_orders is not None and count:
                part = np.abs(g[start:start + count]) / (1.0 - margin)
                factor = max(factor, float(np.max(part ** (1.0 / block.time_orders))))
            if block.static_rows is not None and count and static is not None:
                fixed = static[stacked:stacked + count, None]
                factor = max(factor, float(torque_time_scale(fixed, g[start:start + count, None] - fixed,
                                                             np.array([1.0 - margin]))))
                stacked += count
            start += count
        return factor if np.isfinite(factor) and factor > 0 else 1.0
