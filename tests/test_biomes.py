"""Every bundled biome builds a world that drives and renders, and each looks unlike every other."""

from __future__ import annotations

import itertools

import numpy as np

from sim.drive import Drive, DriveSpec
from sim.sensors.camera import CameraSpec
from sim.world.biome import bundled_biomes
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec


def _look(biome: str) -> np.ndarray:
    """Mean colour of the ground half and of the upper half of one 96x72 frame at the start of the trail, through
    the bare framebuffer (a camera's white balance pulls every scene towards grey)."""
    world = World(WorldSpec(route=RouteSpec(segments=(Segment(biome, 80.0),)), terrain=TerrainSpec(corridor_m=60.0),
                            texture_px=64, seed=1))
    drive = Drive(world, DriveSpec(camera=CameraSpec.for_output(96, 72, "ideal"), lidar=None, truth=False))
    try:
        image = drive.observe_now()[1].frame.image.astype(np.float32)
    finally:
        drive.close()
    return np.concatenate([image[36:].mean((0, 1)), image[:36].mean((0, 1))])


def test_every_bundled_biome_renders_and_differs_from_the_others():
    names = bundled_biomes()
    assert {"forest", "hill", "desert", "snow", "wetland"} <= set(names)
    looks = {b: _look(b) for b in names}
    for a, b in itertools.combinations(names, 2):
        assert np.abs(looks[a] - looks[b]).max() > 20, (a, b)  # some channel differs by > 20 of 255
