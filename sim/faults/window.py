"""When a fault acts: from ``start_s`` to ``end_s`` in simulated seconds (end excluded)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FaultWindow:
    start_s: float
    end_s: float

    def __post_init__(self) -> None:
        if not self.end_s > self.start_s >= 0:
            raise ValueError(f"a fault needs 0 <= start_s < end_s, got {self.start_s}, {self.end_s}")

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.end_s

    def overlaps(self, other: FaultWindow) -> bool:
        return self.start_s < other.end_s and other.start_s < self.end_s


@dataclass
class Fault:
    """What every fault holds: its window and a severity in [0, 1] (checked here, once for all sensors)."""

    window: FaultWindow
    severity: float = 1.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.severity <= 1.0:
            raise ValueError(f"{type(self).__name__}: severity must lie in [0, 1], got {self.severity}")
