"""Poses from a bag: a track of timed samples looked up at any instant, and chains of fixed transforms (the
tf tree's extrinsics)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

MAX_POSE_GAP_S = 0.5
"""A pose is interpolated only between samples at most twice this far apart (s); elsewhere there is none."""


class PoseTrack:
    """Poses sampled at integer-nanosecond stamps (the last sample at a stamp wins), looked up at any time:
    exact at a sample, interpolated between two at most ``2 * MAX_POSE_GAP_S`` apart (linear position, slerp
    rotation), else none."""

    def __init__(self, stamps_ns: list[int], poses: list[np.ndarray]) -> None:
        order = np.argsort(np.asarray(stamps_ns, np.int64), kind="stable")
        ns = np.asarray(stamps_ns, np.int64)[order]
        last = np.r_[ns[1:] != ns[:-1], True] if len(ns) else np.zeros(0, bool)
        self.ns = ns[last]
        self.T = np.asarray(poses, float).reshape(-1, 4, 4)[order][last]

    def __len__(self) -> int:
        return len(self.ns)

    def at(self, stamp_ns: int) -> np.ndarray | None:
        """T at the stamp, or None when it lies outside the samples or between two too far apart."""
        i = int(np.searchsorted(self.ns, stamp_ns))
        if i < len(self.ns) and self.ns[i] == stamp_ns:
            return self.T[i]
        if i == 0 or i == len(self.ns) or (self.ns[i] - self.ns[i - 1]) / 1e9 > 2 * MAX_POSE_GAP_S:
            return None
        a, b = self.ns[i - 1], self.ns[i]
        s = (stamp_ns - a) / (b - a)
        T = np.eye(4)
        T[:3, 3] = (1 - s) * self.T[i - 1][:3, 3] + s * self.T[i][:3, 3]
        rots = Rotation.from_matrix(np.stack([self.T[i - 1][:3, :3], self.T[i][:3, :3]]))
        T[:3, :3] = Slerp([0.0, 1.0], rots)(s).as_matrix()
        return T


def chain(edges: dict[tuple[str, str], np.ndarray], parent: str, child: str) -> np.ndarray | None:
    """T_parent_child through a tree of fixed transforms (each edge usable both ways), or None."""
    graph: dict[str, list[tuple[str, np.ndarray]]] = {}
    for (p, c), T in edges.items():
        graph.setdefault(p, []).append((c, T))
        graph.setdefault(c, []).append((p, np.linalg.inv(T)))
    seen, frontier = {parent}, [(parent, np.eye(4))]
    while frontier:
        frame, T = frontier.pop()
        if frame == child:
            return T
        for nxt, E in graph.get(frame, []):
            if nxt not in seen:
                seen.add(nxt)
                frontier.append((nxt, T @ E))
    return None
