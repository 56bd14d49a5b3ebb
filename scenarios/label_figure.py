"""``alter-sim labels``: drive a biome, run ALTER's near-to-far labelling on the sensor stream, and write
the paper's Fig. 3 for a few frames: image, labels as a cost colour map, truth, and the labelled voxel map
from above, plus the label quality against truth."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from alter.labels import NearToFarLabeler  # noqa: E402
from alter.pipeline import AlterPipeline  # noqa: E402
from scenarios.adapters import lidar_extrinsic, to_frame  # noqa: E402
from scenarios.label_quality import LabelScore  # noqa: E402
from scenarios.palette import TRAV_RGB  # noqa: E402
from sim.drive import Drive, DriveSpec  # noqa: E402
from sim.world.route import RouteSpec, drive_route  # noqa: E402
from sim.world.world import World, WorldSpec  # noqa: E402


def label_drive(world: World, seconds: float, camera_hz: float = 1.4, seed: int = 0, keep: int = 4,
                progress: bool = False) -> dict:
    """Drive, label every camera frame once its delay has passed, and score near-to-far labels and the
    LiDAR-only view against truth. Returns scores and ``keep`` evenly spaced examples."""
    drive = Drive(world, DriveSpec(camera_hz=camera_hz, seed=seed))
    labeler = NearToFarLabeler(lidar_extrinsic(drive.sim))
    pipe = AlterPipeline(labeler, {})
    truths, lidar_views, examples = {}, {}, []
    n2f, lidar = LabelScore(), LabelScore()
    try:
        for m in drive.run(seconds):
            frame = to_frame(m)
            if m.sensor == "camera":
                truths[frame.t] = m.truth
                lidar_views[frame.t] = view = labeler.lidar_only(frame)
                lidar.update(view.cost, m.truth)
            pipe.feed(frame)
            for image, label in pipe.take_labels():
                n2f.update(label.cost, truths[image.t])
                examples.append((image, label, truths.pop(image.t), lidar_views.pop(image.t),
                                 labeler.costs(image)))
                if progress:
                    print(f"  labelled the frame of t = {image.t:.1f} s", flush=True)
                if len(examples) > 3 * keep:
                    examples = examples[::2]
    finally:
        drive.close()
    pick = np.linspace(0, len(examples) - 1, min(keep, len(examples))).round().astype(int) if examples else []
    return {"near_to_far": n2f, "lidar_only": lidar, "examples": [examples[i] for i in pick]}


def _cost_rgba(cost: np.ndarray) -> np.ndarray:
    rgba = plt.get_cmap("RdYlGn_r")(np.nan_to_num(cost) / 10.0)
    rgba[..., 3] = np.isfinite(cost) * 0.85
    return rgba


def write_figure(result: dict, title: str, out: Path) -> None:
    rows = result["examples"]
    fig, axes = plt.subplots(len(rows), 4, figsize=(18, 3.3 * len(rows)), dpi=80, squeeze=False)
    for r, (image, label, truth, _lidar, costs) in enumerate(rows):
        top = image.image[: label.cost.shape[0]]
        axes[r, 0].imshow(top)
        axes[r, 0].set_title(f"image top half, t = {image.t:.1f} s", fontsize=9)
        axes[r, 1].imshow(top // 3 + 80)
        axes[r, 1].imshow(_cost_rgba(label.cost))
        axes[r, 1].set_title(f"near-to-far labels (cost 0 green .. 10 red), {label.mask.mean():.0%} labelled",
                             fontsize=9)
        cls = truth.traversability[: label.cost.shape[0]]
        rgb = np.where((cls < 3)[..., None], TRAV_RGB[np.minimum(cls, 2)], 255).astype(np.uint8)
        axes[r, 2].imshow(rgb)
        axes[r, 2].set_title("truth: low / medium / high (white: ignored)", fontsize=9)
        _bev(axes[r, 3], costs, image)
        for a in axes[r, :3]:
            a.axis("off")
    s = result["near_to_far"]
    cov = ", ".join(f"{k} {v:.0%}" for k, v in s.coverage().items())
    fig.suptitle(f"{title}\nlabel mIoU beyond 10 m {s.miou():.2f} (low/med/high IoU "
                 f"{', '.join(f'{x:.2f}' for x in s.iou())}); ground coverage {cov}", fontsize=11)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)


def _bev(ax, costs, image) -> None:
    """Labelled voxels from above (top voxel of each pillar, coloured by cost), with the camera."""
    snap, cost = costs.snap, costs.cost
    ok = np.isfinite(cost)
    c = snap.centres()[ok]
    order = np.argsort(c[:, 2])
    ax.scatter(c[order, 0], c[order, 1], c=cost[ok][order], cmap="RdYlGn_r", vmin=0, vmax=10, s=0.4,
               linewidths=0)
    cam = image.pose_camera_in_world
    ax.plot(cam[0, 3], cam[1, 3], "b^", ms=8, label="camera at t")
    fwd = cam[:2, 2] / max(np.linalg.norm(cam[:2, 2]), 1e-9)
    ax.arrow(cam[0, 3], cam[1, 3], 15 * fwd[0], 15 * fwd[1], color="b", width=0.5)
    ax.set_aspect("equal")
    ax.set_title("voxel map at t + 5 s from above, by cost", fontsize=9)
    ax.legend(loc="upper right", fontsize=7)


def labels_route(biome: str, seconds: float) -> RouteSpec:
    """The route the ``labels`` command drives for ``seconds``: 16 m of trail per second plus 100 m."""
    return drive_route(biome, seconds, speed_mps=16.0, margin=1.0)


def run_labels(biome: str, out_dir: Path, seconds: float = 30.0, seed: int = 0) -> Path:
    """The ``labels`` command: one biome, ``seconds`` of driving, figure and scores in ``out_dir``."""
    world = World(WorldSpec(route=labels_route(biome, seconds), seed=seed))
    result = label_drive(world, seconds, seed=seed, progress=True)
    if not result["examples"]:
        raise RuntimeError(f"no frame was labelled in {seconds} s: drive longer than the 5 s label delay")
    name = Path(biome).stem
    out = out_dir / f"labels_{name}.png"
    write_figure(result, f"ALTER near-to-far labels, biome '{name}', seed {seed}", out)
    scores = {k: {"miou_beyond_10m": result[k].miou(), "iou_low_medium_high": result[k].iou().tolist(),
                  "ground_coverage_by_range": result[k].coverage()} for k in ("near_to_far", "lidar_only")}
    (out_dir / f"labels_{name}.json").write_text(json.dumps(scores, indent=2) + "\n")
    return out
