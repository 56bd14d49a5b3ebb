"""The odometry history: poses by time, interpolated (linear translation, slerp rotation) for de-skewing
LiDAR points and for the trajectory that bounds where labels are trusted."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from alter.frames import PoseStamped


class PoseBuffer:
    """Append-only pose history, trimmed to the last ``keep_s`` seconds. Held in arrays that grow by doubling
    and are compacted when trimmed, so a lookup never converts the whole history."""

    def __init__(self, keep_s: float = 60.0) -> None:
        self.keep_s = keep_s
        self._tt = np.zeros(1024)
        self._TT = np.zeros((1024, 4, 4))
        self._lo = self._hi = 0

    @property
    def _t(self) -> np.ndarray:
        return self._tt[self._lo:self._hi]

    @property
    def _T(self) -> np.ndarray:
        return self._TT[self._lo:self._hi]

    def add(self, sample: PoseStamped) -> None:
        if self._hi > self._lo and sample.t <= self._tt[self._hi - 1]:
            raise ValueError(f"pose time went backwards or repeated: {sample.t} after {self._tt[self._hi - 1]}")
        if self._hi == len(self._tt):
            self._compact()
        self._tt[self._hi], self._TT[self._hi] = sample.t, sample.pose_base_in_world
        self._hi += 1
        if self._tt[self._hi - 1] - self._tt[self._lo] > self.keep_s * 1.5:
            self._lo += int(np.searchsorted(self._t, self._tt[self._hi - 1] - self.keep_s))

    def _compact(self) -> None:
        """Move the live poses to the front, doubling the arrays when they are more than half full."""
        n = self._hi - self._lo
        size = len(self._tt) * 2 if n > len(self._tt) // 2 else len(self._tt)
        tt, TT = np.zeros(size), np.zeros((size, 4, 4))
        tt[:n], TT[:n] = self._t, self._T
        self._tt, self._TT, self._lo, self._hi = tt, TT, 0, n

    def __len__(self) -> int:
        return self._hi - self._lo

    @property
    def latest_t(self) -> float:
        return float(self._tt[self._hi - 1]) if len(self) else -np.inf

    def times(self) -> np.ndarray:
        return self._t.copy()

    def positions(self) -> np.ndarray:
        """(K,3) base positions in the world."""
        return self._T[:, :3, 3].copy()

    def covers(self, t0: float, t1: float) -> bool:
        return len(self) > 0 and self._t[0] <= t0 and self._t[-1] >= t1

    def interpolate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base position (N,3) and rotation (N,3,3) at each time (clamped to the buffer's span)."""
        if not len(self):
            raise ValueError("no odometry yet: cannot place LiDAR points")
        t, T = self._t, self._T
        q = np.clip(np.asarray(times, float), t[0], t[-1])
        if len(t) == 1:
            return np.repeat(T[:1, :3, 3], len(q), 0), np.repeat(T[:1, :3, :3], len(q), 0)
        lo = min(max(int(np.searchsorted(t, q.min(), side="right")) - 1, 0), len(t) - 2)
        hi = min(int(np.searchsorted(t, q.max(), side="left")) + 1, len(t))
        hi = max(hi, lo + 2)
        ts, Ts = t[lo:hi], T[lo:hi]
        pos = np.stack([np.interp(q, ts, Ts[:, i, 3]) for i in range(3)], 1)
        rot = Slerp(ts, Rotation.from_matrix(Ts[:, :3, :3]))(q).as_matrix()
        return pos, rot

    def pose_at(self, t: float) -> np.ndarray:
        """T_world_base (4x4) at time t."""
        pos, rot = self.interpolate(np.array([t]))
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = rot[0], pos[0]
        return T

    def trajectory(self, t0: float, t1: float, spacing_m: float) -> np.ndarray:
        """(K,2) base xy between t0 and t1, thinned to about one point every ``spacing_m`` metres."""
        t = self._t
        sel = (t >= t0) & (t <= t1)
        xy = self._T[sel, :2, 3]
        if len(xy) < 2:
            return xy
        step = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
        keep = np.r_[True, np.diff(np.floor(step / spacing_m)) > 0]
        keep[-1] = True
        return xy[keep]
