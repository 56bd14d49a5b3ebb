"""The fault types by name and the sensor each acts on: what a scenario may script, readable without the
fault implementations (and their imaging libraries) so that validating a file stays fast.
``sim.faults.schedule.FAULT_TYPES`` maps the same names to their classes (a test keeps the two equal)."""

from __future__ import annotations

FAULT_SENSORS = {
    "camera_dropout": "camera", "frozen_frame": "camera", "mud": "camera", "heavy_noise": "camera",
    "glare": "camera", "motion_blur": "camera", "water_droplets": "camera",
    "lidar_dropout": "lidar", "dead_rings": "lidar", "range_noise": "lidar", "dust": "lidar", "scan_delay": "lidar",
    "odometry_drift": "odometry", "odometry_jump": "odometry",
}


def fault_sensor(kind: str) -> str:
    """'camera', 'lidar' or 'odometry' for a fault type name; ValueError naming the known types otherwise."""
    try:
        return FAULT_SENSORS[kind]
    except (KeyError, TypeError):
        raise ValueError(f"unknown fault type {kind!r} (known: {', '.join(sorted(FAULT_SENSORS))})") from None
