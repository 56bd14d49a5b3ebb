"""``AlterSim/OffroadDrive-v0``: drive the ATV down a procedural offroad trail from its camera, LiDAR and
odometry, rewarded for progress along the trail and charged for the true cost of what it drives over.

The world is rebuilt only when the route or the world seed changes (a build costs seconds); otherwise a
reset puts the vehicle back at the trail's start. Faults given in ``reset`` options corrupt the
observations exactly as in a scenario; the reward and ``info`` always use the truth.

Every constructor argument, ``reset`` seed and option, and action is checked before any work: a bad one is a
one-line ValueError naming it (``WorldSizeError`` for a route over the limits of ``sim/world/limits.py``,
``BiomeError`` for a biome that does not load), and a refused ``reset`` or ``step`` changes nothing.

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

import numbers
from collections.abc import Mapping
from dataclasses import replace
from pathlib import PurePath
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sim.drive import Drive, DriveSpec
from sim.faults.schedule import FaultSchedule
from sim.inputs import check_fields, check_number, show
from sim.sensors import vlp32c
from sim.sensors.camera import Camera, CameraSpec
from sim.sensors.lidar import LidarSpec
from sim.sensors.measurements import Measurement, OdometrySample
from sim.vehicle.contact import HIGH_COST, ground_cost, obstacle_cost
from sim.world.biome import Biome, BiomeError, bundled_biomes, load_biome
from sim.world.limits import WorldSizeError, check_biome_count, check_route_length
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec
from sim.world.world_size import check_world_size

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


MAX_SEGMENTS = 64
"""Most segments a route may have (blending biomes costs a pass over the trail per segment)."""
ROUTE_FIELDS = ("biome", "length_m")
OPTION_KEYS = ("biome", "route", "faults")
MAX_SIZE_PX = 2048
MAX_CONTROL_HZ = 200.0
"""One action per physics step (5 ms); faster would need camera frames more often than physics steps."""
MIN_CONTROL_HZ = 0.1
MAX_TIME_LIMIT_S = 3600.0
CORRIDOR_RANGE_M = (25.0, 200.0)
"""Half-width of built terrain around the trail: at least one 25 m tile, at most what the limits assume."""


def check_int(name: str, value: Any, lo: int, hi: int | None, unit: str = "") -> int:
    """``value`` as an int; a ValueError naming ``name`` unless it is an integer (not a bool) in [lo, hi]
    (no upper bound when ``hi`` is None)."""
    if (not isinstance(value, numbers.Integral) or isinstance(value, bool) or value < lo
            or (hi is not None and value > hi)):
        bounds = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        unit = f" ({unit})" if unit else ""
        raise ValueError(f"{name}: must be an integer {bounds}{unit}, got {type(value).__name__} {show(value)}")
    return int(value)


def check_flag(name: str, value: Any) -> bool:
    """``value`` as a bool; a ValueError naming ``name`` unless it is True or False."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name}: must be True or False, got {type(value).__name__} {show(value)}")
    return bool(value)


def check_biome(name: str, value: Any) -> Biome:
    """The biome that ``value`` (a bundled name or a YAML path) names; a one-line ValueError naming ``name``."""
    if not isinstance(value, str | PurePath):
        raise ValueError(f"{name}: must be a biome name ({', '.join(bundled_biomes())}) or a YAML file path, "
                         f"got {type(value).__name__} {show(value)}")
    try:
        return load_biome(value)
    except (OSError, ValueError) as exc:  # OSError: a path too long, unreadable, ...
        raise BiomeError(f"{name}: {' '.join(str(exc).split())}") from None


def _segment(i: int, raw: Any, biomes: dict[str, Biome]) -> Segment:
    """Route segment ``i`` from ``{"biome": NAME, "length_m": METRES}``; its biome is loaded into ``biomes``."""
    where = f"route[{i}]"
    if not isinstance(raw, Mapping):
        raise ValueError(f"{where}: must be {{'biome': NAME, 'length_m': METRES}}, got {show(raw)}")
    check_fields(where, raw, ROUTE_FIELDS, ROUTE_FIELDS)
    length = check_number(f"{where}.length_m", raw["length_m"], 0.0, open_lo=True, unit="m")
    name = raw["biome"]
    if not (isinstance(name, str | PurePath) and str(name) in biomes):
        biomes[str(name)] = check_biome(f"{where}.biome", name)
    return Segment(str(name), length)


def parse_route(options: Mapping, default_biome: str, default_m: float, corridor_m: float) -> tuple[Segment, ...]:
    """The route of ``reset`` options, ``route`` (a list of ``{"biome", "length_m"}``) or ``biome``, checked
    against the world limits (``sim/world/limits.py``) before anything is built."""
    if "route" in options and "biome" in options:
        raise ValueError("give 'biome' or 'route', not both")
    biomes: dict[str, Biome] = {}
    if "route" in options:
        raw = options["route"]
        if not isinstance(raw, list | tuple) or not 1 <= len(raw) <= MAX_SEGMENTS:
            raise ValueError(f"route: must be a list of 1 to {MAX_SEGMENTS} segments, got {show(raw)}")
        segments = tuple(_segment(i, seg, biomes) for i, seg in enumerate(raw))
    else:
        name = options.get("biome", default_biome)
        biomes[str(name)] = check_biome("biome", name)
        segments = (Segment(str(name), default_m),)
    check_route_length(seg.length_m for seg in segments)
    check_biome_count(len(biomes))  # the rest needs the world's seed: checked as it is built (``_build``)
    return segments


