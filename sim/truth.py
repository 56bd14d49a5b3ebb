"""Perfect per-pixel ground truth for a camera frame, from the world's own triangles (never from LiDAR).

Camera rays are cast through every pixel centre with Open3D; the first hit gives the surface class, the
range and, with the object height and face slope, the traversability class and a continuous cost by the
rules of ``sim/cost_rules.py``.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from sim.cost_rules import classes_from_cost, cost_from_attributes
from sim.geometry import ray_box_distance
from sim.world.classes import Surface
from sim.world.world import Triangles, World


@dataclass(frozen=True)
class FrameTruth:
    """Truth maps aligned with an image (H, W): surface, range (m, inf for sky), z-depth (m), class, cost."""

    surface: np.ndarray
    range_m: np.ndarray
    depth_m: np.ndarray
    traversability: np.ndarray
    cost: np.ndarray


def pixel_rays(K: np.ndarray, width: int, height: int, rows: int | None = None) -> np.ndarray:
    """Camera-frame ray directions (rows*W, 3) through pixel centres, with z = 1 (so t_hit is z-depth)."""
    rows = height if rows is None else rows
    return _pixel_rays(tuple(np.asarray(K, float).ravel()), width, rows).copy()


@lru_cache(maxsize=8)
def _pixel_rays(K: tuple, width: int, rows: int) -> np.ndarray:
    u, v = np.meshgrid(np.arange(width) + 0.5, np.arange(rows) + 0.5)
    pix = np.stack([u.ravel(), v.ravel(), np.ones(u.size)], 1)
    return pix @ np.linalg.inv(np.array(K).reshape(3, 3)).T


@lru_cache(maxsize=8)
def _ray_norms(K: tuple, width: int, rows: int) -> np.ndarray:
    """Length of each pixel's z=1 ray: range = z-depth * norm."""
    return np.linalg.norm(_pixel_rays(K, width, rows), axis=1).astype(np.float32)


def _box_depth(K: np.ndarray, width: int, height: int, T_box_camera: np.ndarray, half: np.ndarray) -> np.ndarray:
    """z-depth (m, inf: missed) of the vehicle's body box along each pixel's ray. Camera and box ride on one
    chassis, so this is one fixed image per camera: cached by their relative pose, rounded to 1e-9."""
    key = (tuple(np.asarray(K, float).ravel()), width, height,
           tuple(np.round(T_box_camera[:3], 9).ravel()), tuple(np.round(half, 9)))
    if _box_cache.get("key") != key:
        d = _pixel_rays(key[0], width, height)
        norm = _ray_norms(key[0], width, height).astype(float)
        _box_cache.update(key=key, depth=(ray_box_distance(T_box_camera, half, d / norm[:, None])
                                          / norm).astype(np.float32))
    return _box_cache["depth"]


_box_cache: dict = {}


def face_cost(tri: Triangles) -> np.ndarray:
    """(F,) float32 cost of a hit on each face by the face's own surface class, computed once per world: a
    frame's cost is then a lookup, redone per hit only where a face straddles an edge (or is the body)."""
    held = _face_cost_cache.get("tri")
    if held is None or held() is not tri:  # a weak reference: the cache does not keep a finished world alive
        _face_cost_cache.update(tri=weakref.ref(tri),
                                cost=cost_from_attributes(tri.surface, tri.object_height, tri.slope_deg))
    return _face_cost_cache["cost"]


_face_cost_cache: dict = {}


def frame_truth(world: World, K: np.ndarray, pose_camera_in_world: np.ndarray, width: int, height: int,
                body_box: tuple[np.ndarray, np.ndarray] | None = None) -> FrameTruth:
    """Truth for an image of ``width`` x ``height`` with intrinsics K at T_world_camera (OpenCV axes)."""
    d_cam = _pixel_rays(tuple(np.asarray(K, float).ravel()), width, height)  # cached: read, never written
    R, o = pose_camera_in_world[:3, :3], pose_camera_in_world[:3, 3]
    dirs = d_cam @ R.T
    t, face = world.cast(np.broadcast_to(o, dirs.shape), dirs)
    tri = world.triangles
    f = np.maximum(face, 0)
    surface = np.full(len(face), Surface.SKY, np.uint8)
    hit = face >= 0
    surface[hit] = world.hit_surface(face[hit], o, np.compress(hit, dirs, axis=0), t[hit])
    depth = np.where(face >= 0, t, np.inf).astype(np.float32)
    if body_box is not None:
        t_box = _box_depth(K, width, height, np.linalg.inv(body_box[0]) @ pose_camera_in_world, body_box[1])
        mine = t_box < depth
        surface[mine], depth[mine] = Surface.VEHICLE, t_box[mine]
    cost = np.where(hit, face_cost(tri)[f], np.float32(np.nan))
    redo = np.nonzero(hit & tri.mixed[f])[0]
    cost[redo] = cost_from_attributes(surface[redo], tri.object_height[f[redo]], tri.slope_deg[f[redo]])
    cost[surface == Surface.VEHICLE] = np.nan
    rng_m = depth * _ray_norms(tuple(np.asarray(K, float).ravel()), width, height)
    shape = (height, width)
    return FrameTruth(surface.reshape(shape), rng_m.reshape(shape), depth.reshape(shape),
                      classes_from_cost(cost).reshape(shape), cost.reshape(shape))
