"""Odometry: the vehicle's pose stream (100 Hz by default), exact or with a random-walk error.

The noisy mode models a drifting state estimator: the yaw error and the planar position error each follow
a random walk whose spread grows with the square root of time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.sensors.measurements import OdometrySample


@dataclass(frozen=True)
class OdometrySpec:
    """Rate (Hz) and error model; zero noise gives the true pose."""

    rate_hz: float = 100.0
    yaw_noise_deg_per_sqrt_s: float = 0.0
    position_noise_m_per_sqrt_s: float = 0.0


class Odometry:
    """Turns true chassis poses into (possibly noisy) odometry samples."""

    def __init__(self, spec: OdometrySpec, rng: np.random.Generator) -> None:
        self.spec, self.rng = spec, rng
        self._yaw_err = 0.0
        self._xy_err = np.zeros(2)
        self._last_t: float | None = None

    @property
    def noisy(self) -> bool:
        return self.spec.yaw_noise_deg_per_sqrt_s > 0 or self.spec.position_noise_m_per_sqrt_s > 0

    def measure(self, t: float, T_true: np.ndarray, velocity: np.ndarray) -> OdometrySample:
        """One sample of the pose estimate at time t."""
        if not self.noisy:
            return OdometrySample(t, T_true.copy(), velocity.copy())
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        self._yaw_err += np.radians(self.spec.yaw_noise_deg_per_sqrt_s) * np.sqrt(dt) * self.rng.normal()
        self._xy_err += self.spec.position_noise_m_per_sqrt_s * np.sqrt(dt) * self.rng.normal(size=2)
        c, s = np.cos(self._yaw_err), np.sin(self._yaw_err)
        E = np.eye(4)
        E[:2, :2] = [[c, -s], [s, c]]
        E[:2, 3] = self._xy_err
        return OdometrySample(t, E @ T_true, velocity.copy())
