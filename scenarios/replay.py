"""``alter-sim replay``: ALTER (near-to-far labels and online learning) on a recorded drive, a sensor log
(``docs/log-format.md``) or a ROS 1/2 bag, with no truth: what a real vehicle has. Writes every label, every
prediction and its source, and a report (``scenarios/replay_report.py``). The directory appears when whole."""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
from pydantic import ValidationError

from alter.frames import LIDAR, CameraImage, LidarSweep, PoseStamped
from alter.log_checks import LogError
from sim.yaml_file import first_problem

Message = PoseStamped | LidarSweep | CameraImage


@dataclass(frozen=True)
class ReplaySettings:
    """ALTER's settings for a replay: the selection profile (``scenarios/selection``), the training recipe and
    steps per 10 s cycle, arithmetic, the seed of the new heads, and the size images are resized to (None: as recorded;
    the model needs width and half the height in multiples of 32)."""

    profile: str = "paper"
    recipe: str = "paper"
    """The training recipe (``scenarios/recipes``, or a path)."""
    steps_per_cycle: int | None = None
    """None: the recipe's."""
    precision: str = "auto"
    seed: int = 0
    image_size: tuple[int, int] | None = None


def is_bag(path: Path) -> bool:
    """A ROS 2 bag directory (metadata.yaml) or a ROS 1 .bag file; a sensor log has log.json."""
    path = Path(path)
    return (path / "metadata.yaml").is_file() or path.suffix == ".bag"


def resized(image: CameraImage, size: tuple[int, int] | None) -> CameraImage:
    """The image at ``size`` (width, height) pixels, its intrinsics scaled to match (our pixel convention scales
    exactly); unchanged when ``size`` is None or already its size."""
    if size is None or image.size == tuple(size):
        return image
    w, h = image.size
    K = image.K.copy()
    K[:2] *= np.array([[size[0] / w], [size[1] / h]])
    rgb = cv2.resize(image.image, tuple(size), interpolation=cv2.INTER_AREA)
    return CameraImage(image.t, rgb, K, image.pose_camera_in_world)


def first_image_size(messages: Iterator[Message]) -> tuple[int, int]:
    for m in messages:
        if isinstance(m, CameraImage):
            return m.size
    raise LogError("the drive holds no camera images")


def replay_training(settings: ReplaySettings):
    """The ``training`` settings of a replay: its recipe, its step count (where given) and precision; ValueError
    naming the recipe's problem."""
    from scenarios.schema import Training

    fields = {"recipe": settings.recipe, "precision": settings.precision}
    if settings.steps_per_cycle is not None:
        fields["steps_per_cycle"] = settings.steps_per_cycle
    try:
        return Training.model_validate(fields)
    except ValidationError as exc:
        raise ValueError(f"--recipe {settings.recipe}: {first_problem(exc)}") from None


def _learner(settings: ReplaySettings, size: tuple[int, int]):
    """ALTER from scratch (no pretrained head: LiDAR serves until its first head is published)."""
    from alter.learner import AlterLearner, LearnerConfig
    from alter.model.encoder import FrozenEncoder
    from alter.model.ensemble import EnsembleConfig
    from alter.model.frame_cache import FrameCache, ModelInput
    from scenarios.runner import train_config
    from scenarios.selection_profile import load_profile

    try:
        model_input = ModelInput(*size)
    except ValueError as exc:
        raise LogError(f"images of {size[0]}x{size[1]}: {exc}; pass --image-size, e.g. 512x384") from None
    profile = load_profile(settings.profile)
    cache = FrameCache(FrozenEncoder(), model_input, precision=settings.precision)
    training = replay_training(settings)
    cfg = LearnerConfig(train=train_config(training), decoder_widths=tuple(training.decoder_widths),
                        ensemble=EnsembleConfig(cd_new=profile.cd_new, cd_lidar=profile.cd_lidar),
                        seed=settings.seed)
    return AlterLearner(cache, cfg, None)


def replay(source, out: Path, settings: ReplaySettings = ReplaySettings(),
           progress: Callable[[float], None] | None = None) -> dict:
    """Feed ``source`` (a ``SensorLog`` or ``BagLog``) through labels and ALTER, writing into ``out`` (an empty
    directory: the caller checks and stages it); ``progress`` gets the seconds since the first image. Returns
    the summary written as ``replay.json``."""
    import torch

    from alter.config import AlterLabelConfig
    from alter.labels import NearToFarLabeler
    from alter.pipeline import AlterPipeline

    torch.manual_seed(settings.seed)
    size = settings.image_size or first_image_size(source.messages())
    learner = _learner(settings, size)
    pipe = AlterPipeline(NearToFarLabeler(source.T_base_lidar, AlterLabelConfig()), {"alter": learner})
    for sub in ("labels", "predictions"):
        (out / sub).mkdir(parents=True)
    frames, labels = [], []
    t0, t_first = time.perf_counter(), None
    try:
        for m in source.messages():
            if isinstance(m, CameraImage):
                m = resized(m, size)
            pred = pipe.feed(m)
            if pred:
                frames.append(_save_prediction(out, len(frames), m, pred["alter"]))
                t_first = m.t if t_first is None else t_first
                if progress is not None:
                    progress(m.t - t_first)
            labels += [_save_label(out, len(labels), image, label.cost) for image, label in pipe.take_labels()]
        pipe.wait()
        labels += [_save_label(out, len(labels), image, label.cost) for image, label in pipe.take_labels()]
    finally:
        pipe.close()
    summary = _summary(source, settings, size, frames, labels, learner, time.perf_counter() - t0)
    (out / "replay.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary


def _save_prediction(out: Path, i: int, image: CameraImage, pred) -> dict:
    np.savez_compressed(out / "predictions" / f"{i:06d}.npz", cost=pred.cost.astype(np.float32))
    cv2.imwrite(str(out / "predictions" / f"{i:06d}.jpg"), image.image[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 85])
    return {"t": round(image.t, 6), "source": pred.source,
            "predicted_fraction": round(float(np.isfinite(pred.cost).mean()), 4)}


def _save_label(out: Path, i: int, image: CameraImage, cost: np.ndarray) -> dict:
    np.savez_compressed(out / "labels" / f"{i:06d}.npz", t=image.t, cost=cost.astype(np.float32))
    return {"t": round(image.t, 6), "labelled_fraction": round(float(np.isfinite(cost).mean()), 4)}


def _summary(source, settings: ReplaySettings, size, frames: list[dict], labels: list[dict], learner,
             wall_s: float) -> dict:
    sources = [f["source"] for f in frames]
    return {"source": str(getattr(source, "path", "")), "kind": "ros-bag" if hasattr(source, "topics") else "log",
            "settings": asdict(settings) | {"image_size": list(size),
                                            "steps_per_cycle": replay_training(settings).steps_per_cycle},
            "duration_s": round(source.duration_s, 3), "wall_s": round(wall_s, 1), "machine": platform.machine(),
            "dropped": dict(getattr(source, "dropped", {})), "bag": dict(getattr(source, "meta", {})) if
            hasattr(source, "topics") else None,
            "lidar_fallback_fraction": round(sources.count(LIDAR) / max(len(sources), 1), 4),
            "heads_created": learner.ensemble.next_id,
            "cycles": [{"t": round(c.t_ready, 2), "head": c.head_id, "new": c.new_head,
                        "distances": [round(d, 3) for d in c.distances], "usable_loss": round(c.usable_loss, 3)}
                       for c in learner.cycles],
            "frames": frames, "labels": labels}
