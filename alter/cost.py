"""The paper's traversability cost from LiDAR features, per voxel.

J = 10 where the pillar's object height f_h >= 1 m, else clip(6 - f_p + f_s, 0, 6) with
f_p = s_p * max(0, planarity - p_offset) and f_s = s_s * slope (m/m). Planarity lies in [0, 2], so with the
paper's literal scaling J could never fall below 4; s_p (and p_offset) stretch it so that a planar trail
costs about 0-1 and grass 4-6 (the values chosen are documented in the config and docs/method-notes.md). A voxel whose
planarity is unknown (too few points, even pooled) has no cost unless it is an obstacle.
"""

from __future__ import annotations

import cv2
import numpy as np

from alter.config import CostConfig
from alter.features import Features


def voxel_cost(f: Features, cfg: CostConfig) -> np.ndarray:
    """(M,) cost per voxel of the features' snapshot; NaN where unknown or outside the grid."""
    p = np.maximum(f.pillar, 0)
    inside = f.pillar >= 0
    fh = object_height_of_objects(f.object_height, f.res, cfg).ravel()[p]
    fs = cfg.s_s * f.slope.ravel()[p]
    fp = cfg.s_p * np.maximum(0.0, f.planarity - cfg.p_offset)
    j = np.clip(6.0 - fp + fs, 0.0, 6.0)
    j = np.where(np.isfinite(fh) & (fh >= cfg.h_thresh_m), 10.0, j)
    return np.where(inside, j, np.nan).astype(np.float32)


def object_height_of_objects(height: np.ndarray, res: float, cfg: CostConfig) -> np.ndarray:
    """(G,G) object height (m) where pillars standing ``inflate_min_m`` above the ground within
    ``inflate_m`` of an obstacle pillar (>= ``h_thresh_m``) take the obstacle's threshold height: the flanks
    of a bush or a rock belong to the object, though their own tallest point is lower."""
    if cfg.inflate_m <= 0:
        return height
    r = max(int(round(cfg.inflate_m / res)), 1)
    disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    seen = np.nan_to_num(height, nan=0.0)
    near = cv2.dilate((seen >= cfg.h_thresh_m).astype(np.uint8), disk) > 0
    flank = near & (seen >= cfg.inflate_min_m)
    return np.where(flank, np.maximum(height, cfg.h_thresh_m), height)
