"""The collision model and its signed distances, against Drake's SceneGraph on the same geometry."""

from __future__ import annotations

import numpy as np
import pytest

import robots
from robots.clearance import NEAR_M, Clearance
from robots.collision import read_collision_model
from robots.drake_scene import build_scene
from robots.geometry import Box, Obstacles, Sphere, segment_box, segment_box_depth
from robots.transforms import from_xyz_rpy
from robots.urdf_reader import UrdfError


@pytest.fixture(scope="module")
def panda():
    return robots.load("panda")


def scene_obstacles():
    return (Box([0.6, 0.8, 0.05], from_xyz_rpy([0.5, 0.0, 0.3], [0.1, 0.2, 0.3]), "table"),
            Sphere(0.1, [0.4, 0.3, 0.6], "ball"),
            Box([0.1, 0.1, 1.0], from_xyz_rpy([0.3, -0.3, 0.5], [0.0, 0.0, 0.5]), "pillar"),
            Sphere(0.05, [-0.2, 0.1, 0.9], "small"))


def configurations(robot, n, seed):
    return np.random.default_rng(seed).uniform(robot.limits.position_lower, robot.limits.position_upper,
                                                (n, robot.dof))


def test_the_panda_model_is_capsules_on_the_arm_hand_and_closed_fingers(panda):
    model = panda.collision
    assert len(model) == 13
    on_link7 = [name for name, link in zip(model.names, model.links) if link == 7]
    assert on_link7 == ["panda_link7/0", "panda_link7/1", "panda_hand/0", "panda_leftfinger/0",
                        "panda_rightfinger/0"]
    hand = model.names.index("panda_hand/0")
    # the hand's capsule: 0.15 m long across the flange, 0.107 + 0.03 m out along link 7's z
    assert np.linalg.norm(model.b[hand] - model.a[hand]) == pytest.approx(0.15)
    assert model.a[hand][2] == pytest.approx(0.137) and model.radius[hand] == 0.05
    assert robots.load("ur5").collision is None and robots.load("aubo_i5").collision is None


def test_a_collision_urdf_with_other_shapes_or_other_kinematics_is_refused(panda):
    text = open(panda.collision.source, encoding="utf-8").read()
    assert len(read_collision_model(text, panda.chain, "x.urdf")) == 13
    link1 = '<link name="panda_link1">'
    box = link1 + '<collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>'
    with pytest.raises(UrdfError, match="panda_link1.*<box>.*capsules.*spheres only"):
        read_collision_model(text.replace(link1, box, 1), panda.chain, "x.urdf")
    bare = link1 + '<collision><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision>'
    with pytest.raises(UrdfError, match="needs a <sphere> of its radius on each end"):
        read_collision_model(text.replace(link1, bare, 1), panda.chain, "x.urdf")
    moved = text.replace('<origin rpy="0 0 0" xyz="0 0 0.333"/>', '<origin rpy="0 0 0" xyz="0 0 0.3"/>', 1)
    with pytest.raises(UrdfError, match="panda_joint1.*another origin or axis"):
        read_collision_model(moved, panda.chain, "moved.urdf")


def test_distances_to_spheres_equal_drakes_to_1e_9_m(panda):
    """Drake computes every sphere pair exactly, so the two must agree to rounding."""
    obstacles = scene_obstacles()
    scene = build_scene(panda, obstacles)
    packed = Obstacles(obstacles)
    spheres = [k for k, item in enumerate(obstacles) if isinstance(item, Sphere)]
    for q in configurations(panda, 40, seed=1):
        a, b = panda.collision.segments(panda.chain, q[None])
        mine = packed.distances(a, b, panda.collision.radius)[0][:, np.argsort(packed.order)]
        drake = scene.signed_distances(q)
        np.testing.assert_allclose(mine[:, spheres], drake[:, spheres], rtol=0, atol=1e-9)


