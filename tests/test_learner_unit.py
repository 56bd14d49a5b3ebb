"""The learner's contract on edge cases: empty labels (a LiDAR dropout) teach nothing, and with no head at
all inference serves the LiDAR view."""

from __future__ import annotations

import numpy as np
import torch

from alter.frames import CameraImage
from alter.learner import LIDAR, AlterLearner
from alter.model.encoder import FrozenEncoder
from alter.model.frame_cache import FrameCache, ModelInput


def _image(t: float) -> CameraImage:
    img = np.random.default_rng(int(t * 10)).integers(0, 255, (192, 256, 3), dtype=np.uint8)
    return CameraImage(t, img, np.array([[200.0, 0, 128], [0, 200, 96], [0, 0, 1]]), np.eye(4))


def test_empty_labels_are_not_buffered_and_no_head_means_lidar():
    learner = AlterLearner(FrameCache(FrozenEncoder(), ModelInput(256, 192)))
    empty = np.full((96, 256), np.nan, np.float32)
    for k in range(20):
        assert learner.add_label(_image(k * 0.7), empty, k * 0.7 + 5) is None
    assert not learner.buffers._frames and not learner.recent and not learner.ensemble.heads
    view = np.full((96, 256), 4.0, np.float32)
    p = learner.predict(_image(20.0), 20.0, lambda: view)
    assert p.source == LIDAR and p.cost is view and p.head_id is None


def test_frame_cache_tells_two_images_of_one_time_apart():
    cache = FrameCache(FrozenEncoder(), ModelInput(256, 192))
    a, b = _image(1.0), _image(2.0)
    b_at_1 = CameraImage(1.0, b.image, b.K, b.pose_camera_in_world)
    first = cache.encode(a)
    assert cache.encode(a) is first, "the same image is encoded once"
    other = cache.encode(b_at_1)
    assert other is not first and not torch.equal(other.embedding, first.embedding)
    assert torch.equal(other.embedding, cache.encode(b).embedding)
