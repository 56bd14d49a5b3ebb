"""Camera faults: each turns a rendered frame into what a failing camera would deliver while it is active."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sim.sensors.camera import CameraFrame


@dataclass(frozen=True)
class CameraDropout:
    """Black frames from ``start_s`` to ``end_s`` (simulated seconds, end excluded): the paper's View Drop."""

    start_s: float
    end_s: float

    def __post_init__(self) -> None:
        if not self.end_s > self.start_s >= 0:
            raise ValueError(f"camera dropout needs 0 <= start_s < end_s, got {self.start_s}, {self.end_s}")

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.end_s

    def apply(self, frame: CameraFrame) -> CameraFrame:
        """The frame as delivered: black while active, untouched otherwise."""
        if not self.active(frame.t):
            return frame
        return dataclasses.replace(frame, image=np.zeros_like(frame.image))


def apply_camera_faults(faults: list[CameraDropout], frame: CameraFrame) -> CameraFrame:
    """Every scheduled camera fault applied in order."""
    for fault in faults:
        frame = fault.apply(frame)
    return frame
