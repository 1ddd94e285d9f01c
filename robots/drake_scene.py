"""The robot's collision model and the obstacles in a Drake diagram (MultibodyPlant + SceneGraph).

Each capsule is registered on the plant body of its chain link as a Drake ``Capsule`` (a sphere
for a zero-length one), each obstacle on the world body; collisions among the robot's own
geometries are filtered out (self-collision is not modelled), so every signed-distance pair
SceneGraph reports is a capsule against an obstacle. pydrake is imported only when a scene is
built.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robots.geometry import Box, Sphere


@dataclass
class DrakeScene:
    """A built diagram and what queries need.

    Attributes
    ----------
    diagram, plant, scene_graph : the Drake systems (the plant finalized, float)
    context : the diagram's context; :meth:`set_positions` and :meth:`query` use it
    capsule_ids, obstacle_ids : GeometryId of each capsule (model order) and obstacle (user order)
    """

    diagram: object
    plant: object
    scene_graph: object
    context: object
    capsule_ids: list
    obstacle_ids: list

    @property
    def plant_context(self):
        return self.plant.GetMyMutableContextFromRoot(self.context)

    def set_positions(self, q) -> None:
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))

    def query(self):
        """SceneGraph's QueryObject at the current positions."""
        return self.scene_graph.get_query_output_port().Eval(self.scene_graph.GetMyContextFromRoot(self.context))

    def signed_distances(self, q) -> np.ndarray:
        """(C, K) m: SceneGraph's signed distance of every capsule to every obstacle at ``q``."""
        self.set_positions(q)
        query = self.query()
        return np.array([[query.ComputeSignedDistancePairClosestPoints(c, o).distance for o in self.obstacle_ids]
                         for c in self.capsule_ids])


def build_scene(robot, obstacles) -> DrakeScene:
    """The diagram of ``robot`` (which must have a collision model) among ``obstacles``.

    Parameters
    ----------
    robot : Robot with ``collision``
    obstacles : iterable of Box and Sphere (base frame)
    """
    from pydrake.geometry import Box as DrakeBox, Capsule, CollisionFilterDeclaration, GeometrySet
    from pydrake.geometry import Sphere as DrakeSphere
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, CoulombFriction
    from pydrake.systems.framework import DiagramBuilder

    if robot.collision is None:
        raise ValueError(f"robot {robot.name!r} has no collision model")
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    Parser(plant).AddModelsFromString(robot.urdf(), "urdf")
    chain = robot.chain
    if chain.base_link != "world":
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(chain.base_link))
    friction = CoulombFriction(0.0, 0.0)
    model = robot.collision
    capsule_ids = []
    for c, name in enumerate(model.names):
        body = plant.GetBodyByName(chain.link_names[model.links[c]])
        a, b, radius = model.a[c], model.b[c], float(model.radius[c])
        length = float(np.linalg.norm(b - a))
        if length > 0:
            pose = RigidTransform(RotationMatrix.MakeFromOneVector((b - a) / length, 2), (a + b) / 2)
            shape = Capsule(radius, length)
        else:
            pose, shape = RigidTransform(a), DrakeSphere(radius)
        capsule_ids.append(plant.RegisterCollisionGeometry(body, pose, shape, name, friction))
    obstacle_ids = []
    for k, obstacle in enumerate(obstacles):
        if isinstance(obstacle, Box):
            pose, shape = RigidTransform(obstacle.pose), DrakeBox(*obstacle.size)
        elif isinstance(obstacle, Sphere):
            pose, shape = RigidTransform(obstacle.center), DrakeSphere(obstacle.radius)
        else:
            raise ValueError(f"obstacle {k + 1}: expected Box or Sphere, got {type(obstacle).__name__}")
        obstacle_ids.append(plant.RegisterCollisionGeometry(plant.world_body(), pose, shape,
                                                            f"obstacle-{k}-{obstacle.name}", friction))
    plant.Finalize()
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(GeometrySet(capsule_ids)))
    diagram = builder.Build()
    return DrakeScene(diagram, plant, scene_graph, diagram.CreateDefaultContext(), capsule_ids, obstacle_ids)
