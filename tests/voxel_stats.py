"""Vectorised per-voxel point statistics for tests (covariance eigenvalues, majority labels)."""

from __future__ import annotations

import numpy as np


def voxel_planarity(points: np.ndarray, labels: np.ndarray, size: float = 0.25, min_points: int = 5):
    """2 (l2 - l3) / l1 of each voxel's point covariance, with the voxel's majority label."""
    keys = np.floor(points / size).astype(np.int64)
    _, inv, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    centred = points - (np.floor(points / size) + 0.5) * size
    n = np.bincount(inv).astype(float)
    mean = np.stack([np.bincount(inv, centred[:, i]) for i in range(3)], 1) / n[:, None]
    cov = np.empty((len(n), 3, 3))
    for i in range(3):
        for j in range(i, 3):
            cov[:, i, j] = cov[:, j, i] = np.bincount(inv, centred[:, i] * centred[:, j]) / n - mean[:, i] * mean[:, j]
    lam = np.linalg.eigvalsh(cov)[:, ::-1]
    planarity = 2 * (lam[:, 1] - lam[:, 2]) / np.maximum(lam[:, 0], 1e-12)
    nlab = int(labels.max()) + 1
    votes = np.zeros((len(n), nlab), np.int64)
    np.add.at(votes, (inv, labels.astype(np.int64)), 1)
    keep = counts >= min_points
    return planarity[keep], votes.argmax(1)[keep]
