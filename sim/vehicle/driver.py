"""The autopilot: pure pursuit on the trail centreline plus a speed controller.

Pure pursuit steers the rear axle toward a point one look-ahead distance down the trail (curvature
2 sin(alpha) / L). The speed target is the cruise speed capped by the lateral acceleration the upcoming
curvature allows; a PI loop turns the speed error into drive or brake effort.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.world.route import Trail


@dataclass(frozen=True)
class DriverSpec:
    """Gains and limits (metres, seconds)."""

    target_speed_mps: float = 12.0
    max_lateral_accel_mps2: float = 4.0
    lookahead_gain_s: float = 0.45
    min_lookahead_m: float = 5.0
    max_lookahead_m: float = 14.0
    preview_m: float = 35.0
    """How far ahead the speed controller looks for curvature."""
    kp: float = 0.35
    ki: float = 0.08


class PurePursuitDriver:
    """Follows a trail; ``act`` returns (curvature 1/m, effort in [-1, 1])."""

    def __init__(self, trail: Trail, spec: DriverSpec = DriverSpec(), rear_axle_offset_m: float = -1.2) -> None:
        self.trail, self.spec = trail, spec
        self.rear = rear_axle_offset_m
        self._integral = 0.0
        self._last_index = int(trail.index_at(0.0))

    def nearest_index(self, xy: np.ndarray) -> int:
        """Nearest centreline sample, searched forward from the last one (the trail never loops back)."""
        lo = max(self._last_index - 20, 0)
        hi = min(self._last_index + 400, len(self.trail.s))
        d = np.linalg.norm(self.trail.xy[lo:hi] - xy, axis=1)
        self._last_index = lo + int(np.argmin(d))
        return self._last_index

    def cross_track_error(self, xy: np.ndarray) -> float:
        """Signed lateral offset (m, + left) of a point from the centreline."""
        i = self.nearest_index(xy)
        h = self.trail.heading[i]
        rel = xy - self.trail.xy[i]
        return float(-rel[0] * np.sin(h) + rel[1] * np.cos(h))

    def target_speed(self, index: int) -> float:
        """Cruise speed capped by the sharpest curvature in the preview window."""
        n = int(self.spec.preview_m / self.trail.ds)
        kappa = np.abs(self.trail.curvature[index:index + n]).max(initial=1e-6)
        return float(min(self.spec.target_speed_mps, np.sqrt(self.spec.max_lateral_accel_mps2 / kappa)))

    def act(self, T_world_chassis: np.ndarray, speed: float, dt: float) -> tuple[float, float]:
        """Steering curvature and effort for the current pose and speed."""
        R, p = T_world_chassis[:3, :3], T_world_chassis[:3, 3]
        fwd = R[:2, 0] / max(np.linalg.norm(R[:2, 0]), 1e-9)
        rear = p[:2] + fwd * self.rear
        i = self.nearest_index(p[:2])
        look = float(np.clip(self.spec.lookahead_gain_s * speed, self.spec.min_lookahead_m,
                             self.spec.max_lookahead_m))
        goal = self.trail.xy[min(i + int(look / self.trail.ds), len(self.trail.s) - 1)]
        rel = goal - rear
        alpha = np.arctan2(rel[1], rel[0]) - np.arctan2(fwd[1], fwd[0])
        curvature = 2.0 * np.sin(alpha) / max(np.linalg.norm(rel), 1e-3)
        err = self.target_speed(i) - speed
        self._integral = float(np.clip(self._integral + err * dt, -4.0, 4.0))
        effort = self.spec.kp * err + self.spec.ki * self._integral
        return float(curvature), float(np.clip(effort, -1.0, 1.0))
