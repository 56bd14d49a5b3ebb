"""Near-to-far labels on real simulated drives, scored against truth (issue 3's measured requirements)."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.label_figure import label_drive
from sim.world.route import RouteSpec, Segment
from sim.world.world import World, WorldSpec
from tests.conftest import SMALL_TERRAIN

# Label mIoU beyond 10 m required by the issue: 0.60 on both biomes (measured on this drive: forest 0.739,
# hill 0.662 with the singular-value planarity; 0.642 / 0.526 with the covariance eigenvalues).
MIN_MIOU = {"forest": 0.60, "hill": 0.60}


@pytest.fixture(scope="module", params=["forest", "hill"])
def labelled(request):
    world = World(WorldSpec(route=RouteSpec(segments=(Segment(request.param, 450.0),)), terrain=SMALL_TERRAIN,
                            texture_px=64, seed=3))
    return request.param, label_drive(world, 22.0, keep=1)


def test_near_to_far_labels_reach_further_than_lidar_only(labelled):
    _, r = labelled
    n2f, lidar = r["near_to_far"].coverage(), r["lidar_only"].coverage()
    assert n2f["10-30m"] > 0.9
    for far in ("30-60m", "60-100m"):
        assert n2f[far] > 2 * lidar[far] and n2f[far] - lidar[far] > 0.25, (far, n2f, lidar)


def test_label_miou_against_truth_beyond_10_m(labelled):
    biome, r = labelled
    iou = r["near_to_far"].iou()
    assert r["near_to_far"].miou() >= MIN_MIOU[biome], iou
    assert r["near_to_far"].miou() > r["lidar_only"].miou()
    assert np.all(np.isfinite(iou))


def test_labels_only_in_the_top_half_and_within_range(labelled):
    _, r = labelled
    image, label, truth, _, _ = r["examples"][0]
    h = image.image.shape[0]
    assert label.cost.shape == (h // 2, image.image.shape[1])
    labelled_depth = label.depth_m[label.mask]
    assert labelled_depth.max() <= 100.0 + 1.0
    assert np.nanmin(label.cost) >= 0.0 and np.nanmax(label.cost) <= 10.0
