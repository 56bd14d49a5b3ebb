"""``alter-sim realism``: how hard the world is for a camera, per biome and light.

For each (biome, light) it drives sequence 1 and sequence 2 of the biome (two worlds, as a scenario's route
makes them) and measures:
- the colour-only ceiling (``scenarios/colour_ceiling.py``): a per-pixel linear classifier on colour and
  texture, trained on every other frame of sequence 1 and tested on the rest, and trained on all of sequence
  1 and tested on sequence 2;
- the share of trail (and of all ground) pixels in the sun's shade, by casting a ray from each pixel's
  surface point towards the sun through the world's triangles (geometry, whatever the renderer draws);
- the embedding distance (model selection's cosine distance) from sequence 2's frames to sequence 1's bank,
  and to the nearest other biome's;
- the render time of one frame.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenarios.bench.common import timed
from scenarios.colour_ceiling import Sample, colour_ceiling
from sim.drive import Drive, DriveSpec
from sim.mjscene import sun_direction
from sim.sensors.camera import CameraSpec
from sim.sensors.camera_profile import DEFAULT_PROFILE
from sim.world.classes import GROUND_SURFACES, Surface
from sim.world.lighting import validate_light_spec
from sim.world.route import drive_route
from sim.world.world import World, WorldSpec
from sim.world.world_size import route_world_seed

SHADE_STRIDE = 2
"""Every SHADE_STRIDE-th pixel in both directions is tested for shade (a quarter of them)."""
SEQUENCES = (1, 2)
RENDER_REPEATS = 5
"""Renders timed at a drive's end (their median is reported)."""


@dataclass(frozen=True)
class RealismSpec:
    """What ``alter-sim realism`` drives: biomes x lights (None: the biome's own sky), each for ``seconds`` at
    ``camera_hz``, sequences 1 and 2, images of ``width`` x ``height``."""

    biomes: tuple[str, ...]
    lights: tuple[str | None, ...] = (None,)
    seconds: float = 12.0
    camera_hz: float = 2.0
    seed: int = 0
    width: int = 512
    height: int = 384
    camera: str = DEFAULT_PROFILE
    """The camera profile every drive renders through (``sim/cameras``)."""


@dataclass
class DriveSamples:
    """What one drive gave: its frames (image, truth classes, surfaces), shade shares and render time."""

    biome: str
    light: str | None
    sequence: int
    samples: list[Sample]
    images: list[np.ndarray]
    trail_shade: float
    ground_shade: float
    render_ms: float


