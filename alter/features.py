"""LiDAR features from the accumulated voxel map, on a robot-centred bird's-eye grid of 0.25 m pillars:
ground height (an MRF-style filter over the lowest dense voxels, holes filled from neighbours), object
height (tallest point above ground, per pillar), gravity-aligned slope of the ground (m/m) and, per voxel,
planarity 2 (l2 - l3) / l1 of its points (NaN where too few points to tell).

The ground filter follows the lab's public terrain estimator (outlier filter, hole filling, five gradient
steps on an MRF energy); see ALTER-NOTES.md section 2.2 for the parameters' provenance.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from alter.config import PLANARITY_FROM, FeatureConfig
from alter.voxel_map import VoxelSnapshot, covariance_from_sums, pack


@dataclass
class Features:
    """BEV grids (G,G) with cell (0,0) at voxel index ``origin`` (x, y), and per-voxel planarity."""

    origin: np.ndarray
    res: float
    ground: np.ndarray
    """Ground height (m); NaN where neither measured nor fillable."""
    ground_measured: np.ndarray
    object_height: np.ndarray
    """Tallest point above the ground (m); NaN for empty pillars."""
    slope: np.ndarray
    """|grad ground| (m/m), clipped; 0 where the stencil is incomplete."""
    planarity: np.ndarray
    """(M,) per voxel of the snapshot; NaN where unknown."""
    pillar: np.ndarray
    """(M,) flat BEV cell of each voxel (-1 outside the grid)."""

    @property
    def size(self) -> int:
        return self.ground.shape[0]


@dataclass(frozen=True)
class GaussianWindow:
    """exp(-0.5 (sharpness r)^2) over r in [-1, 1] of a (2h+1)^2 window, kept as its 1-D taps (the window
    is their outer product, so a convolution is two 1-D passes); optionally without its centre tap."""

    taps: np.ndarray
    zero_centre: bool

    def total(self) -> float:
        return float(self.taps.sum()) ** 2 - (1.0 if self.zero_centre else 0.0)


def gaussian_kernel(radius_m: float, sharpness: float, res: float, zero_centre: bool = False) -> GaussianWindow:
    """The window of half-width h = round(radius / res) cells (at least 1)."""
    h = max(int(round(radius_m / res)), 1)
    taps = np.exp(-0.5 * (sharpness * np.linspace(-1, 1, 2 * h + 1)) ** 2).astype(np.float32)
    return GaussianWindow(taps, zero_centre)


def conv(img: np.ndarray, k: GaussianWindow) -> np.ndarray:
    """2-D convolution with zero padding, as two 1-D passes (the centre tap is 1: subtract it if zeroed)."""
    img = img.astype(np.float32)
    out = cv2.sepFilter2D(img, -1, k.taps, k.taps, borderType=cv2.BORDER_CONSTANT)
    return out - img if k.zero_centre else out


def symmetric_eigenvalues(c: np.ndarray) -> np.ndarray:
    """Eigenvalues (M,3), descending, of symmetric 3x3 matrices (M,3,3), in closed form."""
    a00, a11, a22 = c[:, 0, 0], c[:, 1, 1], c[:, 2, 2]
    a01, a02, a12 = c[:, 0, 1], c[:, 0, 2], c[:, 1, 2]
    q = (a00 + a11 + a22) / 3
    p1 = a01**2 + a02**2 + a12**2
    p = np.sqrt(np.maximum(((a00 - q) ** 2 + (a11 - q) ** 2 + (a22 - q) ** 2 + 2 * p1) / 6, 0))
    ps = np.where(p > 1e-15, p, 1.0)
    b00, b11, b22 = (a00 - q) / ps, (a11 - q) / ps, (a22 - q) / ps
    b01, b02, b12 = a01 / ps, a02 / ps, a12 / ps
    det = b00 * (b11 * b22 - b12**2) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02)
    phi = np.arccos(np.clip(det / 2, -1, 1)) / 3
    e1 = q + 2 * p * np.cos(phi)
    e3 = q + 2 * p * np.cos(phi + 2 * np.pi / 3)
    e2 = 3 * q - e1 - e3
    return np.stack([e1, e2, e3], 1)


def planarity_from_cov(c: np.ndarray, source: str = "sv") -> np.ndarray:
    """2(l2 - l3)/l1 of covariances (M,3,3): l the singular values of the centred points ("sv", the paper's
    "SVD on the cell's points") or the covariance eigenvalues, their squares ("eig")."""
    lam = symmetric_eigenvalues(c)
    if source == "sv":
        lam = np.sqrt(np.maximum(lam, 0.0))
    elif source != "eig":
        raise ValueError(f"planarity_from must be one of {PLANARITY_FROM}, got {source!r}")
    return 2 * (lam[:, 1] - lam[:, 2]) / np.maximum(lam[:, 0], 1e-12)


NEIGHBOURS = np.array([[dx, dy, dz] for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)])


def shift_sums(stats: np.ndarray, n: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Re-express (M,9) point sums about a centre moved by -d (M,3) metres: sums of (p + d)."""
    s = stats.astype(np.float64)
    m = n.astype(np.float64)
    out = s.copy()
    out[:, :3] += m[:, None] * d
    out[:, 3:6] += 2 * d * s[:, :3] + m[:, None] * d**2
    out[:, 6] += d[:, 0] * s[:, 1] + d[:, 1] * s[:, 0] + m * d[:, 0] * d[:, 1]
    out[:, 7] += d[:, 0] * s[:, 2] + d[:, 2] * s[:, 0] + m * d[:, 0] * d[:, 2]
    out[:, 8] += d[:, 1] * s[:, 2] + d[:, 2] * s[:, 1] + m * d[:, 1] * d[:, 2]
    return out


