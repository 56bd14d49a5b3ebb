"""Geometry shared by the sensors and the truth: rays against oriented boxes."""

from __future__ import annotations

import numpy as np


def ray_box_distance(T_box_from_frame: np.ndarray, half: np.ndarray, dirs: np.ndarray,
                     origin: np.ndarray | None = None) -> np.ndarray:
    """Slab test: distance along unit rays from ``origin`` (default the frame origin) to an oriented box
    (inf where missed)."""
    o = T_box_from_frame[:3, 3] if origin is None else T_box_from_frame[:3, :3] @ origin + T_box_from_frame[:3, 3]
    d = dirs @ T_box_from_frame[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (-half - o) / d
        t2 = (half - o) / d
    near = np.nanmax(np.minimum(t1, t2), axis=1)
    far = np.nanmin(np.maximum(t1, t2), axis=1)
    return np.where((far >= np.maximum(near, 0)) & (far > 0), np.maximum(near, 0), np.inf)
