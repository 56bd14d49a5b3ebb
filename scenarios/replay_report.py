"""The report of a replay (no truth): which model served each frame, how much of each image the labels and
predictions cover, and sample frames (image, its near-to-far label, ALTER's prediction and source)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import cv2  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from scenarios.metrics import classes  # noqa: E402
from scenarios.palette import classes_rgb  # noqa: E402


def cost_rgb(cost: np.ndarray) -> np.ndarray:
    """Cost classes in the reports' colours (green low, yellow medium, red high), white where there is none."""
    return classes_rgb(classes(cost))


def write_replay_report(out: Path, summary: dict, n_samples: int = 4) -> None:
    """report.md, source_over_time.png and samples.png in ``out`` (a replay directory)."""
    _plot_timeline(out / "source_over_time.png", summary)
    _plot_samples(out / "samples.png", out, summary, n_samples)
    (out / "report.md").write_text(_markdown(summary))


def _markdown(s: dict) -> str:
    frames, cycles = s["frames"], s["cycles"]
    first = next((f["t"] for f in frames if f["source"] != "lidar"), None)
    rows = "\n".join(f"| {c['t']:.1f} | {c['head']} | {'yes' if c['new'] else 'no'} | "
                     f"{', '.join(f'{d:.3f}' for d in c['distances']) or '-'} | {c['usable_loss']:.2f} |"
                     for c in cycles)
    settings = s["settings"]
    return f"""# Replay of {s['source']}

{s['kind']}, {s['duration_s']:.1f} s of odometry; {len(frames)} images; left out: {_dropped(s)};
{len(s['labels'])} near-to-far labels; images at {settings['image_size'][0]}x{settings['image_size'][1]};
selection profile {settings['profile']}, training recipe {settings.get('recipe', 'paper')},
{settings['steps_per_cycle']} training steps per cycle, seed
{settings['seed']}. Replayed in {s['wall_s']:.0f} s of wall time. No truth: nothing here is scored.

- LiDAR served {100 * s['lidar_fallback_fraction']:.1f}% of the frames; the first frame served by a head:
  {'none' if first is None else f'{first:.1f} s'}; heads created: {s['heads_created']}.

| cycle ready (s) | head | new | distance to each head | usable loss |
|---|---|---|---|---|
{rows or '| - | - | - | - | - |'}

![ALTER's source over time](source_over_time.png)

![samples](samples.png)

Files: `labels/NNNNNN.npz` (t, cost: float32 (H,W), NaN unlabelled), `predictions/NNNNNN.npz` (cost of the
image's top part, float32, NaN not predicted) with the image as `predictions/NNNNNN.jpg`, and `replay.json`
(settings, cycles, and per frame its time, source and coverage).
"""


def _dropped(s: dict) -> str:
    why = {"odometry": "odometry samples not after the last", "lidar": "sweeps logged before the first odometry",
           "camera": "images with no pose"}
    parts = [f"{n} {why[k]}" for k, n in s.get("dropped", {}).items() if n]
    return ", ".join(parts) or "nothing"


def _plot_timeline(path: Path, s: dict) -> None:
    frames = s["frames"]
    t0 = frames[0]["t"] if frames else 0.0
    t = np.array([f["t"] for f in frames]) - t0
    src = [f["source"] for f in frames]
    levels = sorted(set(src), key=lambda x: (x != "lidar", x))
    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 4.2), dpi=90, sharex=True)
    y = np.array([levels.index(x) for x in src])
    a.step(t, y, where="post", color="C0")
    a.scatter(t, y, s=6, color="C0")
    a.set_yticks(range(len(levels)), [x.replace("lidar", "LiDAR") for x in levels], fontsize=7)
    a.set_ylim(-0.5, len(levels) - 0.5)
    a.set_title("ALTER: which model served each frame")
    b.plot(t, [f["predicted_fraction"] for f in frames], label="predicted (of the model's rows)", color="C0")
    lt = [x["t"] - t0 for x in s["labels"]]
    b.plot(lt, [x["labelled_fraction"] for x in s["labels"]], label="labelled (of the image)", color="C2")
    b.set_ylim(0, 1.05)
    b.set_ylabel("fraction of pixels", fontsize=8)
    b.set_xlabel("seconds since the first image")
    b.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _plot_samples(path: Path, out: Path, s: dict, n: int) -> None:
    """Frames spread over the drive that have a label: image, label, prediction."""
    label_at = {round(x["t"], 6): i for i, x in enumerate(s["labels"])}
    labelled = [i for i, f in enumerate(s["frames"]) if round(f["t"], 6) in label_at]
    pick = [labelled[int(k)] for k in np.linspace(0, len(labelled) - 1, min(n, len(labelled)))] if labelled else []
    fig, axes = plt.subplots(max(len(pick), 1), 3, figsize=(10.2, 1.8 * max(len(pick), 1) + 0.6), dpi=90,
                             squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for r, i in enumerate(pick):
        f = s["frames"][i]
        image = cv2.imread(str(out / "predictions" / f"{i:06d}.jpg"))[..., ::-1]
        label = np.load(out / "labels" / f"{label_at[round(f['t'], 6)]:06d}.npz")["cost"]
        pred = np.load(out / "predictions" / f"{i:06d}.npz")["cost"]
        axes[r, 0].imshow(image[: pred.shape[0]])
        axes[r, 0].set_title(f"t = {f['t'] - s['frames'][0]['t']:.1f} s", fontsize=8)
        axes[r, 1].imshow(cost_rgb(label[: pred.shape[0]]))
        axes[r, 1].set_title("near-to-far label (5 s later)", fontsize=8)
        axes[r, 2].imshow(cost_rgb(pred))
        axes[r, 2].set_title(f"ALTER: {f['source'].replace('lidar', 'LiDAR')}", fontsize=8)
    fig.suptitle("the image's top part (what the model sees) | its label | the prediction\ngreen low (cost < 2.5), "
                 "yellow medium, red high (>= 7.5), white none; with no truth, the sky is not masked", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