def parse_options(options: Any, default_biome: str, default_m: float,
                  corridor_m: float) -> tuple[tuple[Segment, ...], list[dict]]:
    """The route and the fault specs that ``reset`` options ask for, all checked and nothing built; a bad
    option is a one-line ValueError (``WorldSizeError`` or ``BiomeError`` where it applies) starting
    ``reset options:``."""
    try:
        if options is None:
            options = {}
        if not isinstance(options, Mapping):
            raise ValueError(f"must be a dict with keys {', '.join(OPTION_KEYS)}, got {type(options).__name__}")
        unknown = [show(k) for k in options if k not in OPTION_KEYS]
        if unknown:
            raise ValueError(f"unknown key {', '.join(unknown)} (known: {', '.join(OPTION_KEYS)})")
        segments = parse_route(options, default_biome, default_m, corridor_m)
        faults = options.get("faults", [])
        FaultSchedule.from_specs(faults)  # checks each fault and their overlaps; reset builds the seeded one
        return segments, [dict(f) for f in faults]
    except ValueError as exc:
        kind = type(exc) if type(exc) in (WorldSizeError, BiomeError) else ValueError
        raise kind(f"reset options: {exc}") from None


def check_action(action: Any) -> np.ndarray:
    """``action`` as a (2,) float64 [steer, throttle]; a one-line ValueError saying what is wrong with it."""
    try:
        arr = np.asarray(action)
    except (TypeError, ValueError):  # ragged nesting and the like
        arr = None
    if arr is None or arr.dtype.kind not in "iuf":
        raise ValueError(f"action must be an array of 2 numbers [steer, throttle], got {type(action).__name__} "
                         f"{show(action)}")
    if arr.shape != (2,):
        raise ValueError(f"action must have shape (2,) [steer, throttle], got shape {arr.shape}")
    arr = arr.astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"action must be finite, got {arr}")
    return arr


def check_arguments(**args: Any) -> dict[str, Any]:
    """The constructor's sizing arguments checked and normalised to int, float and bool; a one-line
    ValueError naming the first bad one (``WorldSizeError`` when the route would not fit the limits)."""
    out = {name: check_int(name, args[name], 16, MAX_SIZE_PX, "pixels") for name in ("width", "height")}
    out["control_hz"] = check_number("control_hz", args["control_hz"], MIN_CONTROL_HZ, MAX_CONTROL_HZ, unit="Hz")
    out["time_limit_s"] = check_number("time_limit_s", args["time_limit_s"], 0.0, MAX_TIME_LIMIT_S, open_lo=True,
                                       unit="s")
    out["corridor_m"] = check_number("corridor_m", args["corridor_m"], *CORRIDOR_RANGE_M, unit="m")
    out |= {name: check_number(name, args[name]) for name in ("progress_weight", "cost_weight", "crash_penalty")}
    out |= {name: check_flag(name, args[name]) for name in ("camera", "lidar", "truth")}
    seed = args["world_seed"]
    out["world_seed"] = None if seed is None else check_int("world_seed", seed, 0, 2**32 - 1)
    out["route_m"] = check_number("route_m", args["route_m"], 0.0, open_lo=True, unit="m")
    check_route_length([out["route_m"]], what="route_m")
    biome = check_biome("biome", args["biome"])
    if out["world_seed"] is not None:  # else its world is drawn, and checked, at reset
        try:
            route = RouteSpec(segments=(Segment(str(args["biome"]), out["route_m"]),))
            check_world_size(route, TerrainSpec(corridor_m=out["corridor_m"]), out["world_seed"],
                             {str(args["biome"]): biome}, rendered=out["camera"] or args["render_mode"] is not None)
        except WorldSizeError as exc:
            raise WorldSizeError(f"route_m over biome {show(str(args['biome']))}: {exc}") from None
    return out | {"biome": str(args["biome"])}


