"""Merged, face-culled voxel ray casting sees exactly what casting every voxel as its own cube sees."""

import numpy as np

from alter.config import LabelConfig
from alter.frames import CameraImage
from alter.labels import camera_wedge
from alter.raycast import cast_boxes, cast_voxels, lex_order, merge_boxes, visible_voxels
from alter.voxel_map import pack

K = np.array([[120.0, 0, 64], [0, 120.0, 48], [0, 0, 1]])


def _camera_looking_down_x() -> np.ndarray:
    """Camera 1.5 m up at the origin, looking along +x, tilted 10 degrees down (OpenCV axes)."""
    a = np.deg2rad(10)
    fwd = np.array([np.cos(a), 0, -np.sin(a)])
    right = np.array([0.0, -1, 0])
    down = np.cross(fwd, right)
    T = np.eye(4)
    T[:3, :3] = np.stack([right, down, fwd], 1)
    T[:3, 3] = [0, 0, 1.5]
    return T


def _scene(rng: np.random.Generator) -> np.ndarray:
    """Voxel indices (0.25 m): rolling ground 2-40 m ahead with bumps and a few tall posts."""
    x, y = np.meshgrid(np.arange(8, 160), np.arange(-60, 60), indexing="ij")
    z = np.round(2 * np.sin(x / 17.0) + rng.integers(0, 2, x.shape)).astype(int)
    ground = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
    posts = [np.array([[px, py, pz] for pz in range(0, 12)]) for px, py in rng.integers([20, -40], [150, 40], (15, 2))]
    return np.unique(np.concatenate([ground, ground - [0, 0, 1], *posts]), axis=0)


def test_merged_cast_matches_one_cube_per_voxel():
    idx = _scene(np.random.default_rng(0))
    T = _camera_looking_down_x()
    res = 0.25
    voxel, depth = cast_voxels(idx, res, K, T, 128, 96)
    box, depth_ref, _, _ = cast_boxes(idx * res, np.full(idx.shape, res), K, T, 128, 96)
    hit = box >= 0
    assert hit.mean() > 0.3
    np.testing.assert_array_equal(voxel >= 0, hit)
    np.testing.assert_allclose(depth[hit], depth_ref[hit], atol=1e-4)
    # ties on shared edges may pick either neighbour; everything else is the same voxel
    assert (voxel[hit] == box[hit]).mean() > 0.995


def test_merge_boxes_covers_every_voxel_once():
    idx = _scene(np.random.default_rng(1))
    keys = pack(idx)
    order = np.argsort(keys)
    lo, extent, box = merge_boxes(idx[order], keys[order])
    assert len(lo) < len(idx) / 3
    assert extent.prod(1).sum() == len(idx)
    inside = np.all((idx[order] >= lo[box]) & (idx[order] < lo[box] + extent[box]), axis=1)
    assert inside.all()


def test_camera_wedge_keeps_every_voxel_the_labelled_rows_can_see():
    T = _camera_looking_down_x()
    yaw = np.deg2rad(35)  # turned and rolled a little, so the wedge is not aligned with an axis
    Rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
    roll = np.deg2rad(4)
    Rf = np.array([[np.cos(roll), -np.sin(roll), 0], [np.sin(roll), np.cos(roll), 0], [0, 0, 1]])
    T[:3, :3] = Rz @ T[:3, :3] @ Rf
    image = CameraImage(0.0, np.zeros((96, 128, 3), np.uint8), K, T)
    wedge = camera_wedge(image, LabelConfig())
    rng = np.random.default_rng(4)
    xy = rng.uniform(-110, 110, (200_000, 2))
    centres = np.column_stack([xy, rng.uniform(-2, 12, len(xy))])
    cam = (centres - T[:3, 3]) @ T[:3, :3]
    z = np.maximum(cam[:, 2], 1e-6)
    u, v, pad = K[0, 0] * cam[:, 0] / z + K[0, 2], K[1, 1] * cam[:, 1] / z + K[1, 2], K[0, 0] * 0.25 / z + 2
    in_rows = (cam[:, 2] > 0.1) & (np.abs(u - 64) < 64 + pad) & (v > -pad) & (v < 48 + pad)
    seen = np.intersect1d(visible_voxels(centres, K, T, 128, 48, 100.0, 0.25), np.nonzero(in_rows)[0])
    kept = wedge.contains(xy)
    assert len(seen) > 1000 and kept[seen].all()
    ahead = xy @ T[:2, 2] / np.linalg.norm(T[:2, 2]) >= -5.0
    assert kept.sum() < 0.5 * (ahead & (np.hypot(*xy.T) <= 105)).sum()


def test_lex_order_is_lexsorts_order_packed_or_not():
    """The packed radix sort gives np.lexsort's order (last column primary, stable), and falls back to
    lexsort when the columns' ranges do not fit in 63 bits."""
    rng = np.random.default_rng(3)
    for n in (0, 1, 7, 5000):
        cols = [rng.integers(-40, 40, n), rng.integers(0, 2, n), rng.integers(-900, 900, n), rng.integers(1, 9, n)]
        np.testing.assert_array_equal(lex_order(cols), np.lexsort(cols))
    wide = [rng.integers(-2**40, 2**40, 300), rng.integers(-2**40, 2**40, 300)]
    np.testing.assert_array_equal(lex_order(wide), np.lexsort(wide))
