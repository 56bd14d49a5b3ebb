"""When measurements reach the consumer: each sensor's stream is delivered in the order it was taken, at the
time it became ready (taken, plus any lateness a fault adds); nothing overtakes a late measurement of its own
stream. What falls due in one physics step leaves in ``SENSORS`` order (odometry, lidar, camera)."""

from __future__ import annotations

from collections import deque
from typing import Any

from sim.sensors.measurements import SENSORS

EPS_S = 1e-9
"""Slack (s) when comparing a ready time with the clock, so float sums of time steps do not hold one back."""


class Delivery:
    """Per-sensor queues of (release time, measurement)."""

    def __init__(self) -> None:
        self._queues: dict[str, deque[tuple[float, Any]]] = {s: deque() for s in SENSORS}
        self._last: dict[str, float] = {s: float("-inf") for s in SENSORS}

    def send(self, sensor: str, measurement: Any, ready_s: float) -> None:
        """Queue a measurement that becomes deliverable at ``ready_s`` (simulated seconds), behind its stream."""
        self._last[sensor] = max(ready_s, self._last[sensor])
        self._queues[sensor].append((self._last[sensor], measurement))

    def due(self, now_s: float) -> list[Any]:
        """Every measurement deliverable by ``now_s``, stream by stream, each in the order taken."""
        out = []
        for queue in self._queues.values():
            while queue and queue[0][0] <= now_s + EPS_S:
                out.append(queue.popleft()[1])
        return out
