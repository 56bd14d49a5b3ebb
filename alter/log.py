"""A sensor log (format ``alter-sensor-log`` v1, ``docs/log-format.md``) read and replayed through ALTER in
arrival order. The reader itself is ``alter.log_reader`` (re-exported here), which loads neither torch nor
open3d: only ``labelled_frames`` needs ALTER's labeler, and imports it when called."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from alter.config import AlterLabelConfig
from alter.frames import CameraImage
from alter.log_reader import FORMAT, RANK, VERSION, LogError, SensorLog

__all__ = ["FORMAT", "RANK", "VERSION", "LogError", "SensorLog", "labelled_frames"]


def labelled_frames(log: SensorLog, config: AlterLabelConfig = AlterLabelConfig()
                    ) -> Iterator[tuple[CameraImage, np.ndarray]]:
    """(image, per-pixel cost label) pairs of a log, in time order as the near-to-far labeler makes them:
    what pretraining reads (``alter.pretrain.pretrain``)."""
    from alter.labels import NearToFarLabeler  # torch and open3d load here, not when a log is only opened
    from alter.pipeline import AlterPipeline

    pipe = AlterPipeline(NearToFarLabeler(log.T_base_lidar, config), {})
    for m in log.messages():
        pipe.feed(m)
        for image, label in pipe.take_labels():
            yield image, label.cost