def shade_mask(world: World, frame, truth, sun_travel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Which sampled ground pixels lie in the sun's shade: (surface classes (N,), in shade (N,) bool) of every
    SHADE_STRIDE-th pixel whose truth is ground. The test point sits 5 cm above its surface."""
    h, w = truth.surface.shape
    v, u = np.mgrid[0:h:SHADE_STRIDE, 0:w:SHADE_STRIDE]
    surf = truth.surface[v, u].ravel()
    depth = truth.depth_m[v, u].ravel()
    keep = np.isin(surf, GROUND_SURFACES) & np.isfinite(depth)
    pix = np.stack([u.ravel()[keep] + 0.5, v.ravel()[keep] + 0.5, np.ones(int(keep.sum()))], 1)
    rays = pix @ np.linalg.inv(frame.K).T * depth[keep, None]
    T = frame.pose_camera_in_world
    points = rays @ T[:3, :3].T + T[:3, 3] + np.array([0, 0, 0.05])
    towards = np.broadcast_to(-sun_travel, points.shape)
    t, _ = world.cast(points.astype(np.float32), towards.astype(np.float32))
    return surf[keep], np.isfinite(t)


def drive_samples(biome: str, light: str | None, sequence: int, spec: RealismSpec) -> DriveSamples:
    """Drive one (biome, light, sequence) and keep every frame with its truth and shade."""
    seed = route_world_seed(spec.seed, [(biome, sequence)])
    route = drive_route(biome, spec.seconds)
    route = dataclasses.replace(route, segments=(dataclasses.replace(route.segments[0], sequence=sequence),))
    world = World(WorldSpec(route=route, seed=seed))
    events = () if light is None else (validate_light_spec({"at_s": 0.0, "preset": light}, "--light"),)
    camera = CameraSpec.for_output(spec.width, spec.height, spec.camera)
    drive = Drive(world, DriveSpec(camera_hz=spec.camera_hz, camera=camera, lidar=None, truth=True, seed=spec.seed,
                                   light=events))
    samples, images, shade = [], [], {"trail": [0, 0], "ground": [0, 0]}
    try:
        for m in drive.run(spec.seconds):
            if m.sensor != "camera":
                continue
            samples.append(Sample(m.frame.image, m.truth.traversability))
            images.append(m.frame.image)
            sky = drive.light.at(m.frame.t)
            surf, dark = shade_mask(world, m.frame, m.truth,
                                    sun_direction(sky.sun_azimuth_deg, sky.sun_elevation_deg))
            trail = surf == Surface.TRAIL
            shade["trail"][0] += int(dark[trail].sum())
            shade["trail"][1] += int(trail.sum())
            shade["ground"][0] += int(dark.sum())
            shade["ground"][1] += len(dark)
        drive.camera.render()  # a warm-up draw
        render_ms = timed(drive.camera.render, RENDER_REPEATS)[0]
    finally:
        drive.close()
    if len(samples) < 2:
        raise ValueError(f"{biome}: a drive of {spec.seconds:g} s at {spec.camera_hz:g} Hz gave {len(samples)} "
                         f"frame(s); the ceiling needs two or more")

    def share(k: str) -> float:
        dark, total = shade[k]
        return dark / total if total else float("nan")

    return DriveSamples(biome, light, sequence, samples, images, share("trail"), share("ground"), render_ms)


def _embeddings(drives: list[DriveSamples], spec: RealismSpec) -> dict[tuple, object]:
    """Every drive's frames through the frozen encoder (model selection's embeddings)."""
    from alter.frames import CameraImage
    from alter.model.encoder import FrozenEncoder
    from alter.model.frame_cache import FrameCache, ModelInput

    cache = FrameCache(FrozenEncoder(), ModelInput(spec.width, spec.height), capacity=1)
    import torch

    out = {}
    for d in drives:
        rows = [cache.encode(CameraImage(float(i), img, np.eye(3), np.eye(4))).embedding
                for i, img in enumerate(d.images)]
        out[(d.biome, d.light, d.sequence)] = torch.stack(rows)
    return out


def measure(spec: RealismSpec, progress: Callable[[str], None] = print) -> dict:
    """Every figure of ``alter-sim realism`` for ``spec``, as a JSON-ready dict."""
    from alter.domain_distance import query_spread

    drives = []
    for biome in spec.biomes:
        for light in spec.lights:
            for seq in SEQUENCES:
                t0 = time.perf_counter()
                drives.append(drive_samples(biome, light, seq, spec))
                progress(f"realism: {Path(biome).stem} / {light or 'own sky'} / sequence {seq}: "
                         f"{len(drives[-1].samples)} frames in {time.perf_counter() - t0:.0f} s")
    emb = _embeddings(drives, spec)
    rows = []
    by_key = {(d.biome, d.light, d.sequence): d for d in drives}
    for biome in spec.biomes:
        for light in spec.lights:
            one, two = by_key[(biome, light, 1)], by_key[(biome, light, 2)]
            window = min(10, len(two.images))
            others = [query_spread(emb[(biome, light, 2)], emb[(b, light, 1)], window, 5).median
                      for b in spec.biomes if b != biome]
            rows.append({
                "biome": Path(biome).stem, "light": light or "own sky",
                "colour_ceiling": colour_ceiling(one.samples[0::2], one.samples[1::2], spec.seed).as_dict(),
                "colour_ceiling_seq2": colour_ceiling(one.samples, two.samples, spec.seed).as_dict(),
                "trail_in_shade": one.trail_shade, "ground_in_shade": one.ground_shade,
                "trail_in_shade_seq2": two.trail_shade,
                "seq2_to_seq1_distance": query_spread(emb[(biome, light, 2)], emb[(biome, light, 1)], window, 5
                                                      ).median,
                "seq2_to_nearest_other_biome": min(others) if others else None,
                "render_ms": float(np.median([one.render_ms, two.render_ms])),
                "frames": [len(one.samples), len(two.samples)],
            })
    return {"rows": rows, "drives": drives}


SHEET_FRAMES = 4


def sample_sheet(drives: list[DriveSamples], path: Path) -> None:
    """A JPEG of SHEET_FRAMES evenly spaced frames of each drive, one row per drive, titled by what it is."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(drives), SHEET_FRAMES, figsize=(3.2 * SHEET_FRAMES, 2.8 * len(drives)), dpi=100,
                             squeeze=False)
    for row, d in zip(axes, drives, strict=True):
        picks = np.linspace(0, len(d.images) - 1, SHEET_FRAMES).round().astype(int)
        for ax, i in zip(row, picks, strict=True):
            ax.imshow(d.images[i])
            ax.set_title(f"{Path(d.biome).stem}, {d.light or 'own sky'}, seq {d.sequence}, frame {i}", fontsize=8)
            ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, pil_kwargs={"quality": 85})
    plt.close(fig)


