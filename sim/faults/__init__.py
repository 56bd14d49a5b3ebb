"""Sensor faults that act on the simulator's outputs, scheduled in simulated time. ALTER is never told.
Importing the package registers every fault type (``sim.faults.fault.FAULTS``)."""

from sim.faults import camera, lidar, odometry  # noqa: F401  (each registers its fault types)
