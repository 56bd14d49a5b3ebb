"""The learner's contract on edge cases: empty labels (a LiDAR dropout) teach nothing, with no head at
all inference serves the LiDAR view."""

from __future__ import annotations

import threading

import numpy as np
import torch

from alter.frames import LIDAR, CameraImage
from alter.learner import AlterLearner, LearnerConfig, _training_worker, training_threads
from alter.model.encoder import FrozenEncoder
from alter.model.ensemble import EnsembleConfig
from alter.model.frame_cache import FrameCache, ModelInput
from alter.model.trainer import TrainConfig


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


def test_black_frames_train_nothing_unless_the_guard_is_off():
    """A dead camera's frames come with good LiDAR labels; with the guard they never reach a buffer, without
    it (the paper's rule) they fill one, and its cycle spawns a head for black images."""
    label = np.full((96, 256), 3.0, np.float32)

    def black(t: float) -> CameraImage:
        im = _image(t)
        return CameraImage(t, np.zeros_like(im.image), im.K, im.pose_camera_in_world)

    guarded = AlterLearner(FrameCache(FrozenEncoder(), ModelInput(256, 192)))
    assert all(guarded.add_label(black(k * 0.7), label, k * 0.7 + 5) is None for k in range(20))
    assert not guarded.buffers._frames and not guarded.recent and not guarded.ensemble.heads
    cfg = LearnerConfig(train=TrainConfig(steps_per_cycle=1), min_image_std=0.0)
    paper = AlterLearner(FrameCache(FrozenEncoder(), ModelInput(256, 192)), cfg)
    records = [paper.add_label(black(k * 0.7), label, k * 0.7 + 5) for k in range(20)]
    paper.wait()
    assert any(r is not None and r.new_head for r in records) and paper.ensemble.heads


def test_frame_cache_tells_two_images_of_one_time_apart():
    cache = FrameCache(FrozenEncoder(), ModelInput(256, 192))
    a, b = _image(1.0), _image(2.0)
    b_at_1 = CameraImage(1.0, b.image, b.K, b.pose_camera_in_world)
    first = cache.encode(a)
    assert cache.encode(a) is first, "the same image is encoded once"
    other = cache.encode(b_at_1)
    assert other is not first and not torch.equal(other.embedding, first.embedding)
    assert torch.equal(other.embedding, cache.encode(b).embedding)


def _stream(background: bool) -> tuple[list, AlterLearner]:
    """40 s of synthetic frames at 1.4 Hz, each labelled 5 s later, through a learner with a small budget."""
    cfg = LearnerConfig(train=TrainConfig(steps_per_cycle=4, l_usable=1e9), background_training=background)
    learner = AlterLearner(FrameCache(FrozenEncoder(), ModelInput(256, 192)), cfg)
    label = np.where(np.arange(256)[None, :] < 128, 1.0, 8.0).astype(np.float32).repeat(96, 0)
    times = np.arange(0.0, 40.0, 1 / 1.4)
    out = []
    for t in times:
        for tl in times[(times + 5.0 > t - 1 / 1.4) & (times + 5.0 <= t)]:
            learner.add_label(_image(tl), label, t)
        p = learner.predict(_image(t), t, lambda: np.zeros((96, 256), np.float32))
        out.append((p.source, p.cost))
    learner.wait()
    return out, learner


def test_background_training_changes_nothing_but_when_it_runs():
    fg, a = _stream(False)
    bg, b = _stream(True)
    assert len(a.cycles) >= 2
    assert [c.losses for c in a.cycles] == [c.losses for c in b.cycles] and all(len(c.losses) == 4 for c in b.cycles)
    assert [c.usable_loss for c in a.cycles] == [c.usable_loss for c in b.cycles]
    assert [s for s, _ in fg] == [s for s, _ in bg]
    for (_, p), (_, q) in zip(fg, bg, strict=True):
        np.testing.assert_array_equal(p, q)
    assert {s for s, _ in bg} == {LIDAR, "head 0"}, "a head must serve (once published) for this to compare"


def test_the_training_thread_keeps_its_thread_count_whatever_the_caller_sets():
    """Torch sizes a thread at its first op from the count last set anywhere; the trainer's must not follow
    the caller's (it did, and background losses then differed from foreground ones in the last digits)."""
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(3)
        want = training_threads()
        learner, other = object.__new__(AlterLearner), object.__new__(AlterLearner)
        worker = _training_worker(learner)
        worker.submit(lambda: None).result()
        # each learner trains on a thread of its own (two cycles side by side), pinned alike
        mine, theirs = worker.submit(threading.get_ident), _training_worker(other).submit(threading.get_ident)
        assert _training_worker(learner) is worker and mine.result() != theirs.result()
        torch.set_num_threads(7)
        assert worker.submit(torch.get_num_threads).result() == want == 2
    finally:
        torch.set_num_threads(before)


