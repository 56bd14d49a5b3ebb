"""The voxel map, features and cost on synthetic point clouds (small, exact inputs)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from alter.config import CostConfig, FeatureConfig, MapConfig
from alter.cost import object_height_of_objects, voxel_cost
from alter.features import (
    compute_features,
    conv,
    estimate_ground,
    gaussian_kernel,
    planarity_from_cov,
    symmetric_eigenvalues,
)
from alter.voxel_map import VoxelMap, pack, unpack


def test_pack_roundtrip():
    idx = np.array([[0, 0, 0], [-5, 7, -3], [100_000, -200_000, 40]])
    assert np.array_equal(unpack(pack(idx)), idx)


def test_statistics_match_numpy():
    rng = np.random.default_rng(0)
    vm = VoxelMap(MapConfig())
    pts = rng.uniform([0.0, 0.0, 0.0], [0.25, 0.25, 0.25], (500, 3)) + [2.0, 3.0, 0.0]
    vm.insert(pts[:300], 1.0)
    vm.insert(pts[300:], 2.0)
    snap = vm.snapshot()
    assert len(snap) == 1 and snap.n[0] == 500 and snap.t_last[0] == 2.0
    assert np.allclose(snap.covariance()[0], np.cov(pts.T, bias=True), atol=1e-6)
    assert np.isclose(snap.zmin[0] + (snap.idx[0, 2] + 0.5) * 0.25, pts[:, 2].min(), atol=1e-6)


def test_memory_stays_bounded_on_an_endless_drive():
    rng = np.random.default_rng(1)
    vm = VoxelMap(MapConfig(), capacity=1 << 14)
    caps = []
    for k in range(400):  # 400 scans, the robot moving 1.2 m each: 480 m of new ground
        x = 1.2 * k
        vm.set_centre(np.array([x, 0.0, 0.0]))
        pts = np.column_stack([rng.uniform(x - 50, x + 50, 20_000), rng.uniform(-50, 50, 20_000),
                               rng.normal(0, 0.05, 20_000)])
        vm.insert(pts, 0.1 * k)
        caps.append(vm.capacity)
    assert caps[-1] == caps[len(caps) // 2]  # stopped growing
    assert vm.active <= vm.nxy * vm.nxy * 2
    snap = vm.snapshot()
    assert np.all(np.abs(snap.centres()[:, 0] - 1.2 * 399) <= 60.0 + 0.25)


def test_closed_form_eigenvalues():
    rng = np.random.default_rng(2)
    a = rng.normal(size=(200, 3, 3))
    c = a @ a.transpose(0, 2, 1)
    assert np.allclose(symmetric_eigenvalues(c), np.linalg.eigvalsh(c)[:, ::-1], atol=1e-9)


@pytest.mark.parametrize("zero_centre", [False, True])
def test_separable_gaussian_equals_the_dense_window(zero_centre):
    k = gaussian_kernel(2.0, 5.0, 0.25, zero_centre)
    dense = np.outer(k.taps, k.taps)
    if zero_centre:
        dense[8, 8] = 0.0
    img = np.random.default_rng(1).normal(size=(60, 70)).astype(np.float32)
    ref = cv2.filter2D(img, -1, dense, borderType=cv2.BORDER_CONSTANT)
    assert dense.shape == (17, 17) and np.isclose(k.total(), dense.sum())
    assert np.allclose(conv(img, k), ref, atol=1e-5)


def test_ground_fills_holes_and_rejects_bushes():
    res, size = 0.25, 120
    yy, xx = np.mgrid[0:size, 0:size] * res
    true = 0.05 * xx + 0.02 * yy
    z = true.astype(np.float32).copy()
    z[40:60, 40:60] = np.nan  # a hole the LiDAR did not see
    z[80:84, 80:84] += 1.5  # a bush whose lowest points sit high
    ground, measured = estimate_ground(z, FeatureConfig(fill_radius_m=3.0), res)
    assert np.nanmax(np.abs(ground - true)[45:55, 45:55]) < 0.1
    assert not measured[81, 81]
    assert np.abs(ground[81, 81] - true[81, 81]) < 0.3


def _cloud(rng, xy_lo, xy_hi, n, z_sigma=0.0, z_height=0.0):
    xy = rng.uniform(xy_lo, xy_hi, (n, 2))
    z = rng.normal(0, z_sigma, n) + rng.uniform(0, z_height, n) if (z_sigma or z_height) else np.zeros(n)
    return np.column_stack([xy, z])


@pytest.mark.parametrize("cell", ["pillar", "voxel"])
def test_cost_of_plane_grass_and_obstacle(cell):
    rng = np.random.default_rng(3)
    vm = VoxelMap(MapConfig())
    plane = _cloud(rng, [-5, -5], [5, 0], 60_000, z_sigma=0.01)
    grass = _cloud(rng, [-5, 1], [5, 6], 60_000, z_height=0.4)
    post = np.column_stack([rng.uniform(3, 3.2, 3000), rng.uniform(-3, -2.8, 3000), rng.uniform(0, 1.6, 3000)])
    vm.insert(np.vstack([plane, grass, post]), 0.0)
    snap = vm.snapshot()
    f = compute_features(snap, FeatureConfig(planarity_cell=cell), vm.nxy)
    j = voxel_cost(f, CostConfig())
    c = snap.centres()
    on_plane = (c[:, 1] < -0.5) & (np.hypot(c[:, 0] - 3.1, c[:, 1] + 2.9) > 1.0)
    on_grass = c[:, 1] > 1.5
    on_post = np.hypot(c[:, 0] - 3.1, c[:, 1] + 2.9) < 0.2
    assert np.nanmedian(j[on_plane]) < 2.5
    assert np.nanmedian(j[on_grass]) >= 2.5
    assert np.all(j[on_post] == 10.0)


def test_obstacle_flanks_take_its_height_but_grass_beside_it_does_not():
    h = np.full((9, 9), 0.2, np.float32)  # short grass
    h[4, 4] = 1.3  # the bush's top
    h[4, 5], h[4, 3] = 0.8, 0.6  # its flanks
    h[3, 4] = np.nan  # nothing seen
    cfg = CostConfig(inflate_m=0.25, inflate_min_m=0.35)
    out = object_height_of_objects(h, 0.25, cfg)
    assert out[4, 5] == out[4, 3] == 1.0 and out[4, 4] == np.float32(1.3)
    assert out[5, 4] == np.float32(0.2) and np.isnan(out[3, 4]) and out[4, 6] == np.float32(0.2)
    assert np.array_equal(object_height_of_objects(h, 0.25, CostConfig(inflate_m=0.0)), h, equal_nan=True)


def test_planarity_reads_singular_values_or_their_squares():
    # points with standard deviations 0.1, 0.05, 0.01 m along x, y, z (a grid, so the spreads are exact)
    g = np.stack(np.meshgrid(*[np.array([-1.0, 1.0]) * s for s in (0.1, 0.05, 0.01)]), -1).reshape(-1, 3)
    cov = (g.T @ g / len(g))[None]
    assert planarity_from_cov(cov, "sv")[0] == pytest.approx(2 * (0.05 - 0.01) / 0.1)
    assert planarity_from_cov(cov, "eig")[0] == pytest.approx(2 * (0.05**2 - 0.01**2) / 0.1**2)
    line = np.diag([0.1**2, 0.01**2, 0.01**2])[None]  # points along one scan line: not a plane either way
    assert planarity_from_cov(line, "sv")[0] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(ValueError, match="planarity_from"):
        planarity_from_cov(cov, "svd")
    with pytest.raises(ValueError, match="planarity_from"):
        FeatureConfig(planarity_from="svd")
