"""The Velodyne VLP-32C's geometry and timing, from its user manual (laser table and firing sequence).

Laser id -> vertical angle and azimuth offset (degrees), as in the manual's table (VeloView's VLP-32c
calibration agrees). Lasers fire in pairs (ids 2k and 2k+1 together) every 2.304 us; the 16 pairs make
one 55.296 us firing cycle, after which the next cycle starts at the next azimuth.
"""

from __future__ import annotations

import numpy as np

ELEVATION_DEG = np.array([
    -25.0, -1.0, -1.667, -15.639, -11.31, 0.0, -0.667, -8.843,
    -7.254, 0.333, -0.333, -6.148, -5.333, 1.333, 0.667, -4.0,
    -4.667, 1.667, 1.0, -3.667, -3.333, 3.333, 2.333, -2.667,
    -3.0, 7.0, 4.667, -2.333, -2.0, 15.0, 10.333, -1.333,
])
"""Vertical angle of each laser id 0..31 (degrees, + up)."""

AZIMUTH_OFFSET_DEG = np.array([
    1.4, -4.2, 1.4, -1.4, 1.4, -1.4, 4.2, -1.4,
    1.4, -4.2, 1.4, -1.4, 4.2, -1.4, 4.2, -1.4,
    1.4, -4.2, 1.4, -4.2, 4.2, -1.4, 1.4, -1.4,
    1.4, -1.4, 1.4, -4.2, 4.2, -1.4, 1.4, -1.4,
])
"""Azimuth (rotational) offset of each laser id (degrees), added to the firing azimuth."""

N_LASERS = 32
FIRING_INTERVAL_S = 2.304e-6
CYCLE_S = 55.296e-6
MAX_RANGE_M = 200.0
RANGE_RESOLUTION_M = 0.004


def firing_offset_s(laser_id: np.ndarray) -> np.ndarray:
    """Time of each laser's firing within its cycle (s): pairs (2k, 2k+1) fire together at k * 2.304 us."""
    return (np.asarray(laser_id) // 2) * FIRING_INTERVAL_S


def cycles_per_sweep(rpm: float) -> int:
    """Whole firing cycles in one revolution (1808 at 600 rpm, so 57,856 points per sweep)."""
    return int((60.0 / rpm) / CYCLE_S)


def rings_by_elevation() -> np.ndarray:
    """Laser ids sorted from the lowest to the highest beam (row order of a range image)."""
    return np.argsort(ELEVATION_DEG, kind="stable")
