"""Rendering voxel labels into an image by ray casting (Open3D): every voxel is an axis-aligned cube
(12 triangles), so occlusion is watertight at 0.25 m and occluded voxels label nothing."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import open3d as o3d

from alter.voxel_map import KEY_STRIDE, pack

CUBE_V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]],
                  np.float32)
CUBE_T = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
                   [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]], np.uint32)

_THREADS = [2]
"""Threads Open3D builds and casts with in this process (see ``set_cast_threads``)."""


def set_cast_threads(n: int) -> None:
    """Open3D threads for the label ray casts of this process: 2 by default; a label process beside the loop
    on 2 cores takes 1, as the loop and the training thread keep the cores busy (with 2 the loop benchmark
    was no faster: real-time factor 0.585 against 0.596 with 1, back to back)."""
    if n < 1:
        raise ValueError(f"cast threads must be >= 1, got {n}")
    _THREADS[0] = int(n)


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


def vertical_runs(keys_sorted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group voxels (packed keys, sorted) into runs stacked without gaps in one pillar: the run of each
    voxel (M,) and, per run, (first voxel, number of voxels) as (R,2)."""
    new = np.r_[True, keys_sorted[1:] != keys_sorted[:-1] + KEY_STRIDE[2]]
    starts = np.nonzero(new)[0]
    counts = np.diff(np.r_[starts, len(keys_sorted)])
    return np.cumsum(new) - 1, np.stack([starts, counts], 1)


def lex_order(cols: list[np.ndarray]) -> np.ndarray:
    """The order ``np.lexsort(cols)`` gives (the last column primary) for integer columns, by one radix
    argsort of the columns packed into an int64 when their ranges fit in 63 bits (a third of lexsort's
    time on a label's boxes), else by lexsort itself."""
    if len(cols[0]) == 0:
        return np.lexsort(cols)
    lows = [int(c.min()) for c in cols]
    bits = [(int(c.max()) - low).bit_length() for c, low in zip(cols, lows, strict=True)]
    if sum(bits) > 63:
        return np.lexsort(cols)
    key, shift = np.zeros(len(cols[0]), np.int64), 0
    for c, low, b in zip(cols, lows, bits, strict=True):
        key |= (c.astype(np.int64) - low) << shift
        shift += b
    return np.argsort(key, kind="stable")