def pillar_planarity(snap: VoxelSnapshot, pillar: np.ndarray, ground: np.ndarray, cfg: FeatureConfig
                     ) -> np.ndarray:
    """(G,G) planarity of each BEV cell's points from just below the ground to ``planarity_band_m`` above
    it; NaN with fewer than ``planarity_points`` points."""
    size = ground.shape[0]
    g = ground.ravel()[np.maximum(pillar, 0)]
    zc = (snap.idx[:, 2] + 0.5) * snap.voxel_m
    ok = (pillar >= 0) & np.isfinite(g) & (zc >= g - snap.voxel_m) & (zc <= g + cfg.planarity_band_m)
    # every voxel of a pillar shares its x-y centre, so moving its sums to the pillar's frame only shifts z
    counts = np.bincount(pillar[ok], weights=snap.n[ok], minlength=size * size)
    cells = np.nonzero(counts >= cfg.planarity_points)[0]
    compact = np.full(size * size, -1, np.int64)
    compact[cells] = np.arange(len(cells))
    ok &= compact[np.maximum(pillar, 0)] >= 0
    cell = compact[pillar[ok]]
    m = snap.n[ok].astype(np.float64)
    # the sums as nine contiguous float64 rows (np.compress gathers rows at 4x boolean indexing's speed)
    st = np.ascontiguousarray(np.compress(ok, snap.stats, axis=0).T, dtype=np.float64)
    dz = zc[ok] - g[ok]
    cols = (st[0], st[1], st[2] + m * dz, st[3], st[4], st[5] + 2 * dz * st[2] + m * dz**2,
            st[6], st[7] + dz * st[0], st[8] + dz * st[1])
    total = np.stack([np.bincount(cell, weights=c, minlength=len(cells)) for c in cols], 1)
    out = np.full(size * size, np.nan)
    out[cells] = planarity_from_cov(covariance_from_sums(counts[cells], total), cfg.planarity_from)
    return out.reshape(size, size)


