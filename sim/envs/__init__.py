"""Gymnasium environments over the simulator; importing ``sim`` registers them."""

from gymnasium.envs.registration import register, registry

ENV_IDS = ("AlterSim/OffroadDrive-v0",)

if ENV_IDS[0] not in registry:
    register(id=ENV_IDS[0], entry_point="sim.envs.offroad_drive:OffroadDriveEnv")
