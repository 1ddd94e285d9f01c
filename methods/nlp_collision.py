"""The collision block of bspline-nlp: clearance to the obstacles at sample points of the path.

At ``samples`` values of u per segment (u = 0 included, so every knot) the joint angles q(u) go
through the robot's forward kinematics in CasADi, and every moving capsule of the collision model
is covered by balls (k + 1 balls from one end of its segment to the other, L / k apart, of
radius sqrt(r^2 + (L / 2k)^2), contain a capsule of length L and radius r; k is the least with
L / 2k <= r / COVER, so a ball's radius exceeds r by at most 3 %); each row is one ball's smallest signed distance to the obstacles, >=
``clearance_m``. A ball's distance is a lower bound of its capsule's, so a row that holds keeps
the capsule at least that far at that sample. Box distances are the box's signed distance
function at the ball's centre, sphere distances centre to centre, both with the square root
smoothed (sqrt(x^2 + EPS^2) - EPS, never above the true distance). The obstacles are
parameters, so one build serves every scene with as many boxes and spheres. Capsules no joint
moves (the Panda's base and its first link, symmetric about joint 1) have no rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi
import numpy as np

from methods.nlp_formulation import ConstraintBlock, SplineVariables
from methods.problem import Problem
from robots.geometry import Obstacles

#: smoothing of the square roots (a zero-distance gradient), m
EPS = 1e-5
#: the covering balls of a capsule of radius r are at most 2 r / COVER apart
COVER = 4.0


@dataclass(frozen=True)
class CollisionSpec:
    """What the collision block depends on, hashable (so part of the NLP's cache key).

    Attributes
    ----------
    origins : per joint the 16 entries of its (4, 4) origin, row-major
    axes : per joint its (3,) axis
    balls : per covering ball (link index 1..dof, centre x, y, z in that link's frame, radius)
    boxes, spheres : obstacle counts
    samples : sample points per segment (u = 0, 1/samples, ...)
    clearance_m : the clearance every row keeps, m
    """

    origins: tuple
    axes: tuple
    balls: tuple
    boxes: int
    spheres: int
    samples: int
    clearance_m: float

    @classmethod
    def of(cls, problem: Problem, samples: int, clearance_m: float) -> CollisionSpec:
        chain, model = problem.robot.chain, problem.robot.collision
        lever = problem.clearance.lever
        balls = []
        for c in range(len(model)):
            if not np.any(lever[c] > 0):
                continue  # no joint moves it
            a, b, r = model.a[c], model.b[c], float(model.radius[c])
            length = float(np.linalg.norm(b - a))
            count = int(np.ceil(length * COVER / (2 * r)))  # spans between the balls
            radius = float(np.hypot(r, length / (2 * count))) if count else r
            for k in range(count + 1):
                centre = a + k / max(count, 1) * (b - a)
                balls.append((int(model.links[c]), *map(float, centre), radius))
        packed = problem.clearance.obstacles
        return cls(tuple(tuple(map(float, joint.origin.ravel())) for joint in chain.joints),
                   tuple(tuple(map(float, joint.axis)) for joint in chain.joints), tuple(balls),
                   packed.boxes, len(packed) - packed.boxes, samples, float(clearance_m))


def obstacle_values(problem: Problem) -> np.ndarray:
    """The collision block's parameter values: per box R^T (9), R^T c (3), half sides (3); per
    sphere centre (3) and radius (1), in ``robots.geometry.Obstacles`` order (boxes first)."""
    packed = problem.clearance.obstacles if problem.clearance is not None else Obstacles(())
    boxes = [np.concatenate([packed._box_rotation_t[k].ravel(), packed._box_offset[k], packed._box_half[k]])
             for k in range(packed.boxes)]
    spheres = [np.concatenate([packed._sphere_center[k], [packed._sphere_radius[k]]])
               for k in range(len(packed) - packed.boxes)]
    return np.concatenate(boxes + spheres) if boxes or spheres else np.zeros(0)


def collision_block(variables: SplineVariables, spec: CollisionSpec) -> ConstraintBlock:
    """The rows (segments x samples x balls) of the smallest ball-obstacle distances, >= clearance."""
    data = casadi.SX.sym("obstacles", 15 * spec.boxes + 4 * spec.spheres)
    boxes = [data[15 * k:15 * (k + 1)] for k in range(spec.boxes)]
    spheres = [data[15 * spec.boxes + 4 * k:15 * spec.boxes + 4 * (k + 1)] for k in range(spec.spheres)]
    rows = []
    for segment in range(variables.shape.segments):
        for u in np.arange(spec.samples) / spec.samples:
            frames = _frames(spec, variables.positions(segment, float(u)))
            for link, x, y, z, radius in spec.balls:
                rotation, origin = frames[link - 1]
                centre = casadi.mtimes(rotation, casadi.DM([x, y, z])) + origin
                gaps = [_box_distance(centre, box) for box in boxes]
                gaps += [_norm(centre - sphere[:3]) - sphere[3] for sphere in spheres]
                rows.append(_smallest(gaps) - radius)
    rows = casadi.vertcat(*rows)

    def bounds(problem: Problem, margin: float):
        return np.full(rows.shape[0], spec.clearance_m), np.full(rows.shape[0], np.inf)

    return ConstraintBlock("collision", rows, bounds, None, data, obstacle_values)


def _frames(spec: CollisionSpec, q: casadi.SX) -> list:
    """Each link's (rotation SX (3, 3), origin SX (3, 1)) in the base frame at joint angles q (1, dof)."""
    frames, rotation, origin = [], casadi.SX.eye(3), casadi.SX.zeros(3, 1)
    for j, (entries, axis) in enumerate(zip(spec.origins, spec.axes)):
        fixed = np.array(entries).reshape(4, 4)
        K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        turn = casadi.DM.eye(3) + casadi.sin(q[j]) * casadi.DM(K) + (1 - casadi.cos(q[j])) * casadi.DM(K @ K)
        origin = origin + casadi.mtimes(rotation, casadi.DM(fixed[:3, 3]))
        rotation = casadi.mtimes(rotation, casadi.mtimes(casadi.DM(fixed[:3, :3]), turn))
        frames.append((rotation, origin))
    return frames


def _box_distance(point: casadi.SX, box: casadi.SX) -> casadi.SX:
    """Signed distance of ``point`` (3, 1) to the box whose data is R^T, R^T c, half (15,)."""
    local = casadi.reshape(box[:9], 3, 3).T @ point - box[9:12]
    excess = casadi.fabs(local) - box[12:15]
    outside = _norm(casadi.fmax(excess, 0))
    return outside + casadi.fmin(casadi.fmax(casadi.fmax(excess[0], excess[1]), excess[2]), 0)


def _norm(v: casadi.SX) -> casadi.SX:
    return casadi.sqrt(casadi.sumsqr(v) + EPS**2) - EPS


def _smallest(values: list) -> casadi.SX:
    smallest = values[0]
    for value in values[1:]:
        smallest = casadi.fmin(smallest, value)
    return smallest
