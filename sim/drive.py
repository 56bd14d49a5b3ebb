"""A drive: the world, the ATV and its autopilot stepped in simulated time, with every sensor firing at
its own rate. ``Drive.run`` yields the measurements as they are delivered: through the drive's faults (a
camera frame keeps its clean render and truth beside the faulted image), late ones when they arrive. Nothing
here knows about ALTER.

Rates are whole numbers of physics steps (5 ms): odometry every 2 steps (100 Hz), a LiDAR sweep every 20
(10 Hz, cast over the 21 poses it spanned), a camera frame every ``1 / camera_hz`` seconds.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from sim.faults.schedule import FaultSchedule
from sim.sensors.camera import Camera, CameraSpec
from sim.sensors.delivery import Delivery
from sim.sensors.lidar import Lidar, LidarSpec
from sim.sensors.measurements import FrameWithTruth, LidarScan, Measurement, OdometrySample
from sim.sensors.odometry import Odometry, OdometrySpec
from sim.simulator import Simulator
from sim.truth import frame_truth
from sim.vehicle.atv import AtvSpec
from sim.vehicle.driver import DriverSpec, PurePursuitDriver
from sim.world.lighting import LightEvent, LightSchedule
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
    light: tuple[LightEvent, ...] = ()
    """Light and weather events (``sim/world/lighting.py``); none: the first biome's sky throughout."""


class DriveTap(Protocol):
    """What watches a drive without changing it (a recording): the drive once built, then every measurement
    as delivered, with the simulated time of its delivery (and, in a run, ALTER's pipeline)."""

    def started(self, drive: Drive) -> None: ...

    def measured(self, t: float, m: Measurement, pipe: Any = None) -> None: ...


class Drive:
    """Runs the autopilot along the trail and produces odometry, scans and frames, with ``faults`` (none by
    default) acting on them."""

    def __init__(self, world: World, spec: DriveSpec = DriveSpec(), faults: FaultSchedule | None = None) -> None:
        self.world, self.spec = world, spec
        cam = spec.camera
        # the offscreen framebuffer holds the camera's native image (1024x768 at the least)
        size = (1024, 768) if cam is None else (max(1024, cam.native_width), max(768, cam.native_height))
        self.sim = Simulator(world, spec.atv, *size)
        self.camera = Camera(self.sim.camera_view(), spec.camera) if spec.camera is not None else None
        box = self._lidar_box() if spec.lidar is not None else None
        self.lidar = Lidar(world, spec.lidar, box) if spec.lidar is not None else None
        self.light = LightSchedule(world.start_sky, spec.light)
        self.steps_per_odom = max(int(round(1.0 / (spec.odometry.rate_hz * self.sim.dt))), 1)
        self.steps_per_sweep = int(round((spec.lidar.sweep_s if spec.lidar else 0.1) / self.sim.dt))
        self.steps_per_frame = int(round(1.0 / (spec.camera_hz * self.sim.dt)))
        self.reset(spec.seed, faults)

    def reset(self, seed: int, faults: FaultSchedule | None = None) -> None:
        """Back to the start of the route at rest, with the sensors' random draws seeded from ``seed`` and
        ``faults`` (none by default) acting from now; the compiled world is kept (rebuilding it costs seconds)."""
        self.sim.reset()
        self.faults = faults if faults is not None else FaultSchedule()
        self.delivery = Delivery()
        seeds = np.random.SeedSequence([seed, 7]).spawn(4)
        self.driver = PurePursuitDriver(self.world.trail, self.spec.driver,
                                        rear_axle_offset_m=-self.spec.atv.wheelbase_m / 2)
        self.odometry = Odometry(self.spec.odometry, np.random.default_rng(seeds[0]))
        self.lidar_rng = np.random.default_rng(seeds[1])
        if self.camera is not None:
            self.camera.reset(np.random.default_rng(seeds[3]))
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
        [-1, 1]); return the measurements delivered at its end."""
        self._control(command)
        self.sim.step()
        self.step_index += 1
        if self.step_index % self.steps_per_odom == 0:
            self._send(self._odometry_now())
        if self.lidar is not None:
            for scan in self._lidar_step():
                self._send(scan)
        if self.camera is not None and self.step_index % self.steps_per_frame == 0:
            self._send(self._capture())
        return self.delivery.due(self.sim.time)

    def _send(self, m: Measurement) -> None:
        """Through the faults of its sensor into the delivery, ready now plus any lateness they add."""
        m, late = self._faulted(m)
        self.delivery.send(m.sensor, m, self.sim.time + late)

    def _faulted(self, m: Measurement) -> tuple[Measurement, float]:
        if not isinstance(m, FrameWithTruth):
            return self.faults.apply(m.sensor, m)
        frame, late = self.faults.apply("camera", m.frame)
        return FrameWithTruth(frame, m.truth, None if frame is m.frame else m.frame), late

    def _odometry_now(self) -> OdometrySample:
        return self.odometry.measure(self.sim.time, self.sim.chassis_pose(), self.sim.velocity())

    def observe_now(self) -> tuple[OdometrySample, FrameWithTruth | None]:
        """Odometry and (with a camera) a frame taken now, through the faults, outside the delivery: what an
        observation shows before the first step."""
        frame = self._faulted(self._capture())[0] if self.camera is not None else None
        return self._faulted(self._odometry_now())[0], frame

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

    def _capture(self) -> FrameWithTruth:
        """Render the camera now, under the light of now, with truth when enabled (no fault yet)."""
        self.camera.set_sky(self.light.at(self.sim.time))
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
