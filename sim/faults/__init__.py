"""Sensor faults that act on the simulator's outputs, scheduled in simulated time. ALTER is never told."""
