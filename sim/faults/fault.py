"""What every fault is: a transform of one sensor's measurements, ``apply(measurement, rng)``, acting inside
its window (simulated seconds, end excluded) with a severity in [0, 1], and possibly making the measurement
late. Each fault type registers itself under the name a scenario uses (``@fault_type("mud")``): adding one
is writing its class."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import numpy as np

F = TypeVar("F", bound=type)

FAULTS: dict[str, type[Fault]] = {}
"""Every fault type by name (filled as ``sim.faults`` imports its sensor modules)."""


def fault_type(name: str) -> Callable[[F], F]:
    """Register a fault class under ``name`` (what a scenario's ``type`` field says)."""
    def register(cls: F) -> F:
        if name in FAULTS:
            raise ValueError(f"fault type {name!r} is registered twice ({FAULTS[name].__name__}, {cls.__name__})")
        cls.name = name
        FAULTS[name] = cls
        return cls
    return register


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
    """A window and a severity (checked here, once for all sensors). A sensor's base class says which sensor
    (``sensor``), which instant of a measurement the window judges (``stamp``) and how a fault changes one
    (``transform``); ``lateness`` is how many seconds later than taken it is delivered (0 for most)."""

    window: FaultWindow
    severity: float = 1.0
    sensor: ClassVar[str] = ""
    name: ClassVar[str] = ""

    def __post_init__(self) -> None:
        if not 0.0 <= self.severity <= 1.0:
            raise ValueError(f"{type(self).__name__}: severity must lie in [0, 1], got {self.severity}")

    def apply(self, measurement: Any, rng: np.random.Generator) -> Any:
        """The measurement as this fault delivers it: changed while the window is active, else as it was."""
        return self.transform(measurement, rng) if self.window.active(self.stamp(measurement)) else measurement

    def lateness(self, measurement: Any) -> float:
        """Seconds the measurement arrives after it was taken (for a fault that delays its stream)."""
        return 0.0

    def stamp(self, measurement: Any) -> float:
        raise NotImplementedError

    def transform(self, measurement: Any, rng: np.random.Generator) -> Any:
        raise NotImplementedError