def voxel_planarity(snap: VoxelSnapshot, min_points: int, source: str = "sv") -> np.ndarray:
    """Per voxel: from its own points when it has ``min_points``; else from its 3x3x3 neighbourhood's
    pooled statistics (shifted to its centre); else NaN (unknown, not zero)."""
    out = np.full(len(snap), np.nan)
    own = snap.n >= min_points
    out[own] = planarity_from_cov(covariance_from_sums(snap.n[own], snap.stats[own]), source)
    few = np.nonzero(~own)[0]
    if len(few) == 0:
        return out
    keys = pack(snap.idx)
    order = np.argsort(keys)
    sk = keys[order]
    n = np.zeros(len(few))
    stats = np.zeros((len(few), 9))
    for o in NEIGHBOURS:
        k = pack(snap.idx[few] + o)
        pos = np.clip(np.searchsorted(sk, k), 0, len(sk) - 1)
        hit = sk[pos] == k
        j = order[pos[hit]]
        d = np.broadcast_to(o * snap.voxel_m, (len(j), 3))
        n[hit] += snap.n[j]
        stats[hit] += shift_sums(snap.stats[j], snap.n[j], d)
    enough = n >= min_points
    out[few[enough]] = planarity_from_cov(covariance_from_sums(n[enough], stats[enough]), source)
    return out


def _lowest_dense(snap: VoxelSnapshot, pillar: np.ndarray, size: int, cfg: FeatureConfig) -> np.ndarray:
    """Per pillar, the minimum point height (m) inside its lowest voxel with ``dense_points`` points."""
    dense = (snap.n >= cfg.dense_points) & (pillar >= 0)
    lowest = np.full(size * size, np.iinfo(np.int64).max)
    np.minimum.at(lowest, pillar[dense], snap.idx[dense, 2])
    z = np.full(size * size, np.nan, np.float32)
    first = dense & (snap.idx[:, 2] == lowest[np.maximum(pillar, 0)])
    z[pillar[first]] = (snap.idx[first, 2] + 0.5) * snap.voxel_m + snap.zmin[first]
    return z.reshape(size, size)


def estimate_ground(z_meas: np.ndarray, cfg: FeatureConfig, res: float) -> tuple[np.ndarray, np.ndarray]:
    """Outlier filter, hole filling and MRF smoothing of the measured ground; returns (ground, measured)."""
    m = np.isfinite(z_meas).astype(np.float32)
    z = np.nan_to_num(z_meas).astype(np.float32)
    k = gaussian_kernel(cfg.filter_radius_m, cfg.filter_sharpness, res, zero_centre=True)
    wsum = conv(m, k)
    avg = conv(z * m, k) / np.maximum(wsum, 1e-6)
    diff = z - avg
    keep = (m > 0) & (((diff > cfg.filter_low_m) & (diff < cfg.filter_high_m)) | (wsum < 1e-6))
    if cfg.min_filter_radius_m > 0:
        # [R] objects wider than the Gaussian's reach (a bush, a rock) lift all their cells together: reject
        # cells standing higher than this above the lowest measurement around them
        r = max(int(round(cfg.min_filter_radius_m / res)), 1)
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        lowest = cv2.erode(np.where(keep, z, np.float32(1e6)).astype(np.float32), disk)
        keep &= z - lowest < cfg.min_filter_rise_m
    m = keep.astype(np.float32)
    z = z * m
    kf = gaussian_kernel(cfg.fill_radius_m, cfg.fill_sharpness, res)
    cover = conv(m, kf)
    filled = conv(z, kf) / np.maximum(cover, 1e-6)
    valid = (m > 0) | (cover > cfg.fill_threshold * kf.total())
    zin = np.where(m > 0, z, filled).astype(np.float32)
    km = gaussian_kernel(cfg.mrf_radius_m, cfg.mrf_sharpness, res, zero_centre=True)
    vm = valid.astype(np.float32)
    zz = zin.copy()
    for _ in range(cfg.mrf_iterations):
        nb = conv(zz * vm, km)
        nw = conv(vm, km)
        zz = zz + cfg.mrf_lr * (cfg.mrf_alpha * m * (zin - zz) + cfg.mrf_beta * vm * (nb - nw * zz) / (nw + 1e-8))
    return np.where(valid, zz, np.nan).astype(np.float32), m > 0


def ground_slope(ground: np.ndarray, res: float, radius_m: float, max_slope: float) -> np.ndarray:
    """|grad| of the ground by central differences over +-radius/2 (m/m); 0 where a neighbour is missing."""
    h = max(int(round(radius_m / res / 2)), 1)
    g = np.pad(ground, h, constant_values=np.nan)
    gx = (g[h:-h, 2 * h:] - g[h:-h, :-2 * h]) / (2 * h * res)
    gy = (g[2 * h:, h:-h] - g[:-2 * h, h:-h]) / (2 * h * res)
    s = np.hypot(gx, gy)
    return np.clip(np.nan_to_num(s, nan=0.0), 0, max_slope).astype(np.float32)


