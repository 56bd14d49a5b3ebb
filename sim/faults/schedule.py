"""A scenario's faults, applied to each sensor's outputs in time order. Faults of different sensors compose
(mud during a drift); two faults of one sensor may not overlap unless the schedule allows it. Every random
draw comes from a generator seeded from the scenario seed, one stream per sensor."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sim.faults.fault import FAULTS, Fault, FaultWindow
from sim.inputs import check_fields, check_number, show
from sim.sensors.measurements import SENSORS

FAULT_FIELDS = ("type", "start_s", "end_s", "severity", "delay_s")
"""What a fault spec may hold; the first three are required, ``delay_s`` is for ``scan_delay`` only."""
MAX_DELAY_S = 10.0
"""Longest ``scan_delay`` (s), as in the scenario schema."""
MAX_FAULTS = 256
"""Most faults one schedule may hold (overlaps are checked pairwise)."""


def validate_fault_spec(spec: Any, where: str = "fault") -> dict[str, Any]:
    """A fault spec (``type``, ``start_s``, ``end_s`` in simulated seconds, optional ``severity`` in [0, 1]
    and, for ``scan_delay``, ``delay_s`` in [0, 10] s) checked and with float values; a one-line
    ValueError naming ``where`` and the field otherwise."""
    if not isinstance(spec, Mapping):
        raise ValueError(f"{where}: must be a dict with {', '.join(FAULT_FIELDS)}, got {show(spec)}")
    check_fields(where, spec, FAULT_FIELDS, FAULT_FIELDS[:3])
    kind = spec["type"]
    if not isinstance(kind, str) or kind not in FAULTS:
        raise ValueError(f"{where}.type: unknown fault type {show(kind)} (known: {', '.join(sorted(FAULTS))})")
    out = {"type": kind, "start_s": check_number(f"{where}.start_s", spec["start_s"], 0.0, unit="s")}
    out["end_s"] = check_number(f"{where}.end_s", spec["end_s"], 0.0, unit="s")
    if out["end_s"] <= out["start_s"]:
        raise ValueError(f"{where}.end_s: must be after start_s ({out['start_s']:g} s), got {out['end_s']:g}")
    if "severity" in spec:
        out["severity"] = check_number(f"{where}.severity", spec["severity"], 0.0, 1.0)
    if "delay_s" in spec and kind != "scan_delay":
        raise ValueError(f"{where}.delay_s: applies to scan_delay only, not {kind}")
    if spec.get("delay_s") is not None:
        out["delay_s"] = check_number(f"{where}.delay_s", spec["delay_s"], 0.0, MAX_DELAY_S, unit="s")
    return out


def sensor_of(kind: str) -> str:
    """'camera', 'lidar' or 'odometry' for a fault type name."""
    if kind not in FAULTS:
        raise ValueError(f"unknown fault type {kind!r} (known: {', '.join(sorted(FAULTS))})")
    return FAULTS[kind].sensor


def make_fault(kind: str, start_s: float, end_s: float, severity: float = 1.0, **extra) -> Fault:
    """A fault object from its type name and window."""
    sensor_of(kind)  # names the known types when ``kind`` is not one
    return FAULTS[kind](FaultWindow(start_s, end_s), severity, **extra)


@dataclass
class FaultSchedule:
    """The faults of a drive, each applied to its sensor's measurements in time order."""

    faults: list[Fault] = field(default_factory=list)
    seed: int = 0
    allow_overlap: bool = False

    def __post_init__(self) -> None:
        self.by_sensor = {s: [f for f in self.faults if f.sensor == s] for s in SENSORS}
        if not self.allow_overlap:
            for name, faults in self.by_sensor.items():
                for i, a in enumerate(faults):
                    for b in faults[i + 1:]:
                        if a.window.overlaps(b.window):
                            raise ValueError(f"{name} faults {type(a).__name__} and {type(b).__name__} overlap "
                                             f"({a.window.start_s}-{a.window.end_s} s, {b.window.start_s}-"
                                             f"{b.window.end_s} s)")
        seeds = np.random.SeedSequence([self.seed, 31]).spawn(3)
        self._rng = {k: np.random.default_rng(s) for k, s in zip(("camera", "lidar", "odometry"), seeds, strict=True)}

    @classmethod
    def from_specs(cls, specs: list[dict], seed: int = 0, allow_overlap: bool = False) -> FaultSchedule:
        """From dicts with ``type``, ``start_s``, ``end_s`` and optional ``severity`` / ``delay_s``; each is
        checked first (``validate_fault_spec``), so a bad one is a ValueError naming ``faults[i]``."""
        if not isinstance(specs, list | tuple):
            raise ValueError(f"faults: must be a list of fault dicts, got {type(specs).__name__} {show(specs)}")
        if len(specs) > MAX_FAULTS:
            raise ValueError(f"faults: at most {MAX_FAULTS} faults, got {len(specs)}")
        faults = []
        for i, spec in enumerate(specs):
            clean = validate_fault_spec(spec, f"faults[{i}]")
            faults.append(make_fault(clean.pop("type"), **clean))
        try:
            return cls(faults, seed=seed, allow_overlap=allow_overlap)
        except ValueError as exc:
            raise ValueError(f"faults: {exc}") from None

    def windows(self) -> list[tuple[str, FaultWindow]]:
        """(type name, window) of every fault, by start time."""
        return sorted(((f.name, f.window) for f in self.faults), key=lambda x: x[1].start_s)

    def apply(self, sensor: str, measurement: Any) -> tuple[Any, float]:
        """One measurement of ``sensor`` as its faults deliver it, and how late (s) it arrives."""
        late = 0.0
        for f in self.by_sensor[sensor]:
            measurement = f.apply(measurement, self._rng[sensor])
            late = max(late, f.lateness(measurement))
        return measurement, late
