"""The robot-centred voxel map: 0.25 m voxels within +-60 m (x, y) and +-10 m (z) of the robot, holding
per-voxel sufficient statistics (count, sums of offsets and outer products, min/max point height, last
update time) rather than raw points, so memory stays bounded on an endless drive.

Storage: a toroidal index volume (every absolute voxel maps to one cell by taking its indices modulo the
map size) points into a pool of statistics slots. Voxels the robot has left are evicted and their slots
reused. Inserting a scan costs one sort of its points and a few vectorised reductions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from alter.config import MapConfig

_OFF = 1 << 20
_BITS = 21


def pack(idx: np.ndarray) -> np.ndarray:
    """(N,3) int64 voxel indices -> (N,) int64 keys (each index must lie within +-2^20)."""
    i = idx + _OFF
    return (i[:, 0] << (2 * _BITS)) | (i[:, 1] << _BITS) | i[:, 2]


KEY_STRIDE = (1 << (2 * _BITS), 1 << _BITS, 1)
"""How much a key grows for a step of +1 voxel along x, y and z."""


def key_axis(keys: np.ndarray, axis: int) -> np.ndarray:
    """(N,) int64 voxel index along one axis (0 x, 1 y, 2 z) of packed keys."""
    return ((keys >> ((2 - axis) * _BITS)) & ((1 << _BITS) - 1)) - _OFF


def unpack(keys: np.ndarray) -> np.ndarray:
    return np.stack([key_axis(keys, a) for a in range(3)], 1)


@dataclass
class VoxelSnapshot:
    """The map's voxels inside the window at one moment: indices (M,3), counts, statistics, times."""

    idx: np.ndarray
    n: np.ndarray
    stats: np.ndarray
    """(M,9) sums of point offsets from the voxel centre (x, y, z) and of their products
    (xx, yy, zz, xy, xz, yz), metres and square metres."""
    zmin: np.ndarray
    zmax: np.ndarray
    t_last: np.ndarray
    voxel_m: float
    centre_idx: np.ndarray
    """Voxel index of the robot when the snapshot was taken (the BEV grid is centred there)."""

    def covariance(self) -> np.ndarray:
        """(M,3,3) covariance of each voxel's points."""
        return covariance_from_sums(self.n, self.stats)

    def centres(self) -> np.ndarray:
        return (self.idx + 0.5) * self.voxel_m

    def __len__(self) -> int:
        return len(self.n)


def covariance_from_sums(n: np.ndarray, stats: np.ndarray) -> np.ndarray:
    """(M,3,3) covariance from counts (M,) and (M,9) sums as stored in the map."""
    k = np.maximum(n, 1).astype(np.float64)[:, None]
    mean = stats[:, :3] / k
    sq = stats[:, 3:] / k
    c = np.empty((len(n), 3, 3))
    c[:, 0, 0] = sq[:, 0] - mean[:, 0] ** 2
    c[:, 1, 1] = sq[:, 1] - mean[:, 1] ** 2
    c[:, 2, 2] = sq[:, 2] - mean[:, 2] ** 2
    c[:, 0, 1] = c[:, 1, 0] = sq[:, 3] - mean[:, 0] * mean[:, 1]
    c[:, 0, 2] = c[:, 2, 0] = sq[:, 4] - mean[:, 0] * mean[:, 2]
    c[:, 1, 2] = c[:, 2, 1] = sq[:, 5] - mean[:, 1] * mean[:, 2]
    return c


@dataclass(frozen=True)
class ViewWedge:
    """The part of the ground plane a camera sees: from ``eye`` (xy, m) within ``half_angle_rad`` of the unit
    ``forward`` (xy) out to ``reach_m``, widened by ``margin_m`` on every side (voxels there still occlude, and
    the ground filter needs their neighbours). A half-angle of 90 degrees or more keeps the half-disc ahead."""

    eye: np.ndarray
    forward: np.ndarray
    reach_m: float
    half_angle_rad: float
    margin_m: float = 5.0

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """(N,) bool for points (N,2) in metres."""
        dx, dy = xy[:, 0] - self.eye[0], xy[:, 1] - self.eye[1]  # columns: no (N,2) temporaries
        fx, fy = self.forward
        ahead = dx * fx + dy * fy
        ok = (dx * dx + dy * dy <= (self.reach_m + self.margin_m) ** 2) & (ahead >= -self.margin_m)
        if self.half_angle_rad < np.pi / 2:
            side = np.abs(dy * fx - dx * fy)
            ok &= side <= ahead * np.tan(self.half_angle_rad) + self.margin_m / np.cos(self.half_angle_rad)
        return ok


