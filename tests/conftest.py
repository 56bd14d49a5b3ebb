"""Shared small worlds for the tests: real worlds, built small so the suite stays fast."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")

import pytest  # noqa: E402
import yaml  # noqa: E402
from hypothesis import settings  # noqa: E402

from scenarios.blas_threads import single_threaded_blas  # noqa: E402
from sim.world.biome import resolve_biome_path  # noqa: E402
from sim.world.route import RouteSpec, Segment  # noqa: E402
from sim.world.terrain import TerrainSpec  # noqa: E402
from sim.world.world import World, WorldSpec  # noqa: E402

single_threaded_blas()  # as the command line runs, so the tests time and compute what users get


def _share_the_cores_among_workers() -> None:
    """Under pytest-xdist, torch's pool gets this worker's share of the cores: two workers with a thread per core
    each oversubscribe the machine, and torch's spinning threads then took twice as long (a trainer test beside a
    calibration test: 15.6 s with two threads each, 8.0 s with one, on 2 cores)."""
    workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if workers > 1:
        import torch

        torch.set_num_threads(max(1, (os.cpu_count() or 1) // workers))


_share_the_cores_among_workers()
# make test draws the same fuzzed inputs every run, so CI cannot pass or fail by the luck of the draw; make fuzz
# (HYPOTHESIS_PROFILE=explore) draws new ones each run to find what the fixed draw misses.
settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
SMALL_TERRAIN = TerrainSpec(corridor_m=70.0)


@pytest.fixture(scope="session")
def small_world() -> World:
    """Forest then hill, 150 m each, narrow corridor."""
    route = RouteSpec(segments=(Segment("forest", 150.0), Segment("hill", 150.0)))
    return World(WorldSpec(route=route, terrain=SMALL_TERRAIN, texture_px=64, seed=3))


@pytest.fixture(scope="session")
def flat_world(tmp_path_factory) -> World:
    """A dead-flat, empty biome: ground at one height, no objects, grass with no height to speak of."""
    raw = yaml.safe_load(resolve_biome_path("forest").read_text())
    raw["name"] = "flat"
    raw["terrain"].update(roll_amplitude_m=1e-6, hill_amplitude_m=0.0, bumps_amplitude_m=0.0, banks_per_km=0.0)
    raw["grass"].update(short_height_m=1e-4, tall_height_m=1e-4)
    for kind in ("trees", "bushes", "rocks", "logs"):
        raw[kind]["density_per_ha"] = 0.0
    path = tmp_path_factory.mktemp("biomes") / "flat.yaml"
    path.write_text(yaml.safe_dump(raw))
    route = RouteSpec(segments=(Segment(str(path), 120.0),))
    return World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=150.0), texture_px=32, seed=1))


LONGEST_FIRST = ("test_regression_gate.py", "test_run_scenario.py", "test_label_worker.py", "test_labels.py",
                 "test_ros_bag.py")
"""The longest modules, collected first: ``make test`` runs two workers (pytest-xdist, one module at a time
each), and a long module started last would run on alone."""


def pytest_collection_modifyitems(items: list) -> None:
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(LONGEST_FIRST)))  # stable: the rest keep their order
