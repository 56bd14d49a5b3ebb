"""A drive: the world, the ATV and its autopilot stepped in simulated time, with every sensor firing at
its own rate. ``Drive.run`` yields the measurements in time order; nothing here knows about ALTER.

Rates are whole numbers of physics steps (5 ms): odometry every 2 steps (100 Hz), a LiDAR sweep every 20
(10 Hz, cast over the 21 poses it spanned), a camera frame every ``1 / camera_hz`` seconds.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from sim.sensors.camera import Camera, CameraFrame, CameraSpec
from sim.sensors.lidar import Lidar, LidarScan, LidarSpec
from sim.sensors.odometry import Odometry, OdometrySample, OdometrySpec
from sim.simulator import Simulator
from sim.truth import FrameTruth, frame_truth
from sim.vehicle.atv import AtvSpec
from sim.vehicle.driver import DriverSpec, PurePursuitDriver
from sim.world.world import World


@dataclass(frozen=True)
class DriveSpec:
    """Which sensors run and how often; the vehicle and its autopilot."""

    camera_hz: float = 2.0
    camera: CameraSpec | None = field(default_factory=CameraSpec)
    lidar: LidarSpec | None = field(default_factory=LidarSpec)
    odometry: OdometrySpec = field(default_factory=OdometrySpec)
    truth: bool = True
    atv: AtvSpec = field(default_factory=AtvSpec)
    driver: DriverSpec = field(default_factory=DriverSpec)
    seed: int = 0


@dataclass(frozen=True)
class FrameWithTruth:
    """A camera frame and its perfect truth (the truth stays on the simulator's side)."""

    frame: CameraFrame
    truth: FrameTruth | None


Measurement = OdometrySample | LidarScan | FrameWithTruth


class Drive:
    """Runs the autopilot along the trail and produces odometry, scans and frames."""

    def __init__(self, world: World, spec: DriveSpec = DriveSpec()) -> None:
        self.world, self.spec = world, spec
        cam = spec.camera
        # the offscreen framebuffer holds the camera's native image (1024x768 at the least)
        size = (1024, 768) if cam is None else (max(1024, cam.native_width), max(768, cam.native_height))
        self.sim = Simulator(world, spec.atv, *size)
        self.camera = Camera(self.sim, spec.camera) if spec.camera is not None else None
        box = self._lidar_box() if spec.lidar is not None else None
        self.lidar = Lidar(world, spec.lidar, box) if spec.lidar is not None else None
        self.steps_per_odom = max(int(round(1.0 / (spec.odometry.rate_hz * self.sim.dt))), 1)
        self.steps_per_sweep = int(round((spec.lidar.sweep_s if spec.lidar else 0.1) / self.sim.dt))
        self.steps_per_frame = int(round(1.0 / (spec.camera_hz * self.sim.dt)))
        self.reset(spec.seed)

    def reset(self, seed: int) -> None:
        """Back to the start of the route at rest, with the sensors' random draws seeded from ``seed``; the
        compiled world is kept (rebuilding it costs seconds)."""
        self.sim.reset()
        seeds = np.random.SeedSequence([seed, 7]).spawn(3)
        self.driver = PurePursuitDriver(self.world.trail, self.spec.driver,
                                        rear_axle_offset_m=-self.spec.atv.wheelbase_m / 2)
        self.odometry = Odometry(self.spec.odometry, np.random.default_rng(seeds[0]))
        self.lidar_rng = np.random.default_rng(seeds[1])
        self.step_index = 0
        self._sweep_t: list[float] = []
        self._sweep_T: list[np.ndarray] = []
        self._prev_end: tuple[float, np.ndarray] | None = None
        """The last pose of the previous sweep, so consecutive sweeps share their boundary instant."""
        self.max_cross_track_m = 0.0

    def _lidar_box(self) -> tuple[np.ndarray, np.ndarray]:
        T_box, half = self.sim.body_box()
        return np.linalg.inv(self.sim.lidar_pose()) @ T_box, half

    @property
    def route_position_m(self) -> float:
        """Arc length (m) of the trail point nearest the vehicle."""
        return float(self.world.trail.s[self.driver._last_index])

    def finished(self) -> bool:
        return self.route_position_m >= self.world.spec.route.length_m

    def _control(self, command: tuple[float, float] | None) -> None:
        T = self.sim.chassis_pose()
        if command is None:
            command = self.driver.act(T, self.sim.speed(), self.sim.dt)
        self.sim.command(*command)
        cte = abs(self.driver.cross_track_error(T[:2, 3]))
        self.max_cross_track_m = max(self.max_cross_track_m, cte)

    def step(self, command: tuple[float, float] | None = None) -> list[Measurement]:
        """Advance one physics step, steered by the autopilot or by ``command`` (curvature 1/m, effort in
        [-1, 1]); return the measurements that fall due at its end."""
        self._control(command)
        self.sim.step()
        self.step_index += 1
        out: list[Measurement] = []
        if self.step_index % self.steps_per_odom == 0:
            out.append(self.odometry.measure(self.sim.time, self.sim.chassis_pose(), self.sim.velocity()))
        if self.lidar is not None:
            out.extend(self._lidar_step())
        if self.camera is not None and self.step_index % self.steps_per_frame == 0:
            out.append(self.capture())
        return out

    def _lidar_step(self) -> list[LidarScan]:
        self._sweep_t.append(self.sim.time)
        self._sweep_T.append(self.sim.lidar_pose())
        if self.step_index % self.steps_per_sweep != 0:
            return []
        times, poses = np.array(self._sweep_t), np.array(self._sweep_T)
        if self._prev_end is not None:
            times, poses = np.concatenate([[self._prev_end[0]], times]), np.concatenate([[self._prev_end[1]], poses])
        self._prev_end = (times[-1], poses[-1])
        self._sweep_t, self._sweep_T = [], []
        return [self.lidar.scan(times, poses, float(times[0]), self.lidar_rng)]

    def capture(self) -> FrameWithTruth:
        """Render the camera now, with truth when enabled."""
        frame = self.camera.render()
        truth = None
        if self.spec.truth:
            h, w = frame.image.shape[:2]
            truth = frame_truth(self.world, frame.K, frame.pose_camera_in_world, w, h, self.sim.body_box())
        return FrameWithTruth(frame, truth)

    def run(self, seconds: float) -> Iterator[Measurement]:
        """Yield measurements for ``seconds`` of simulated time, or until the route is done."""
        end = self.step_index + int(round(seconds / self.sim.dt))
        while self.step_index < end and not self.finished():
            yield from self.step()
            if self.sim.is_rolled():
                raise RuntimeError(f"the ATV rolled over at t={self.sim.time:.2f} s")

    def close(self) -> None:
        if self.camera is not None:
            self.camera.close()
