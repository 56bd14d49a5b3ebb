"""``alter-sim bench gym``: how fast AlterSim/OffroadDrive-v0 steps, with every sensor and the truth on
(camera, LiDAR, truth maps, rgb_array rendering) and with them all off (physics, reward and crash checks
only), driven by the pure-pursuit script so episodes stay on the trail."""

from __future__ import annotations

import os
import platform
import time

import gymnasium as gym

import sim  # noqa: F401  (registers the environments)
from scenarios.bench.common import peak_rss_mb
from sim.vehicle.driver import PurePursuitDriver


def _steps_per_s(steps: int, seed: int, **env_kwargs) -> dict[str, float]:
    """Reset (world build) time and steps per wall second over ``steps`` scripted steps."""
    env = gym.make("AlterSim/OffroadDrive-v0", **env_kwargs)
    t0 = time.perf_counter()
    _, info = env.reset(seed=seed)
    reset_s = time.perf_counter() - t0
    base = env.unwrapped
    driver, dt = PurePursuitDriver(base.world.trail), 1.0 / base.metadata["render_fps"]
    t0, done = time.perf_counter(), 0
    while done < steps:
        _, _, terminated, truncated, info = env.step(base.action_for(*driver.act(info["pose"], info["speed_mps"], dt)))
        if env.render_mode:
            env.render()
        done += 1
        if terminated or truncated:
            raise RuntimeError(f"the scripted drive ended early ({info['termination'] or 'time limit'})")
    wall = time.perf_counter() - t0
    env.close()
    return {"reset_s": round(reset_s, 2), "steps_per_s": round(steps / wall, 1),
            "realtime_factor": round(steps * dt / wall, 2)}


def bench_gym(quick: bool = False) -> dict:
    """Figures for both settings at the default 128x96 images and 10 Hz control."""
    steps = 20 if quick else 300
    common = {"route_m": 150.0 if quick else 600.0, "time_limit_s": steps / 10.0 + 5.0}
    full = _steps_per_s(steps, 0, render_mode="rgb_array", **common)
    bare = _steps_per_s(steps, 0, camera=False, lidar=False, truth=False, **common)
    return {"machine": f"{platform.machine()} {os.cpu_count()} cpus", "steps": steps, "control_hz": 10.0,
            "image": "128x96", "with_sensors": full, "without_sensors": bare,
            "speedup_without_sensors": round(bare["steps_per_s"] / full["steps_per_s"], 1),
            "peak_rss_mb": round(peak_rss_mb())}
