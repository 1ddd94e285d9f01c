"""A Drake MultibodyPlant from URDF text (pydrake is imported only when a plant is built)."""

from __future__ import annotations


def build_plant(urdf: str, base_link: str):
    """A new, finalized, continuous-time MultibodyPlant with ``base_link`` welded to the world.

    Parameters
    ----------
    urdf : str, a URDF document with one model
    base_link : name of the link to weld to the world frame at identity (a link named
        ``world`` is Drake's world already)

    Returns
    -------
    pydrake.multibody.plant.MultibodyPlant (float)
    """
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    plant = MultibodyPlant(time_step=0.0)
    Parser(plant).AddModelsFromString(urdf, "urdf")
    if base_link != "world":
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_link))
    plant.Finalize()
    return plant
