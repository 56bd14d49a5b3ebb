"""Each (biome, sequence) draws its own sun and cloud cover from the biome's ranges: the same draw in every
route, another for another sequence, the biome's own sky where the ranges are zero; a scenario's sequence
reaches the world the drive starts in."""

from __future__ import annotations

import pytest

from scenarios.schema import load_scenario
from scenarios.world_setup import world_for
from sim.world.biome import load_biome
from sim.world.lighting import load_preset, sequence_sky

FOREST = load_biome("forest")
VARIED = FOREST.model_copy(update={"sequences": FOREST.sequences.model_copy(update={
    "sun_azimuth_offset_deg": (-60.0, 60.0), "sun_elevation_offset_deg": (-20.0, 10.0), "cloud_cover": (0.0, 1.0)})})


def test_zero_ranges_keep_the_biomes_sky():
    still = FOREST.model_copy(update={"sequences": FOREST.sequences.model_copy(update={
        "sun_azimuth_offset_deg": (0.0, 0.0), "sun_elevation_offset_deg": (0.0, 0.0), "cloud_cover": (0.0, 0.0)})})
    assert sequence_sky(still, 1) is still.sky and sequence_sky(still, 7) is still.sky


def test_a_sequence_draws_its_own_light_within_the_ranges_the_same_every_time():
    one, two = sequence_sky(VARIED, 1), sequence_sky(VARIED, 2)
    assert one == sequence_sky(VARIED, 1) and one != two
    for sky in (one, two):
        assert abs(sky.sun_azimuth_deg - FOREST.sky.sun_azimuth_deg) <= 60.0
        assert FOREST.sky.sun_elevation_deg - 20.0 <= sky.sun_elevation_deg <= FOREST.sky.sun_elevation_deg + 10.0


def test_full_cloud_cover_is_the_overcast_preset():
    overcast = VARIED.model_copy(update={"sequences": VARIED.sequences.model_copy(update={
        "sun_azimuth_offset_deg": (0.0, 0.0), "sun_elevation_offset_deg": (0.0, 0.0), "cloud_cover": (1.0, 1.0)})})
    assert sequence_sky(overcast, 3).sun_color == pytest.approx(tuple(load_preset("overcast")["sun_color"]))


def test_the_scenarios_sequence_reaches_the_world(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: s\nroute: [{biome: forest, sequence: 2, length_m: 200}]\n"
                    "evaluation: [{start_s: 0, end_s: 10}]\n")
    world = world_for(load_scenario(path))
    assert world.spec.route.segments[0].sequence == 2 and world.start_sky == sequence_sky(FOREST, 2)