def _join_along(lo: np.ndarray, extent: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Join boxes (lower corner, extent in voxels, (B,3)) that touch along ``axis`` and match in every other
    coordinate and extent. Returns the joined boxes and the new box of each old one."""
    other = [a for a in range(3) if a != axis]
    order = lex_order([lo[:, axis], *(lo[:, a] for a in other), *(extent[:, a] for a in other)])
    s, e = lo[order], extent[order]
    same = np.all(s[1:, other] == s[:-1, other], axis=1) & np.all(e[1:, other] == e[:-1, other], axis=1)
    new = np.r_[True, ~same | (s[1:, axis] != s[:-1, axis] + e[:-1, axis])]
    group = np.empty(len(lo), np.int64)
    group[order] = np.cumsum(new) - 1
    starts = np.nonzero(new)[0]
    joined = e[starts].copy()
    joined[:, axis] = np.add.reduceat(e[:, axis], starts)
    return s[starts], joined, group


def merge_boxes(idx: np.ndarray, keys_sorted: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cover voxels (M,3 integer indices, sorted by their keys) with few boxes: vertical runs, then boxes
    side by side joined along x and then along y. Returns each box's lower corner and extent in voxels
    (B,3) and each voxel's box."""
    run, runs = vertical_runs(keys_sorted)
    extent = np.ones((len(runs), 3), np.int64)
    extent[:, 2] = runs[:, 1]
    lo, extent, gx = _join_along(idx[runs[:, 0]], extent, 0)
    lo, extent, gy = _join_along(lo, extent, 1)
    return lo, extent, gy[gx[run]]


def facing_faces(lo: np.ndarray, size: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """(B,3,2) bool: which faces of each box (lower corner and extent (B,3)) face ``eye`` (same units):
    [axis, 0] the lower face, seen from below; [axis, 1] the upper, seen from above. A ray from the eye can
    enter a closed box only through these (at most three)."""
    return np.stack([eye < lo, eye > lo + size], axis=2)


def hidden_faces(keys_sorted: np.ndarray, box: np.ndarray, lo: np.ndarray, extent: np.ndarray, eye: np.ndarray
                 ) -> np.ndarray:
    """(B,3,2) bool: the faces of each box (lower corner and extent (B,3), voxels; box of each voxel of
    ``keys_sorted`` (M,)) that face ``eye`` (voxel units) but lie wholly against other voxels of the set. A
    ray can never reach such a face first (it would have entered the neighbour before), so it need not be
    cast against. Faces turned away from the eye are never cast against and are left False."""
    n_boxes = len(lo)
    out = np.zeros((n_boxes, 3, 2), bool)
    pos = np.arange(len(keys_sorted))
    faces = facing_faces(lo, extent, eye)
    for axis in range(3):
        for side, step in ((0, -1), (1, 1)):
            facing = faces[:, axis, side]
            sel = np.nonzero(facing[box])[0]
            k = keys_sorted[sel] + step * KEY_STRIDE[axis]
            if axis == 2:  # the z neighbour of a voxel is its neighbour in key order, if present at all
                at = np.clip(pos[sel] + step, 0, len(keys_sorted) - 1)
            else:
                at = np.minimum(np.searchsorted(keys_sorted, k), len(keys_sorted) - 1)
            present = np.bincount(box[sel], weights=keys_sorted[at] == k, minlength=n_boxes)
            out[:, axis, side] = facing & (present == np.bincount(box[sel], minlength=n_boxes))
    return out


# For each axis, the two faces of a unit cube as two triangles each: index [axis][side] -> (2,3) corners.
_FACES = {
    (0, 0): [[0, 4, 7], [0, 7, 3]], (0, 1): [[1, 2, 6], [1, 6, 5]],
    (1, 0): [[0, 1, 5], [0, 5, 4]], (1, 1): [[3, 7, 6], [3, 6, 2]],
    (2, 0): [[0, 3, 2], [0, 2, 1]], (2, 1): [[4, 5, 6], [4, 6, 7]],
}


def facing_triangles(lo: np.ndarray, size: np.ndarray, eye: np.ndarray, hidden: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Triangles of the box faces that face ``eye`` (at most three per box: a ray from the eye can only
    enter a closed box through them), less the ``hidden`` ones (B,3,2), as vertices (V,3), triangles (T,3)
    and the box of each triangle."""
    verts = (lo[:, None, :] + CUBE_V[None] * size[:, None, :]).reshape(-1, 3).astype(np.float32)
    tris, owner = [], []
    boxes = np.arange(len(lo))
    faces = facing_faces(lo, size, eye)
    if hidden is not None:
        faces &= ~hidden
    for axis in range(3):
        for side in (0, 1):
            sel = faces[:, axis, side]
            b = boxes[sel]
            t = np.asarray(_FACES[(axis, side)], np.int64)[None] + 8 * b[:, None, None]
            tris.append(t.reshape(-1, 3))
            owner.append(np.repeat(b, 2))
    return verts, np.concatenate(tris).astype(np.uint32), np.concatenate(owner)


def lookup(keys_sorted: np.ndarray, order: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Position in the original array of each voxel index (N,3), -1 where absent (``keys_sorted`` =
    pack(all)[order])."""
    k = pack(idx)
    pos = np.minimum(np.searchsorted(keys_sorted, k), len(keys_sorted) - 1)
    return np.where(keys_sorted[pos] == k, order[pos], -1)


def cast_voxels(idx: np.ndarray, voxel_m: float, K: np.ndarray, T_world_camera: np.ndarray, width: int,
                rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Which voxel (index into ``idx`` (M,3), -1 none) each pixel of the first ``rows`` rows sees first,
    and the z-depth (m) of that hit. Voxels are merged into boxes for the cast (fewer triangles, a faster
    BVH build) and the hit voxel is found from the hit point, just inside the face it crossed."""
    if len(idx) == 0:
        return np.full(rows * width, -1, np.int64), np.full(rows * width, np.inf, np.float32)
    keys = pack(idx)
    order = np.argsort(keys)
    ks = keys[order]
    lo, extent, box = merge_boxes(idx[order], ks)
    hidden = hidden_faces(ks, box, lo, extent, T_world_camera[:3, 3] / voxel_m)
    hit_box, depth, dirs, normals = cast_boxes(lo * voxel_m, extent * voxel_m, K, T_world_camera, width, rows,
                                               hidden)
    hit = np.nonzero(hit_box >= 0)[0]
    # step a hundredth of a voxel through the face that was hit (against its eye-facing normal)
    d, n = np.take(dirs, hit, axis=0), np.take(normals, hit, axis=0)
    n *= -np.sign(np.einsum("ij,ij->i", n, d))[:, None]
    p = T_world_camera[:3, 3] + d * depth[hit, None] - n * (0.01 * voxel_m)
    found = lookup(ks, order, np.floor(p / voxel_m).astype(np.int64))
    # a ray grazing an edge may land just outside: fall back to the box's first voxel
    first = np.full(len(lo), -1, np.int64)
    first[box[::-1]] = order[::-1]
    out = np.full(rows * width, -1, np.int64)
    out[hit] = np.where(found >= 0, found, first[hit_box[hit]])
    return out, depth


def cast_boxes(lo: np.ndarray, size: np.ndarray, K: np.ndarray, T_world_camera: np.ndarray, width: int,
               rows: int, hidden: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Which axis-aligned box (lower corner (B,3), extent (B,3), metres) each pixel of the first ``rows``
    rows sees (-1 none), the z-depth (m) of that hit, the world ray directions (z-depth 1) and the normals
    of the faces hit; ``hidden`` (B,3,2) faces are left out."""
    eye = T_world_camera[:3, 3]
    verts, tris, owner = facing_triangles(lo.astype(np.float64), size.astype(np.float64), eye, hidden)
    scene = o3d.t.geometry.RaycastingScene(nthreads=_THREADS[0])
    scene.add_triangles(o3d.core.Tensor(verts), o3d.core.Tensor(tris))
    d = _camera_rays(tuple(np.asarray(K, float).ravel()), width, rows) @ T_world_camera[:3, :3].T.astype(np.float32)
    o = np.broadcast_to(eye.astype(np.float32), d.shape)
    out = scene.cast_rays(o3d.core.Tensor(np.concatenate([o, d], 1)), nthreads=_THREADS[0])
    prim = out["primitive_ids"].numpy().astype(np.int64)
    hit = prim != o3d.t.geometry.RaycastingScene.INVALID_ID
    box = np.where(hit, owner[np.where(hit, prim, 0)], -1)
    depth = np.where(hit, out["t_hit"].numpy(), np.inf).astype(np.float32)
    return box, depth, d, out["primitive_normals"].numpy()