class OffroadDriveEnv(gym.Env):
    """The ATV on a procedural trail, seen through its own sensors (module docstring)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, biome: str = "forest", route_m: float = 300.0, width: int = 128, height: int = 96,
                 camera: bool = True, lidar: bool = True, truth: bool = True, control_hz: float = 10.0,
                 time_limit_s: float = 60.0, progress_weight: float = 1.0, cost_weight: float = 1.0,
                 crash_penalty: float = 100.0, world_seed: int | None = None, corridor_m: float = 70.0,
                 render_mode: str | None = None) -> None:
        """Checks every argument first (``check_arguments``): a bad one is a one-line ValueError naming it."""
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode: must be one of {self.metadata['render_modes']} or None, "
                             f"got {show(render_mode)}")
        a = check_arguments(biome=biome, route_m=route_m, width=width, height=height, camera=camera, lidar=lidar,
                            truth=truth, control_hz=control_hz, time_limit_s=time_limit_s,
                            progress_weight=progress_weight, cost_weight=cost_weight, crash_penalty=crash_penalty,
                            world_seed=world_seed, corridor_m=corridor_m, render_mode=render_mode)
        width, height, camera, lidar, control_hz = a["width"], a["height"], a["camera"], a["lidar"], a["control_hz"]
        self.biome, self.route_m, self.world_seed, self.corridor_m = (a["biome"], a["route_m"], a["world_seed"],
                                                                      a["corridor_m"])
        self.use_camera, self.use_lidar, self.use_truth = camera, lidar, a["truth"] and camera
        self.time_limit_s, self.render_mode = a["time_limit_s"], render_mode
        self.progress_weight, self.cost_weight, self.crash_penalty = (a["progress_weight"], a["cost_weight"],
                                                                      a["crash_penalty"])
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
        "length_m"}``), ``faults`` (list of scenario-style fault dicts: ``type``, ``start_s``, ``end_s``, ...).

        ``seed`` and every option are checked before anything changes: a bad one is a one-line ValueError
        (``reset options: ...``) and leaves the environment as it was, so the previous episode, if any, may
        go on stepping. Only a failure while building a new world (after the old one is closed) leaves no
        episode: ``step`` then asks for ``reset()``."""
        if seed is not None:
            seed = check_int("reset seed", seed, 0, None)
        segments, fault_specs = parse_options(options, self.biome, self.route_m, self.corridor_m)
        super().reset(seed=seed)
        world_seed = self.world_seed if self.world_seed is not None else int(self.np_random.integers(2**31))
        sensor_seed = int(self.np_random.integers(2**31))
        self._build(segments, world_seed, sensor_seed, FaultSchedule.from_specs(fault_specs, seed=sensor_seed))
        self._lidar_image = np.zeros((vlp32c.N_LASERS, LIDAR_COLUMNS), np.float32)
        self._last_s = self._route_s()
        self._odometry, self._frame = self.drive.observe_now()
        return self._observation(), self._info(0.0, 0.0, 0.0, "", route_m=self._last_s)

    def _build(self, segments: tuple[Segment, ...], world_seed: int, sensor_seed: int,
               faults: FaultSchedule) -> None:
        key = (segments, world_seed)
        spec = replace(self.drive_spec, seed=sensor_seed)
        if key == self._world_key:
            self.drive.spec = spec
            self.drive.reset(sensor_seed, faults)
            return
        terrain = TerrainSpec(corridor_m=self.corridor_m)
        try:  # before the old world is closed: a world too big for the limits leaves the episode as it was
            check_world_size(RouteSpec(segments=segments), terrain, world_seed,
                             {seg.biome: load_biome(seg.biome) for seg in segments},
                             rendered=self.use_camera or self.render_mode is not None)
        except WorldSizeError as exc:
            raise WorldSizeError(f"reset options: {exc}") from None
        self.close()
        self.world = World(WorldSpec(route=RouteSpec(segments=segments), terrain=terrain, texture_px=64,
                                     seed=world_seed))
        self.drive = Drive(self.world, spec, faults)
        self._world_key = key

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        """Apply ``action`` (steer, throttle) for one control period (``1 / control_hz`` s)."""
        if self.drive is None:
            raise RuntimeError("call reset() before step()")
        steer, effort = np.clip(check_action(action), -1.0, 1.0)
        command = (float(steer) * self.max_curvature_per_m, float(effort))
        for _ in range(self.steps_per_action):
            self._consume(self.drive.step(command))
        return self._outcome()

    @property
    def faults(self) -> FaultSchedule | None:
        """This episode's fault schedule (None before the first reset)."""
        return self.drive.faults if self.drive is not None else None

    @property
    def max_curvature_per_m(self) -> float:
        """Path curvature (1/m) of full steering lock."""
        atv = self.drive_spec.atv
        return float(np.tan(atv.max_steer_rad) / atv.wheelbase_m)

    def action_for(self, curvature: float, effort: float) -> np.ndarray:
        """The action that steers a path of ``curvature`` (1/m, + left) with drive ``effort`` in [-1, 1]."""
        return np.clip([curvature / self.max_curvature_per_m, effort], -1.0, 1.0).astype(np.float32)

    def _consume(self, measurements: list[Measurement]) -> None:
        """Keep the newest delivered measurement of each sensor for the observation."""
        newest = {m.sensor: m for m in measurements}
        self._odometry = newest.get("odometry", self._odometry)
        self._frame = newest.get("camera", self._frame)
        if "lidar" in newest:
            self._lidar_image = newest["lidar"].range_image(LIDAR_COLUMNS)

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
            obs["image"] = self._frame.frame.image.copy()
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
            return self._frame.clean.image.copy()
        if self._render_camera is None:
            self._render_camera = Camera(self.drive.sim.camera_view(), self.camera_spec)
        return self._render_camera.render().image

    def close(self) -> None:
        if self._render_camera is not None:
            self._render_camera.close()
            self._render_camera = None
        if self.drive is not None:
            self.drive.close()
            self.drive, self.world, self._world_key = None, None, None
