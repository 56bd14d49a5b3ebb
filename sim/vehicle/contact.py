"""What the vehicle touches, read from the world's triangles: the true cost of the ground under its wheels
and the high-cost obstacles its body box runs into. Trees and rocks are not MuJoCo collision geometry (the
autopilot never leaves the trail), so a crash is found geometrically, as a scorer would."""

from __future__ import annotations

import numpy as np
import open3d as o3d

from sim.cost_rules import cost_from_attributes
from sim.world.world import World

HIGH_COST = 7.5
"""Costs from here up are the high class: running into such a surface is a crash."""
PROBE_ABOVE_M = 0.5
"""Ground probes start this far above a wheel's centre, under any tree crown, over any bush it is in."""


def surface_cost(world: World, face: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Cost (0..10, NaN for no face) of surface points ``points`` (N,3) lying on faces ``face`` (N,)."""
    hit = face >= 0
    f = np.maximum(face, 0)
    surface = np.zeros(len(face), np.uint8)
    if hit.any():
        dirs = np.zeros((int(hit.sum()), 3))
        surface[hit] = world.hit_surface(face[hit], points[hit], dirs, np.zeros(int(hit.sum())))
    tri = world.triangles
    cost = cost_from_attributes(surface, tri.object_height[f], tri.slope_deg[f])
    return np.where(hit, cost, np.nan).astype(np.float32)


def ground_cost(world: World, wheel_centres: np.ndarray) -> np.ndarray:
    """True cost (0..10) of what lies under each wheel (N,3), by a ray cast straight down; NaN where
    there is nothing (off the built terrain)."""
    origins = wheel_centres + [0.0, 0.0, PROBE_ABOVE_M]
    down = np.broadcast_to([0.0, 0.0, -1.0], origins.shape)
    t, face = world.cast(origins, down)
    return surface_cost(world, face, origins + down * np.where(np.isfinite(t), t, 0.0)[:, None])


def box_probes(half: np.ndarray, per_axis: tuple[int, int, int] = (7, 4, 3)) -> np.ndarray:
    """Grid points (N,3) filling a box of half-sizes ``half`` (m) in its own frame."""
    axes = [np.linspace(-h, h, n) for h, n in zip(half, per_axis, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def obstacle_cost(world: World, T_world_box: np.ndarray, half: np.ndarray) -> float:
    """Highest cost of the surfaces that reach inside the vehicle's box (0 when nothing does): the closest
    world point to each probe of the box that itself lies in the box is touching it."""
    probes = box_probes(half) @ T_world_box[:3, :3].T + T_world_box[:3, 3]
    out = world.raycaster.compute_closest_points(o3d.core.Tensor(probes.astype(np.float32)), nthreads=2)
    near = out["points"].numpy().astype(np.float64)
    face = out["primitive_ids"].numpy().astype(np.int64)
    local = (near - T_world_box[:3, 3]) @ T_world_box[:3, :3]
    inside = np.all(np.abs(local) <= half, axis=1)
    if not inside.any():
        return 0.0
    return float(np.nanmax(surface_cost(world, face[inside], near[inside]), initial=0.0))