def test_inference_window_holds_frames_by_count_or_by_duration():
    """The paper's window is the last 10 frames; as a duration it holds the frames of the last span seconds,
    the newest always (at 1.4 Hz, 1 s is one or two frames, 10 frames are 7 s)."""
    cache = FrameCache(FrozenEncoder(), ModelInput(256, 192))
    by_count = AlterLearner(cache)
    by_time = AlterLearner(cache, LearnerConfig(inference_window_s=1.0))
    one_frame = AlterLearner(cache, LearnerConfig(inference_window_s=0.1))
    view = np.zeros((96, 256), np.float32)
    for k in range(14):
        t = k / 1.4
        for learner in (by_count, by_time, one_frame):
            learner.predict(_image(t), t, lambda: view)
    assert len(by_count.window) == 10 and by_count.window[0][0] == 4 / 1.4
    assert [t for t, _ in by_time.window] == [12 / 1.4, 13 / 1.4]
    assert [t for t, _ in one_frame.window] == [13 / 1.4]


def test_a_buffer_straddling_two_scenes_trains_by_the_straddle_rule():
    """Buffers of noise, then of smooth gradients: by its own frames the second buffer is far from the first
    head and makes a new one ("new"); when its frames and the previous buffer's lie apart, "neither" trains
    nothing on it; the third buffer, all gradients, trains again under either rule."""

    def gradient(t: float) -> CameraImage:
        im = _image(t)
        ramp = np.linspace(0, 255, 256, dtype=np.float32)[None, :, None] * np.array([0.3, 0.8, 0.5], np.float32)
        return CameraImage(t, np.broadcast_to(ramp, im.image.shape).astype(np.uint8), im.K, im.pose_camera_in_world)

    label = np.full((96, 256), 2.0, np.float32)
    cache = FrameCache(FrozenEncoder(), ModelInput(256, 192))
    out = {}
    for rule in ("new", "neither"):
        cfg = LearnerConfig(train=TrainConfig(steps_per_cycle=1), straddle=rule,
                            ensemble=EnsembleConfig(cd_new=0.05), background_training=False)
        learner = AlterLearner(cache, cfg)
        for k in range(42):
            t = k * 0.7
            learner.add_label(_image(t) if k < 14 else gradient(t), label, t + 5)
        out[rule] = learner
    new, neither = out["new"], out["neither"]
    assert [c.new_head for c in new.cycles] == [True, True, False] and new.ensemble.next_id == 2
    assert len(neither.cycles) == 2 and len(neither.straddled) == 1 and neither.straddled[0] > new.cycles[0].t_ready
    assert neither.cycles[1].new_head and neither.cycles[1].t_ready > neither.straddled[0]


def test_usable_frames_own_judges_a_head_on_its_own_environment_only():
    """Noise scenes labelled cost 2, then gradient scenes labelled 9, then noise again: the third buffer trains
    the noise head. Judged on the last 20 s (the paper's rule) it sees the gradient frames, which it was never
    trained for, and fails L_usable; judged on its own buffers' frames ("own") it passes."""

    def gradient(t: float) -> CameraImage:
        im = _image(t)
        ramp = np.linspace(0, 255, 256, dtype=np.float32)[None, :, None] * np.array([0.3, 0.8, 0.5], np.float32)
        return CameraImage(t, np.broadcast_to(ramp, im.image.shape).astype(np.uint8), im.K, im.pose_camera_in_world)

    low, high = np.full((96, 256), 2.0, np.float32), np.full((96, 256), 9.0, np.float32)
    cache = FrameCache(FrozenEncoder(), ModelInput(256, 192))
    out = {}
    for rule in ("recent", "own"):
        cfg = LearnerConfig(train=TrainConfig(steps_per_cycle=8), straddle="new", usable_frames=rule,
                            ensemble=EnsembleConfig(cd_new=0.05), background_training=False)
        learner = AlterLearner(cache, cfg)
        for k in range(42):
            t = k * 0.7
            scene = gradient(t) if 14 <= k < 28 else _image(t)
            learner.add_label(scene, high if 14 <= k < 28 else low, t + 5)
        out[rule] = learner.cycles
    for cycles in out.values():
        assert [c.head_id for c in cycles] == [0, 1, 0]
    losses = [c.usable_loss for c in out["own"] + out["recent"]]
    assert out["recent"][2].usable_loss > 6.0 > out["own"][2].usable_loss, losses  # measured: 27.5 and 0.8
    assert out["recent"][0].usable_loss == out["own"][0].usable_loss  # one environment so far: the same frames