def realism_md(rows: list[dict], spec: RealismSpec) -> str:
    """The figures as a Markdown table, one row per (biome, light)."""
    head = ("| biome | light | colour ceiling mIoU (seq 1 held out) | seq 1 -> seq 2 | low / medium / high IoU | "
            "trail in shade | ground in shade | seq 2 to seq 1 distance | to nearest other biome | render ms |")
    lines = [f"Drives of {spec.seconds:g} s at {spec.camera_hz:g} Hz, {spec.width}x{spec.height}, camera profile "
             f"{spec.camera}, seed {spec.seed}.",
             "", head, "|" + "---|" * 10]
    for r in rows:
        c = r["colour_ceiling"]
        other = r["seq2_to_nearest_other_biome"]
        lines.append(f"| {r['biome']} | {r['light']} | {c['miou']:.3f} | {r['colour_ceiling_seq2']['miou']:.3f} | "
                     f"{' / '.join('-' if v is None else f'{v:.2f}' for v in c['iou'])} | {r['trail_in_shade']:.1%} | "
                     f"{r['ground_in_shade']:.1%} | {r['seq2_to_seq1_distance']:.3f} | "
                     f"{'-' if other is None else f'{other:.3f}'} | {r['render_ms']:.0f} |")
    return "\n".join(lines) + "\n"


def write_realism(out: Path, spec: RealismSpec, progress: Callable[[str], None] = print) -> dict:
    """Measure and write ``realism.json``, ``realism.md`` and one ``samples_<biome>.jpg`` per biome into ``out``."""
    import json

    from scenarios.gate_noise import cpu_name

    result = measure(spec, progress)
    rows = result["rows"]
    import torch

    doc = {"spec": {"biomes": list(spec.biomes), "lights": [x or "own sky" for x in spec.lights],
                    "seconds": spec.seconds, "camera_hz": spec.camera_hz, "seed": spec.seed,
                    "width": spec.width, "height": spec.height, "camera": spec.camera},
           "cpu": cpu_name(),
           "torch_capability": torch.backends.cpu.get_cpu_capability(),
           "rows": rows}
    (out / "realism.json").write_text(json.dumps(doc, indent=1) + "\n")
    (out / "realism.md").write_text(realism_md(rows, spec))
    for biome in spec.biomes:
        sample_sheet([d for d in result["drives"] if d.biome == biome], out / f"samples_{Path(biome).stem}.jpg")
    return doc
