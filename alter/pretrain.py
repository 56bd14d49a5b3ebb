"""Pretraining from recorded frames: offline, through the very same learner (buffers, model selection,
training cycles), one recorded sequence after another as if driven back to back."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence

import numpy as np

from alter.frames import CameraImage
from alter.learner import AlterLearner, LearnerConfig
from alter.model.ensemble import Head
from alter.model.frame_cache import FrameCache


def pretrain(sequences: Sequence[Iterable[tuple[CameraImage, np.ndarray]]], cache: FrameCache,
             config: LearnerConfig = LearnerConfig(), label_delay_s: float = 5.0, gap_s: float = 60.0,
             progress=None) -> list[Head]:
    """Heads trained on labelled frames ((image, cost) pairs in time order, one iterable per sequence).
    Each sequence's clock is shifted to start ``gap_s`` after the previous one ended, so the usability window
    never mixes sequences, and the frames of a sequence left over from its last buffer are dropped, so no
    buffer (and no selection set) mixes them either. Returns the ensemble's heads."""
    learner = AlterLearner(cache, dataclasses.replace(config, adapt=True))
    end: float | None = None
    for sequence in sequences:
        learner.buffers.reset()
        offset = None
        for image, cost in sequence:
            if offset is None:
                offset = 0.0 if end is None else end + gap_s - image.t
            shifted = dataclasses.replace(image, t=image.t + offset)
            record = learner.add_label(shifted, cost, shifted.t + label_delay_s)
            if record is not None and progress is not None:
                learner.wait()
                progress(record)
            end = shifted.t
    learner.wait()
    if not learner.ensemble.heads:
        raise ValueError("pretraining saw too few labelled frames to fill one training buffer")
    return learner.ensemble.heads
