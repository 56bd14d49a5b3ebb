"""Rendering voxel labels into an image by ray casting (Open3D): every voxel is an axis-aligned cube
(12 triangles), so occlusion is watertight at 0.25 m and occluded voxels label nothing."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import open3d as o3d

CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
                  np.float32)
CUBE_T = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
                   [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]], np.uint32)


@lru_cache(maxsize=4)
def _camera_rays(K: tuple, width: int, rows: int) -> np.ndarray:
    """Camera-frame directions (rows*W,3) through pixel centres, z = 1 so that t_hit is z-depth."""
    u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(rows) + 0.5)
    pix = np.stack([u.ravel(), v.ravel(), np.ones(u.size)], 1)
    return (pix @ np.linalg.inv(np.array(K).reshape(3, 3)).T).astype(np.float32)


def visible_voxels(centres: np.ndarray, K: np.ndarray, T_world_camera: np.ndarray, width: int, rows: int,
                   far_m: float, voxel_m: float) -> np.ndarray:
    """Indices of voxels that can appear in the first ``rows`` rows: in front, within ``far_m``, in the
    frustum with a one-voxel margin (so occluders at the border are kept)."""
    T_cw = np.linalg.inv(T_world_camera)
    p = centres @ T_cw[:3, :3].T + T_cw[:3, 3]
    z = p[:, 2]
    margin = voxel_m
    front = (z > -margin) & (np.linalg.norm(p, axis=1) < far_m + margin)
    zc = np.maximum(z, 1e-3)
    u = K[0, 0] * p[:, 0] / zc + K[0, 2]
    v = K[1, 1] * p[:, 1] / zc + K[1, 2]
    pad = K[0, 0] * margin / zc + 2
    near = z < 2 * margin
    inside = near | ((u > -pad) & (u < width + pad) & (v > -pad) & (v < rows + pad))
    return np.nonzero(front & inside)[0]


def vertical_runs(idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group voxels (M,3 integer indices) into runs stacked without gaps in one pillar: the run of each
    voxel (M,) and, per run, (first voxel, number of voxels) as (R,2)."""
    order = np.lexsort((idx[:, 2], idx[:, 1], idx[:, 0]))
    s = idx[order]
    new = np.r_[True, np.any(s[1:, :2] != s[:-1, :2], axis=1) | (s[1:, 2] != s[:-1, 2] + 1)]
    run_sorted = np.cumsum(new) - 1
    run = np.empty(len(idx), np.int64)
    run[order] = run_sorted
    starts = np.nonzero(new)[0]
    counts = np.diff(np.r_[starts, len(idx)])
    return run, np.stack([order[starts], counts], 1)


# For each axis, the two faces of a unit cube as two triangles each: index [axis][side] -> (2,3) corners.
_FACES = {
    (0, 0): [[0, 4, 7], [0, 7, 3]], (0, 1): [[1, 2, 6], [1, 6, 5]],
    (1, 0): [[0, 1, 5], [0, 5, 4]], (1, 1): [[3, 7, 6], [3, 6, 2]],
    (2, 0): [[0, 3, 2], [0, 2, 1]], (2, 1): [[4, 5, 6], [4, 6, 7]],
}


def facing_triangles(lo: np.ndarray, size: np.ndarray, eye: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles of the box faces that face ``eye`` (at most three per box: a ray from the eye can only
    enter a closed box through them), as vertices (V,3), triangles (T,3) and the box of each triangle."""
    verts = (lo[:, None, :] + CUBE_V[None] * size[:, None, :]).reshape(-1, 3).astype(np.float32)
    tris, owner = [], []
    boxes = np.arange(len(lo))
    for axis in range(3):
        below = eye[axis] < lo[:, axis]
        above = eye[axis] > lo[:, axis] + size[:, axis]
        for side, sel in ((0, below), (1, above)):
            b = boxes[sel]
            t = np.asarray(_FACES[(axis, side)], np.int64)[None] + 8 * b[:, None, None]
            tris.append(t.reshape(-1, 3))
            owner.append(np.repeat(b, 2))
    return verts, np.concatenate(tris).astype(np.uint32), np.concatenate(owner)


def cast_boxes(lo: np.ndarray, size: np.ndarray, K: np.ndarray, T_world_camera: np.ndarray, width: int,
               rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Which axis-aligned box (lower corner (B,3), extent (B,3), metres) each pixel of the first ``rows``
    rows sees (-1 none), and the z-depth (m) of that hit."""
    if len(lo) == 0:
        return np.full(rows * width, -1, np.int64), np.full(rows * width, np.inf, np.float32)
    eye = T_world_camera[:3, 3]
    verts, tris, owner = facing_triangles(lo.astype(np.float64), size.astype(np.float64), eye)
    scene = o3d.t.geometry.RaycastingScene(nthreads=2)
    scene.add_triangles(o3d.core.Tensor(verts), o3d.core.Tensor(tris))
    d = _camera_rays(tuple(np.asarray(K, float).ravel()), width, rows) @ T_world_camera[:3, :3].T.astype(np.float32)
    o = np.broadcast_to(eye.astype(np.float32), d.shape)
    out = scene.cast_rays(o3d.core.Tensor(np.concatenate([o, d], 1)), nthreads=2)
    prim = out["primitive_ids"].numpy().astype(np.int64)
    hit = prim != o3d.t.geometry.RaycastingScene.INVALID_ID
    box = np.where(hit, owner[np.where(hit, prim, 0)], -1)
    depth = np.where(hit, out["t_hit"].numpy(), np.inf).astype(np.float32)
    return box, depth