def compute_features(snap: VoxelSnapshot, cfg: FeatureConfig, size: int,
                     seed_xyz: np.ndarray | None = None) -> Features:
    """All features of a snapshot on a ``size`` x ``size`` BEV grid centred on the snapshot's robot."""
    origin = snap.centre_idx[:2] - size // 2
    rel = snap.idx[:, :2] - origin
    inside = np.all((rel >= 0) & (rel < size), axis=1)
    pillar = np.where(inside, rel[:, 0] * size + rel[:, 1], -1)
    z_meas = _lowest_dense(snap, pillar, size, cfg)
    if seed_xyz is not None and cfg.base_height_m is not None and len(seed_xyz):
        _seed_under_vehicle(z_meas, seed_xyz, origin, snap.voxel_m, cfg)
    ground, measured = estimate_ground(z_meas, cfg, snap.voxel_m)
    top = _pillar_top(snap, pillar, size, cfg, ground)
    own_min = _pillar_min(snap, pillar, size)
    ground = np.where(np.isfinite(ground), ground, own_min)
    slope = ground_slope(ground, snap.voxel_m, cfg.slope_radius_m, cfg.max_slope)
    if cfg.planarity_cell == "pillar":
        planarity = pillar_planarity(snap, pillar, ground, cfg).ravel()[np.maximum(pillar, 0)]
        planarity[pillar < 0] = np.nan
    else:  # "voxel" (FeatureConfig admits no other)
        planarity = voxel_planarity(snap, cfg.planarity_points, cfg.planarity_from)
    return Features(origin, snap.voxel_m, ground, measured, top - ground, slope, planarity, pillar)


def _seed_under_vehicle(z_meas: np.ndarray, xyz: np.ndarray, origin: np.ndarray, res: float,
                        cfg: FeatureConfig) -> None:
    """The LiDAR never sees under the car: pillars near past poses get the ground below the odometry frame."""
    size = z_meas.shape[0]
    r = int(round(cfg.seed_radius_m / res))
    cells = np.floor(xyz[:, :2] / res).astype(np.int64) - origin
    ok = np.all((cells >= 0) & (cells < size), axis=1)
    mask = np.zeros((size, size), np.uint8)
    ground = np.full((size, size), np.nan, np.float32)
    mask[cells[ok, 0], cells[ok, 1]] = 1
    ground[cells[ok, 0], cells[ok, 1]] = xyz[ok, 2] - cfg.base_height_m
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    near = cv2.dilate(mask, disk) > 0
    fill = cv2.dilate(np.nan_to_num(ground, nan=-1e6), disk)
    todo = near & ~np.isfinite(z_meas)
    z_meas[todo] = fill[todo]


def _pillar_top(snap: VoxelSnapshot, pillar: np.ndarray, size: int, cfg: FeatureConfig,
                ground: np.ndarray) -> np.ndarray:
    """Highest point (m) per pillar over voxels with ``top_points`` points (below the overhang cap)."""
    ok = (snap.n >= cfg.top_points) & (pillar >= 0)
    z = (snap.idx[:, 2] + 0.5) * snap.voxel_m + snap.zmax
    if cfg.overhang_m is not None:
        g = ground.ravel()[np.maximum(pillar, 0)]
        ok &= ~(np.isfinite(g) & (z - g > cfg.overhang_m))
    top = np.full(size * size, -np.inf)
    np.maximum.at(top, pillar[ok], z[ok])
    top[~np.isfinite(top)] = np.nan
    return top.reshape(size, size).astype(np.float32)


def _pillar_min(snap: VoxelSnapshot, pillar: np.ndarray, size: int) -> np.ndarray:
    ok = pillar >= 0
    low = np.full(size * size, np.inf)
    np.minimum.at(low, pillar[ok], (snap.idx[ok, 2] + 0.5) * snap.voxel_m + snap.zmin[ok])
    low[~np.isfinite(low)] = np.nan
    return low.reshape(size, size).astype(np.float32)
