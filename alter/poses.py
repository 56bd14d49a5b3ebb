"""The odometry history: poses by time, interpolated (linear translation, slerp rotation) for de-skewing
LiDAR points and for the trajectory that bounds where labels are trusted."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from alter.frames import PoseStamped


class PoseBuffer:
    """Append-only pose history, trimmed to the last ``keep_s`` seconds."""

    def __init__(self, keep_s: float = 60.0) -> None:
        self.keep_s = keep_s
        self._t: list[float] = []
        self._T: list[np.ndarray] = []

    def add(self, sample: PoseStamped) -> None:
        if self._t and sample.t <= self._t[-1]:
            raise ValueError(f"pose time went backwards or repeated: {sample.t} after {self._t[-1]}")
        self._t.append(float(sample.t))
        self._T.append(sample.pose_base_in_world)
        if self._t[-1] - self._t[0] > self.keep_s * 1.5:
            cut = int(np.searchsorted(self._t, self._t[-1] - self.keep_s))
            del self._t[:cut], self._T[:cut]

    def __len__(self) -> int:
        return len(self._t)

    @property
    def latest_t(self) -> float:
        return self._t[-1] if self._t else -np.inf

    def times(self) -> np.ndarray:
        return np.asarray(self._t)

    def positions(self) -> np.ndarray:
        """(K,3) base positions in the world."""
        return np.array([T[:3, 3] for T in self._T]).reshape(-1, 3)

    def covers(self, t0: float, t1: float) -> bool:
        return bool(self._t) and self._t[0] <= t0 and self._t[-1] >= t1

    def interpolate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Base position (N,3) and rotation (N,3,3) at each time (clamped to the buffer's span)."""
        if not self._t:
            raise ValueError("no odometry yet: cannot place LiDAR points")
        t = np.asarray(self._t)
        q = np.clip(np.asarray(times, float), t[0], t[-1])
        T = np.asarray(self._T)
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
        t = np.asarray(self._t)
        sel = (t >= t0) & (t <= t1)
        xy = np.array([self._T[i][:2, 3] for i in np.nonzero(sel)[0]]).reshape(-1, 2)
        if len(xy) < 2:
            return xy
        step = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
        keep = np.r_[True, np.diff(np.floor(step / spacing_m)) > 0]
        keep[-1] = True
        return xy[keep]
