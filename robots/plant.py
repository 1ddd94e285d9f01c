"""A Drake MultibodyPlant from URDF text (pydrake is imported only when a plant is built)."""

from __future__ import annotations


#: name of the payload's body in a plant built with one
PAYLOAD_BODY = "payload"


def build_plant(urdf: str, base_link: str, payload=None, flange_link: str | None = None):
    """A new, finalized, continuous-time MultibodyPlant with ``base_link`` welded to the world.

    Parameters
    ----------
    urdf : str, a URDF document with one model
    base_link : name of the link to weld to the world frame at identity (a link named
        ``world`` is Drake's world already)
    payload : robots.Inertial in the flange frame, or None: then a rigid body
        :data:`PAYLOAD_BODY` with these mass properties is welded to ``flange_link``'s frame
    flange_link : the frame the payload is welded to (needed with a payload)

    Returns
    -------
    pydrake.multibody.plant.MultibodyPlant (float)
    """
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import RotationalInertia, SpatialInertia

    plant = MultibodyPlant(time_step=0.0)
    (model,) = Parser(plant).AddModelsFromString(urdf, "urdf")
    if base_link != "world":
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_link))
    if payload is not None:
        I = payload.inertia
        about_com = RotationalInertia(I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])
        body = plant.AddRigidBody(PAYLOAD_BODY, model, SpatialInertia.MakeFromCentralInertia(
            payload.mass, payload.com, about_com))
        plant.WeldFrames(plant.GetFrameByName(flange_link), body.body_frame())
    plant.Finalize()
    return plant