def test_distances_to_boxes_equal_the_minimum_of_drakes_exact_point_query(panda):
    """For capsule-box pairs Drake's pair query falls back to FCL's GJK/EPA (off by up to 7e-4 m),
    so the reference is Drake's exact point-to-box query (``ComputeSignedDistanceToPoint``)
    minimised along the segment; the pair query is checked to its own accuracy."""
    from scipy.optimize import minimize_scalar

    obstacles = scene_obstacles()
    scene = build_scene(panda, obstacles)
    packed = Obstacles(obstacles)
    boxes = [k for k, item in enumerate(obstacles) if isinstance(item, Box)]
    checked = penetrating = 0
    for q in configurations(panda, 25, seed=2):
        a, b = panda.collision.segments(panda.chain, q[None])
        mine = packed.distances(a, b, panda.collision.radius)[0][:, np.argsort(packed.order)]
        drake_pairs = scene.signed_distances(q)
        query = scene.query()
        for c in range(len(panda.collision)):
            for k in boxes:
                def point_distance(s, c=c, k=k):
                    point = a[0, c] + s * (b[0, c] - a[0, c])
                    found = query.ComputeSignedDistanceToPoint(point)
                    return next(d.distance for d in found if d.id_G == scene.obstacle_ids[k])
                if drake_pairs[c, k] > 1e-3:  # apart: the minimum over the segment is the distance
                    best = minimize_scalar(point_distance, bounds=(0.0, 1.0), method="bounded",
                                           options={"xatol": 1e-12})
                    reference = min(best.fun, point_distance(0.0), point_distance(1.0)) - panda.collision.radius[c]
                    assert mine[c, k] == pytest.approx(reference, abs=1e-9)
                    assert mine[c, k] <= drake_pairs[c, k] + 1e-9  # FCL's answer is a distance it attained
                    assert drake_pairs[c, k] - mine[c, k] < 1e-3  # GJK's error: 6.8e-4 m seen on 1506 pairs
                    checked += 1
                elif drake_pairs[c, k] < -1e-3:
                    assert mine[c, k] == pytest.approx(drake_pairs[c, k], abs=2e-6)  # EPA's accuracy
                    penetrating += 1
    assert checked > 100 and penetrating > 3


def test_the_penetration_depth_is_the_smallest_separating_overlap():
    """-distance of a segment through a box: no direction separates them with less overlap."""
    rng = np.random.default_rng(3)
    half = np.array([0.2, 0.15, 0.1])
    directions = rng.normal(size=(20000, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    for _ in range(20):
        a, b = rng.uniform(-0.25, 0.25, (2, 3))
        distance = segment_box(a[None], b[None], half)[0]
        if distance > 0:
            continue
        depth = segment_box_depth(a[None], b[None], half)[0]
        def overlap(n):
            n = np.atleast_2d(n) / np.linalg.norm(np.atleast_2d(n), axis=1, keepdims=True)
            return np.abs(n) @ half + 0.5 * np.abs(n @ (b - a)) - np.abs(n @ (0.5 * (a + b)))

        sampled = overlap(directions)
        assert depth == pytest.approx(-distance) and depth <= sampled.min() + 1e-12
        # ... and it is attained: along a face normal of box + segment (a box axis or axis x (b - a))
        candidates = np.vstack([np.eye(3), np.cross(np.eye(3), b - a)])
        assert depth == pytest.approx(overlap(candidates).min(), abs=1e-12)


def test_the_culled_distances_are_exact_near_the_obstacles_and_lower_bounds_elsewhere(panda):
    obstacles = scene_obstacles()
    clearance = Clearance(panda, obstacles)
    q = configurations(panda, 200, seed=4)
    distance, nearest = clearance.distances(q)
    a, b = panda.collision.segments(panda.chain, q)
    exact = clearance.obstacles.distances(a, b, panda.collision.radius)
    smallest = exact.min(axis=-1)
    near = smallest <= NEAR_M
    np.testing.assert_allclose(distance[near], smallest[near], rtol=0, atol=1e-12)
    assert np.all(distance <= smallest + 1e-12)
    np.testing.assert_array_equal(clearance.minimum(q)[smallest.min(1) <= NEAR_M],
                                  smallest.min(1)[smallest.min(1) <= NEAR_M])


def _line(q0, q1, duration):
    """A quintic rest-to-rest motion along the joint line: (q, qd, qdd) at t, and a qddd bound."""
    d = q1 - q0

    def evaluate(t):
        s = t / duration
        shape = np.stack([10 * s**3 - 15 * s**4 + 6 * s**5, (30 * s**2 - 60 * s**3 + 30 * s**4) / duration,
                          (60 * s - 180 * s**2 + 120 * s**3) / duration**2])
        return shape[:, :, None] * d + np.array([1.0, 0.0, 0.0])[:, None, None] * q0

    return evaluate, 60 * np.abs(d) / duration**3


def test_certify_bounds_the_clearance_between_samples(panda):
    clearance = Clearance(panda, scene_obstacles())
    q0 = np.array([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.78])
    q1 = np.array([1.5, 0.3, 0.2, -1.5, 0.3, 2.0, 0.5])
    evaluate, third = _line(q0, q1, 1.0)
    t = np.linspace(0.0, 1.0, 1001)
    result = clearance.certify(t, evaluate(t), evaluate, third, tolerance=1e-4, relative_tolerance=0.0,
                               resolution=1e-9, stride=16)
    dense = np.linspace(0.0, 1.0, 200001)
    dense_minimum = min(clearance.minimum(evaluate(part)[0]).min() for part in np.array_split(dense, 20))
    # both minima are attained, so above the true one; the bound is below it, by at most 1e-4
    assert result.lower_bound <= min(dense_minimum, result.minimum)
    assert result.minimum - result.lower_bound <= 1e-4
    assert abs(result.minimum - dense_minimum) <= 1e-4
    assert result.samples < len(t)  # the stride and the bound spare most samples
