"""``alter-sim preview``: drive a biome's trail and write a contact sheet of what the simulator produces.

The sheet shows camera frames, the same frames with the truth traversability overlaid, one LiDAR sweep
from above coloured by ring, its range image, and the vehicle's path over the terrain's surface map.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from scenarios.palette import TRAV_RGB  # noqa: E402
from sim.drive import Drive, DriveSpec  # noqa: E402
from sim.sensors.camera_profile import DEFAULT_PROFILE  # noqa: E402
from sim.sensors.measurements import FrameWithTruth, LidarScan  # noqa: E402
from sim.world.classes import GROUND_SURFACES  # noqa: E402
from sim.world.route import drive_route  # noqa: E402
from sim.world.world import World, WorldSpec  # noqa: E402

"""Overlay colours of the low, medium and high classes."""


def overlay(image: np.ndarray, classes: np.ndarray, alpha: float = 0.5) -> np.ndarray:
    """Blend class colours over an image; ignored pixels (sky, vehicle) stay as they are."""
    out = image.astype(np.float32)
    valid = classes < 3
    colour = TRAV_RGB[np.minimum(classes, 2)].astype(np.float32)
    out[valid] = (1 - alpha) * out[valid] + alpha * colour[valid]
    return out.astype(np.uint8)


def record(world: World, seconds: float, n_frames: int, seed: int,
           camera: str = DEFAULT_PROFILE) -> tuple[list, LidarScan, np.ndarray]:
    """Drive and keep ``n_frames`` evenly spaced frames (through camera profile ``camera``), the last sweep and
    the path (N,2)."""
    spec = DriveSpec(camera_hz=max(n_frames / max(seconds, 1e-3), 0.2), seed=seed)
    spec = dataclasses.replace(spec, camera=dataclasses.replace(spec.camera, profile=camera))
    drive = Drive(world, spec)
    frames, path, scan = [], [], None
    try:
        for m in drive.run(seconds):
            if m.sensor == "camera":
                frames.append(m)
            elif m.sensor == "lidar":
                scan = m
            else:
                path.append(m.pose_base_in_world[:2, 3])
    finally:
        drive.close()
    if not frames or scan is None:
        raise RuntimeError(f"the drive of {seconds} s produced no frame or no sweep; drive longer")
    pick = np.linspace(0, len(frames) - 1, min(n_frames, len(frames))).round().astype(int)
    return [frames[i] for i in pick], scan, np.array(path)


def contact_sheet(world: World, frames: list[FrameWithTruth], scan: LidarScan, path: np.ndarray,
                  title: str, out: Path) -> None:
    """Write the sheet PNG."""
    n = len(frames)
    fig = plt.figure(figsize=(4.2 * max(n, 3), 10.5), dpi=90)
    grid = fig.add_gridspec(3, max(n, 3), height_ratios=[1, 1, 1.25])
    for i, f in enumerate(frames):
        ax = fig.add_subplot(grid[0, i])
        ax.imshow(f.frame.image)
        ax.set_title(f"t = {f.frame.t:.1f} s", fontsize=9)
        ax.axis("off")
        ax = fig.add_subplot(grid[1, i])
        ax.imshow(overlay(f.frame.image, f.truth.traversability))
        ax.set_title("truth: low / medium / high", fontsize=9)
        ax.axis("off")
    _lidar_bev(fig.add_subplot(grid[2, 0]), scan)
    ax = fig.add_subplot(grid[2, 1])
    ax.imshow(scan.range_image()[::-1], aspect="auto", cmap="turbo", vmin=0, vmax=60, interpolation="nearest")
    ax.set_title("range image (rows: beams, top = highest)", fontsize=9)
    ax.set_xlabel("azimuth column")
    _path_map(fig.add_subplot(grid[2, 2:]), world, path)
    fig.suptitle(title, fontsize=13)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


def _lidar_bev(ax, scan: LidarScan) -> None:
    p = scan.points_lidar
    ax.scatter(p[:, 0], p[:, 1], c=scan.ring, s=0.3, cmap="hsv", vmin=0, vmax=31, linewidths=0)
    ax.set_xlim(-40, 60)
    ax.set_ylim(-50, 50)
    ax.set_aspect("equal")
    ax.set_title(f"one VLP-32C sweep from above, by laser id ({len(p)} points)", fontsize=9)
    ax.set_xlabel("x forward (m)")


def _path_map(ax, world: World, path: np.ndarray) -> None:
    t = world.terrain
    lo, hi = path.min(0) - 40, path.max(0) + 40
    c0, r0 = ((lo - t.origin) / t.cell_m).astype(int)
    c1, r1 = ((hi - t.origin) / t.cell_m).astype(int)
    cls = t.cell_class[max(r0, 0):r1, max(c0, 0):c1]
    colours = np.array([[120, 85, 50], [90, 150, 60], [50, 100, 40]], np.uint8)
    ax.imshow(colours[cls], origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]))
    for part in (p for p in world.parts if p.surface not in GROUND_SURFACES):  # tufts are ground cover
        base = part.vertices[:, 0, :2]
        inside = np.all((base > lo) & (base < hi), axis=1)
        ax.scatter(base[inside, 0], base[inside, 1], s=2, c="k", linewidths=0)
    ax.plot(path[:, 0], path[:, 1], "r-", lw=1.5, label="vehicle path")
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title("path over the surface map (brown trail, green grass, dark tall grass, dots objects)",
                 fontsize=9)


def run_preview(biome: str, seconds: float, out_dir: Path, seed: int = 0, frames: int = 4,
                camera: str = DEFAULT_PROFILE) -> Path:
    """Build a one-biome world, drive it and write ``preview_<biome>.png``; returns its path."""
    world = World(WorldSpec(route=drive_route(biome, seconds), seed=seed))
    picked, scan, path = record(world, seconds, frames, seed, camera)
    name = Path(biome).stem
    out = out_dir / f"preview_{name}.png"
    contact_sheet(world, picked, scan, path, f"biome '{name}', seed {seed}: {seconds:.0f} s of driving", out)
    return out
