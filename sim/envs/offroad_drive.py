"""``AlterSim/OffroadDrive-v0``: drive the ATV down a procedural offroad trail from its camera, LiDAR and
odometry, rewarded for progress along the trail and charged for the true cost of what it drives over.

The world is rebuilt only when the route or the world seed changes (a build costs seconds); otherwise a
reset puts the vehicle back at the trail's start. Faults given in ``reset`` options corrupt the
observations exactly as in a scenario; the reward and ``info`` always use the truth.

Observation (a ``Dict``; keys of switched-off sensors are absent):

- ``image``: (H, W, 3) uint8 RGB from the front camera, taken at the end of the step;
- ``lidar``: (32, 1800) float32 ranges (m) of the newest delivered sweep, rows from the lowest beam up,
  columns by azimuth clockwise from behind the vehicle; 0 where there was no return;
- ``state``: (9,) float32 odometry (``STATE_FIELDS``): position (m), roll/pitch/yaw (rad), world velocity
  (m/s).

Action: (2,) float32 in [-1, 1]: steering (+1 = tightest left turn) and throttle (+) / brake (-).

Reward per step: ``progress_weight`` x metres gained along the trail - ``cost_weight`` x the mean true
cost (0..10) under the four wheels x step seconds - ``crash_penalty`` on a crash or rollover. Each term is
in ``info`` (``reward_progress``, ``reward_cost``, ``reward_crash``).

Episodes end (``terminated``) on a crash (the body box reaches a surface of high cost: a tree, a rock or
bush of 1 m or more, a bank over 35 degrees), a rollover, leaving the built terrain, or the route's end
(``info["termination"]`` says which), and are truncated at ``time_limit_s`` of simulated time. ``info``
also carries the true chassis pose (4x4), the camera pose, and the truth maps of the camera frame
(``info["truth"]``: surface, range_m, depth_m, traversability, cost; costs there and in ``wheel_cost`` are
``NO_COST`` = -1 where there is none, so that infos compare equal).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.drive import Drive, DriveSpec, FrameWithTruth
from sim.faults.schedule import FaultSchedule
from sim.sensors import vlp32c
from sim.sensors.camera import Camera, CameraSpec
from sim.sensors.lidar import LidarScan, LidarSpec
from sim.sensors.odometry import OdometrySample
from sim.vehicle.contact import HIGH_COST, ground_cost, obstacle_cost
from sim.world.biome import load_biome
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec

STATE_FIELDS = ("x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "yaw_rad", "vx_mps", "vy_mps", "vz_mps")
STATE_LIMITS = np.array([1e5] * 3 + [np.pi] * 3 + [100.0] * 3, np.float32)
"""Bounds of the state: metres, radians, metres per second."""
LIDAR_COLUMNS = 1800
NO_COST = -1.0
"""Costs in ``info`` are 0..10; this marks pixels with none (sky, own vehicle) and wheels over no ground."""


def state_vector(sample: OdometrySample) -> np.ndarray:
    """(9,) float32 odometry state in ``STATE_FIELDS`` order."""
    R, p = sample.pose_base_in_world[:3, :3], sample.pose_base_in_world[:3, 3]
    roll = np.arctan2(R[2, 1], R[2, 2])
    pitch = np.arcsin(-np.clip(R[2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[1, 0], R[0, 0])
    return np.concatenate([p, [roll, pitch, yaw], sample.velocity_world]).astype(np.float32)


def parse_route(options: dict, default_biome: str, default_m: float) -> tuple[Segment, ...]:
    """The route of ``reset`` options: ``route`` (a list of ``{"biome", "length_m"}``) or ``biome``."""
    if "route" in options and "biome" in options:
        raise ValueError("reset options: give 'biome' or 'route', not both")
    raw = options.get("route", [{"biome": options.get("biome", default_biome), "length_m": default_m}])
    if not isinstance(raw, list | tuple) or not raw:
        raise ValueError(f"reset options: 'route' must be a non-empty list of segments, got {raw!r}")
    segments = []
    for i, seg in enumerate(raw):
        if not isinstance(seg, dict) or set(seg) != {"biome", "length_m"}:
            raise ValueError(f"reset options: route[{i}] must be {{'biome': NAME, 'length_m': METRES}}, got {seg!r}")
        load_biome(seg["biome"])
        segments.append(Segment(str(seg["biome"]), float(seg["length_m"])))
    return tuple(segments)


class OffroadDriveEnv(gym.Env):
    """The ATV on a procedural trail, seen through its own sensors (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, biome: str = "forest", route_m: float = 300.0, width: int = 128, height: int = 96,
                 camera: bool = True, lidar: bool = True, truth: bool = True, control_hz: float = 10.0,
                 time_limit_s: float = 60.0, progress_weight: float = 1.0, cost_weight: float = 1.0,
                 crash_penalty: float = 100.0, world_seed: int | None = None, corridor_m: float = 70.0,
                 render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        if width < 16 or height < 16 or control_hz <= 0 or time_limit_s <= 0 or route_m <= 0:
            raise ValueError("width and height must be at least 16 pixels; control_hz, time_limit_s, route_m > 0")
        load_biome(biome)
        self.biome, self.route_m, self.world_seed, self.corridor_m = biome, route_m, world_seed, corridor_m
        self.use_camera, self.use_lidar, self.use_truth = camera, lidar, truth and camera
        self.time_limit_s, self.render_mode = time_limit_s, render_mode
        self.progress_weight, self.cost_weight, self.crash_penalty = progress_weight, cost_weight, crash_penalty
        self.metadata = dict(self.metadata, render_fps=control_hz)
        self.camera_spec = CameraSpec.for_output(width, height)
        self.drive_spec = DriveSpec(camera_hz=control_hz, camera=self.camera_spec if camera else None,
                                    lidar=LidarSpec() if lidar else None, truth=self.use_truth)
        self.steps_per_action = max(int(round(1.0 / (control_hz * 0.005))), 1)
        obs = {"state": spaces.Box(-STATE_LIMITS, STATE_LIMITS, (len(STATE_FIELDS),), np.float32)}
        if camera:
            obs["image"] = spaces.Box(0, 255, (height, width, 3), np.uint8)
        if lidar:
            obs["lidar"] = spaces.Box(0.0, vlp32c.MAX_RANGE_M, (vlp32c.N_LASERS, LIDAR_COLUMNS), np.float32)
        self.observation_space = spaces.Dict(obs)
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.world: World | None = None
        self.drive: Drive | None = None
        self._world_key: tuple | None = None
        self._render_camera: Camera | None = None

    # -- episode -----------------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """A new episode at the trail's start. Options: ``biome`` or ``route`` (list of ``{"biome",
        "length_m"}``), ``faults`` (list of scenario-style fault dicts: ``type``, ``start_s``, ``end_s``, ...)."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"biome", "route", "faults"}
        if unknown:
            raise ValueError(f"reset options: unknown key(s) {sorted(unknown)}; known: biome, route, faults")
        segments = parse_route(options, self.biome, self.route_m)
        world_seed = self.world_seed if self.world_seed is not None else int(self.np_random.integers(2**31))
        sensor_seed = int(self.np_random.integers(2**31))
        self._build(segments, world_seed, sensor_seed)
        self.faults = FaultSchedule.from_specs(list(options.get("faults", [])), seed=sensor_seed)
        self._lidar_image = np.zeros((vlp32c.N_LASERS, LIDAR_COLUMNS), np.float32)
        self._last_s = self._route_s()
        sim = self.drive.sim
        self._odometry = self.faults.odometry_sample(self.drive.odometry.measure(0.0, sim.chassis_pose(),
                                                                                 sim.velocity()))
        self._frame = self.drive.capture() if self.use_camera else None
        return self._observation(), self._info(0.0, 0.0, 0.0, "", route_m=self._last_s)

    def _build(self, segments: tuple[Segment, ...], world_seed: int, sensor_seed: int) -> None:
        key = (segments, world_seed)
        spec = replace(self.drive_spec, seed=sensor_seed)
        if key == self._world_key:
            self.drive.spec = spec
            self.drive.reset(sensor_seed)
            return
        self.close()
        terrain = TerrainSpec(corridor_m=self.corridor_m)
        self.world = World(WorldSpec(route=RouteSpec(segments=segments), terrain=terrain, texture_px=64,
                                     seed=world_seed))
        self.drive = Drive(self.world, spec)
        self._world_key = key

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        if self.drive is None:
            raise RuntimeError("call reset() before step()")
        action = np.asarray(action, np.float64).reshape(-1)
        if action.shape != (2,) or not np.all(np.isfinite(action)):
            raise ValueError(f"Action dimension mismatch. Expected (2,) finite [steer, throttle], found {action}")
        steer, effort = np.clip(action, -1.0, 1.0)
        command = (float(steer) * self.max_curvature_per_m, float(effort))
        for _ in range(self.steps_per_action):
            self._consume(self.drive.step(command))
        return self._outcome()

    @property
    def max_curvature_per_m(self) -> float:
        """Path curvature (1/m) of full steering lock."""
        atv = self.drive_spec.atv
        return float(np.tan(atv.max_steer_rad) / atv.wheelbase_m)

    def action_for(self, curvature: float, effort: float) -> np.ndarray:
        """The action that steers a path of ``curvature`` (1/m, + left) with drive ``effort`` in [-1, 1]."""
        return np.clip([curvature / self.max_curvature_per_m, effort], -1.0, 1.0).astype(np.float32)

    def _consume(self, measurements: list) -> None:
        """Route one physics step's measurements through the faults into the observation."""
        now = self.drive.sim.time
        scans = []
        for m in measurements:
            if isinstance(m, OdometrySample):
                self._odometry = self.faults.odometry_sample(m)
            elif isinstance(m, LidarScan):
                scans = self.faults.lidar_scans(m, now)
            elif isinstance(m, FrameWithTruth):
                self._frame = m
        if not any(isinstance(m, LidarScan) for m in measurements) and self.use_lidar:
            scans = self.faults.lidar_scans(None, now)
        if scans:
            self._lidar_image = scans[-1].range_image(LIDAR_COLUMNS)

    def _route_s(self) -> float:
        """Continuous arc length (m) of the vehicle along the trail: nearest sample plus the along-track offset."""
        xy = self.drive.sim.chassis_pose()[:2, 3]
        trail, i = self.world.trail, self.drive.driver.nearest_index(xy)
        h = trail.heading[i]
        return float(trail.s[i] + (xy - trail.xy[i]) @ np.array([np.cos(h), np.sin(h)]))

    def _outcome(self) -> tuple[dict, float, bool, bool, dict]:
        sim, world = self.drive.sim, self.world
        s = self._route_s()
        wheel = ground_cost(world, sim.wheel_centres())
        hit = obstacle_cost(world, *sim.body_box())
        progress = self.progress_weight * (s - self._last_s)
        self._last_s = s
        dt = self.steps_per_action * sim.dt
        cost = -self.cost_weight * float(np.nanmean(wheel) if np.isfinite(wheel).any() else 10.0) * dt
        reason = ("crash" if hit >= HIGH_COST else "rollover" if sim.is_rolled()
                  else "off_map" if not np.isfinite(wheel).any() else "route_end" if self.drive.finished() else "")
        crash = -self.crash_penalty if reason in ("crash", "rollover") else 0.0
        truncated = not reason and sim.time >= self.time_limit_s - 1e-9
        info = self._info(progress, cost, crash, reason, wheel, hit, s)
        return self._observation(), progress + cost + crash, bool(reason), truncated, info

    # -- observation, info, rendering --------------------------------------------------------------------

    def _observation(self) -> dict[str, np.ndarray]:
        obs = {"state": state_vector(self._odometry)}
        if self.use_camera:
            obs["image"] = self.faults.camera_frame(self._frame.frame).image.copy()
        if self.use_lidar:
            obs["lidar"] = self._lidar_image.copy()
        return obs

    def _info(self, progress: float, cost: float, crash: float, reason: str, wheel: np.ndarray | None = None,
              hit: float = 0.0, route_m: float = 0.0) -> dict[str, Any]:
        sim = self.drive.sim
        info: dict[str, Any] = {
            "t": sim.time, "pose": sim.chassis_pose(), "route_m": route_m,
            "cross_track_m": self.drive.driver.cross_track_error(sim.chassis_pose()[:2, 3]),
            "speed_mps": sim.speed(), "reward_progress": progress, "reward_cost": cost, "reward_crash": crash,
            "wheel_cost": np.nan_to_num(ground_cost(self.world, sim.wheel_centres()) if wheel is None else wheel,
                                        nan=NO_COST),
            "obstacle_cost": hit,
            "termination": reason,
        }
        if self._frame is not None and self._frame.truth is not None:
            t = self._frame.truth
            info["truth"] = {"surface": t.surface.copy(), "range_m": t.range_m.copy(), "depth_m": t.depth_m.copy(),
                             "traversability": t.traversability.copy(), "cost": np.nan_to_num(t.cost, nan=NO_COST)}
            info["pose_camera"] = self._frame.frame.pose_camera_in_world.copy()
        return info

    def render(self) -> np.ndarray | None:
        """The front camera's clean view now (``rgb_array``), whatever faults the observation carries."""
        if self.render_mode != "rgb_array" or self.drive is None:
            return None
        if self._frame is not None:
            return self._frame.frame.image.copy()
        if self._render_camera is None:
            self._render_camera = Camera(self.drive.sim, self.camera_spec)
        return self._render_camera.render().image

    def close(self) -> None:
        if self._render_camera is not None:
            self._render_camera.close()
            self._render_camera = None
        if self.drive is not None:
            self.drive.close()
            self.drive, self.world, self._world_key = None, None, None
