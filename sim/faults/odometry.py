"""Odometry faults: a drift (a yaw and translation bias growing from the window's start) and a jump (a fixed
offset for the window). Both act on the reported pose only; when the window ends the pose is right again
(the estimator has relocalised)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from sim.faults.fault import Fault, fault_type
from sim.sensors.measurements import OdometrySample


def _offset(yaw_rad: float, dx: float, dy: float) -> np.ndarray:
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = dx, dy
    return T


@dataclass
class OdometryFault(Fault):
    """Base: ``error`` is the pose offset (4x4) after the given seconds of the window."""

    sensor = "odometry"

    def stamp(self, sample: OdometrySample) -> float:
        return sample.t

    def transform(self, sample: OdometrySample, rng: np.random.Generator) -> OdometrySample:
        E = self.error(sample.t - self.window.start_s)
        T = sample.pose_base_in_world.copy()
        T[:3, :3] = E[:3, :3] @ T[:3, :3]  # the heading turns about the vehicle, the position shifts
        T[:3, 3] += E[:3, 3]
        return dataclasses.replace(sample, pose_base_in_world=T)

    def error(self, elapsed_s: float) -> np.ndarray:
        raise NotImplementedError


@fault_type("odometry_drift")
class OdometryDrift(OdometryFault):
    """Bias growing at up to 2 deg/s of yaw and 0.5 m/s of translation (world frame) at severity 1."""

    def error(self, elapsed_s):
        s = self.severity * elapsed_s
        return _offset(np.deg2rad(2.0) * s, 0.5 * s, 0.25 * s)


@fault_type("odometry_jump")
class OdometryJump(OdometryFault):
    """A sudden offset of up to 3 m and 10 deg at severity 1, held for the window."""

    def error(self, elapsed_s):
        return _offset(np.deg2rad(10.0) * self.severity, 3.0 * self.severity, -1.5 * self.severity)

