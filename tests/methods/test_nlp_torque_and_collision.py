"""bspline-nlp's formulation with both extra blocks: torque limits and obstacles together."""

from __future__ import annotations

import numpy as np

from bench.judge.verdict import judge
from methods import Problem
from methods.nlp_options import BsplineNlpOptions
from methods.nlp_phases import cached_solvers
from methods.nlp_collision import CollisionSpec
from methods.nlp_formulation import NlpShape
from methods.polynomial import QuinticPlanner


def _with_torque(pillar) -> Problem:
    limits = 0.9 * np.asarray(pillar.robot.limits.torque)
    return Problem(pillar.robot, pillar.q_start, pillar.q_goal, torque=limits, payload={"mass": 1.0},
                   obstacles=pillar.obstacles)


def test_the_nlp_takes_the_torque_and_the_collision_block_together(pillar):
    problem = _with_torque(pillar)
    options = BsplineNlpOptions(segments=4, samples=3, collision_samples=1, torque_samples=2)
    spec = CollisionSpec.of(problem, options.collision_samples, options.clearance_m)
    shape = NlpShape(problem.dof, 4, 3, False, joint_space=True, extra=(spec,))
    solvers, _ = cached_solvers(shape, problem, options)
    form = solvers.formulation
    assert [block.name for block in form.blocks] == ["kinematic limits", "joint range", "collision", "torque limits"]
    x = np.concatenate([np.full(shape.increments, 0.2), np.tile(problem.displacement, (shape.free, 1)).ravel(order="F")
                        * np.repeat(np.linspace(0.25, 0.75, shape.free), problem.dof)])
    g, static = (np.asarray(value).ravel() for value in solvers.constraints(x, form.parameters(problem)))
    assert np.all(np.isfinite(g))
    assert static.size == form.blocks[3].rows.shape[0] == 3 * problem.dof  # a knot once, not the ends
    # the straight line runs through the pillar: some collision row is below its clearance
    start = sum(block.rows.shape[0] for block in form.blocks[:2])
    collision = g[start:start + form.blocks[2].rows.shape[0]]
    assert collision.min() < options.clearance_m


def test_the_judge_checks_torque_and_collision_together(pillar):
    problem = _with_torque(pillar)
    verdict = judge(problem, QuinticPlanner().plan(problem).trajectory)
    assert "torque" in verdict.max_ratio
    assert "collision" in verdict.violated and verdict.min_clearance_m < 0