class VoxelMap:
    """Insert registered points scan by scan; take snapshots for features and labels."""

    def __init__(self, config: MapConfig = MapConfig(), capacity: int = 1 << 18) -> None:
        self.config = config
        self.res = config.voxel_m
        self.nxy = int(round(2 * config.half_extent_m / self.res))
        self.nz = int(round(2 * config.half_height_m / self.res))
        self.index = np.full(self.nxy * self.nxy * self.nz, -1, np.int32)
        self._alloc(capacity)
        self.free: list[np.ndarray] = [np.arange(capacity - 1, -1, -1, dtype=np.int64)]
        self.centre_idx = np.zeros(3, np.int64)
        self.time = -np.inf
        self.scans = 0

    def _alloc(self, capacity: int) -> None:
        self.key = np.full(capacity, -1, np.int64)
        self.n = np.zeros(capacity, np.int32)
        self.stats = np.zeros((capacity, 9), np.float32)
        self.zmin = np.zeros(capacity, np.float32)
        self.zmax = np.zeros(capacity, np.float32)
        self.t_last = np.zeros(capacity, np.float64)

    def _grow(self) -> None:
        old = len(self.key)
        arrays = {k: getattr(self, k) for k in ("key", "n", "stats", "zmin", "zmax", "t_last")}
        self._alloc(old * 2)
        for k, a in arrays.items():
            getattr(self, k)[:old] = a
        self.free.append(np.arange(2 * old - 1, old - 1, -1, dtype=np.int64))

    @property
    def capacity(self) -> int:
        return len(self.key)

    @property
    def active(self) -> int:
        return int((self.key >= 0).sum())

    def _cells(self, idx: np.ndarray) -> np.ndarray:
        m = np.array([self.nxy, self.nxy, self.nz])
        c = np.mod(idx, m)
        return (c[:, 0] * self.nxy + c[:, 1]) * self.nz + c[:, 2]

    def _half(self) -> np.ndarray:
        return np.array([self.nxy // 2, self.nxy // 2, self.nz // 2])

    def _inside(self, idx: np.ndarray) -> np.ndarray:
        half = self._half()
        rel = (idx - (self.centre_idx - half)).view(np.uint64)  # negative offsets wrap to huge: outside
        return (rel[:, 0] < 2 * half[0]) & (rel[:, 1] < 2 * half[1]) & (rel[:, 2] < 2 * half[2])

    def _inside_keys(self, keys: np.ndarray) -> np.ndarray:
        """``_inside`` straight from packed keys, one axis at a time (no (N,3) index array: the snapshot and
        the eviction test every voxel of the pool)."""
        half = self._half()
        lo = self.centre_idx - half
        ok = (key_axis(keys, 0) - lo[0]).view(np.uint64) < 2 * half[0]  # negative wraps to huge: outside
        for a in (1, 2):
            ok &= (key_axis(keys, a) - lo[a]).view(np.uint64) < 2 * half[a]
        return ok

    def _take(self, count: int) -> np.ndarray:
        while sum(len(f) for f in self.free) < count:
            self._grow()
        pool = np.concatenate(self.free)
        self.free = [pool[count:]]
        return pool[:count]

    def set_centre(self, xyz: np.ndarray) -> None:
        """Move the window's centre to the robot's position (metres)."""
        self.centre_idx = np.floor(np.asarray(xyz) / self.res).astype(np.int64)

    def insert(self, points_world: np.ndarray, t: float) -> int:
        """Add registered points (N,3, world metres) seen up to time t; returns how many were kept."""
        idx = np.floor(points_world / self.res).astype(np.int64)
        inside = self._inside(idx)
        pts, idx = points_world[inside], idx[inside]
        if len(pts):
            self._accumulate(pts, idx, t)
        self.time = max(self.time, t)
        self.scans += 1
        if self.scans % self.config.evict_every == 0:
            self.evict()
        return len(pts)

    def _accumulate(self, pts: np.ndarray, idx: np.ndarray, t: float) -> None:
        keys = pack(idx)
        order = np.argsort(keys)  # not stable: ties only reorder a voxel's own sum, deterministically
        keys, pts, idx = keys[order], pts[order], idx[order]
        start = np.r_[0, np.nonzero(np.diff(keys))[0] + 1]
        ukeys, uidx = keys[start], idx[start]
        rel = (pts - (idx + 0.5) * self.res).astype(np.float32)
        cnt = np.diff(np.r_[start, len(keys)])
        x, y, z = rel[:, 0], rel[:, 1], rel[:, 2]
        stats = np.add.reduceat(np.stack([x, y, z, x * x, y * y, z * z, x * y, x * z, y * z], 1), start, axis=0)
        zmin = np.minimum.reduceat(rel[:, 2], start)
        zmax = np.maximum.reduceat(rel[:, 2], start)
        cells = self._cells(uidx)
        slot = self.index[cells].astype(np.int64)
        fresh = (slot < 0) | (self.key[np.maximum(slot, 0)] != ukeys)
        if fresh.any():
            new = self._take(int(fresh.sum()))
            stale = slot[fresh]
            stale = stale[stale >= 0]
            self._release(stale[self.key[stale] >= 0])
            slot[fresh] = new
            self.index[cells[fresh]] = new.astype(np.int32)
            self.key[new] = ukeys[fresh]
            self.n[new], self.stats[new] = 0, 0.0
            self.zmin[new], self.zmax[new] = np.inf, -np.inf
        self.n[slot] += cnt.astype(np.int32)
        self.stats[slot] += stats
        self.zmin[slot] = np.minimum(self.zmin[slot], zmin)
        self.zmax[slot] = np.maximum(self.zmax[slot], zmax)
        self.t_last[slot] = t

    def _release(self, slots: np.ndarray) -> None:
        if len(slots):
            self.key[slots] = -1
            self.free.append(slots.astype(np.int64))

    def evict(self) -> None:
        """Free the slots of voxels now outside the window (they can never be queried again)."""
        used = np.nonzero(self.key >= 0)[0]
        out = used[~self._inside_keys(self.key[used])]
        if len(out):
            cells = self._cells(unpack(self.key[out]))
            mine = self.index[cells] == out
            self.index[cells[mine]] = -1
            self._release(out)

    def snapshot(self, min_points: int = 1, view: ViewWedge | None = None) -> VoxelSnapshot:
        """Copies of every voxel inside the window with at least ``min_points`` points; with ``view``, only
        those a camera there can see or have occlude."""
        used = np.nonzero((self.key >= 0) & (self.n >= min_points))[0]
        keys = self.key[used]
        inside = self._inside_keys(keys)
        keep, keys = used[inside], keys[inside]
        if view is not None:
            xy = np.empty((len(keys), 2))
            xy[:, 0] = (key_axis(keys, 0) + 0.5) * self.res
            xy[:, 1] = (key_axis(keys, 1) + 0.5) * self.res
            seen = view.contains(xy)
            keep, keys = keep[seen], keys[seen]
        idx = unpack(keys)
        # indexing by an array already copies; np.take gathers the (M,9) rows at 4x fancy indexing's speed
        return VoxelSnapshot(idx, self.n[keep], np.take(self.stats, keep, axis=0), self.zmin[keep],
                             self.zmax[keep], self.t_last[keep], self.res, self.centre_idx.copy())

    def memory_mb(self) -> float:
        arrays = (self.index, self.key, self.n, self.stats, self.zmin, self.zmax, self.t_last)
        return sum(a.nbytes for a in arrays) / 2**20
