"""Labelling in its own process changes when labels arrive, never what they are: one drive with the labeler
in the loop's process and in a worker process gives the same labels, predictions and training, bit for bit;
an error raised in the worker reaches the caller with its message; the worker reports its busy time; its
labels reach the learners a set lag after they are ready."""

from __future__ import annotations

import sys
import threading
from pathlib import Path

import numpy as np
import pytest
import torch

from alter.adaptive_svm import AdaptiveSvm
from alter.frames import CameraImage, LidarSweep, PoseStamped
from alter.label_worker import LabelWorker
from alter.labels import NearToFarLabeler
from alter.learner import AlterLearner, LearnerConfig
from alter.lidar_only import LidarOnly
from alter.model.encoder import FrozenEncoder
from alter.model.frame_cache import FrameCache, ModelInput
from alter.model.trainer import TrainConfig
from alter.pipeline import AlterPipeline
from scenarios.closed_loop import run_drive
from scenarios.label_process import label_process_threads
from sim.drive import DriveSpec
from sim.sensors.camera import CameraSpec

SPEC = DriveSpec(camera_hz=1.4, camera=CameraSpec(native_width=256, native_height=188, width=128, height=128))


def _drive(world, label_process: bool):
    torch.manual_seed(0)
    cache = FrameCache(FrozenEncoder(), ModelInput(128, 128))
    alter = AlterLearner(cache, LearnerConfig(train=TrainConfig(steps_per_cycle=2, l_usable=1e9),
                                              publish_latency_s=2.0))
    out = run_drive(world, 20.0, {"alter": alter, "lidar_only": LidarOnly()}, SPEC, label_process=label_process)
    return out, alter


def test_the_worker_process_gives_the_same_labels_predictions_and_training(small_world):
    (a, la), (b, lb) = _drive(small_world, False), _drive(small_world, True)
    assert len(a.labels) >= 20 and len(a.labels) == len(b.labels)
    for (ia, x), (ib, y) in zip(a.labels, b.labels, strict=True):
        assert ia.t == ib.t
        np.testing.assert_array_equal(x.cost, y.cost)
    sources = [f.predictions["alter"].source for f in a.frames]
    assert "lidar" in sources and any(s.startswith("head") for s in sources), sources
    assert sources == [f.predictions["alter"].source for f in b.frames]
    for fa, fb in zip(a.frames, b.frames, strict=True):
        for name in ("alter", "lidar_only"):
            np.testing.assert_array_equal(fa.predictions[name].cost, fb.predictions[name].cost)
    assert len(la.cycles) >= 1 and [c.losses for c in la.cycles] == [c.losses for c in lb.cycles]
    assert [c.t_ready for c in la.cycles] == [c.t_ready for c in lb.cycles]


def _sweep(t: float) -> LidarSweep:
    pts = np.array([[5.0, 0.0, 0.0], [6.0, 1.0, 0.0]], np.float32)
    return LidarSweep(t - 0.1, t, pts, np.array([0.0, 0.05], np.float32))


def test_an_error_on_the_worker_reaches_the_caller():
    worker = LabelWorker(np.eye(4))
    with pytest.raises(ValueError, match="before any odometry"):
        worker.result(worker.submit(_sweep(1.0)))
    worker.close()
    worker = LabelWorker(np.eye(4))
    worker.add_pose(PoseStamped(1.0, np.eye(4)))
    worker.add_pose(PoseStamped(1.0, np.eye(4)))
    with pytest.raises(ValueError, match="went backwards or repeated"):
        worker.result(worker.submit(_sweep(1.1)))
    worker.close()


def test_the_worker_labels_and_reports_its_time():
    worker = LabelWorker(np.eye(4))
    for k in range(30):
        worker.add_pose(PoseStamped(0.1 * k, np.eye(4)))
    tickets = [worker.submit(_sweep(0.1 * k)) for k in range(2, 30)]
    assert all(worker.result(t) == [] for t in tickets)  # no images: nothing to label
    worker.close()
    assert worker.stats["busy_s"] > 0 and worker.stats["cpu_s"] > 0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_label_process_loads_neither_torch_nor_mujoco():
    """It imports what its start-up function's module imports: from the closed loop's module that was torch
    and MuJoCo as well, twice the memory it needs."""
    worker = LabelWorker(np.eye(4), init=label_process_threads)
    for k in range(3):
        worker.add_pose(PoseStamped(0.1 * k, np.eye(4)))
    assert worker.result(worker.submit(_sweep(0.2))) == []  # it is past its start-up
    maps = Path(f"/proc/{worker.pid}/maps").read_text()
    worker.close()
    assert "libtorch" not in maps and "mujoco" not in maps


def test_large_answers_never_block_a_caller_that_keeps_sending():
    """Full-size labels come back while the caller is still writing sweeps into the pipe, never waiting for
    them until the end: the worker must keep reading its answers, or both sides block on a full pipe."""
    rng = np.random.default_rng(0)
    K = np.array([[400.0, 0, 256], [0, 400.0, 192], [0, 0, 1]])
    cam = np.array([[0.0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 1.5], [0, 0, 0, 1]])
    worker = LabelWorker(np.eye(4))
    done: list = []

    def drive() -> None:
        tickets = []
        for k in range(1, 90):
            t = 0.1 * k
            worker.add_pose(PoseStamped(t, np.eye(4)))
            pts = rng.uniform([-30, -30, -1], [30, 30, 2], (50_000, 3)).astype(np.float32)
            tickets.append(worker.submit(LidarSweep(t - 0.1, t, pts, np.linspace(0, 0.1, 50_000, dtype=np.float32))))
            if k % 7 == 0:
                worker.add_image(CameraImage(t, np.zeros((384, 512, 3), np.uint8), K, cam))
        done.extend(label for t in tickets for _, label in worker.result(t))

    caller = threading.Thread(target=drive, daemon=True)
    caller.start()
    caller.join(timeout=120)
    assert not caller.is_alive(), "caller and label process blocked each other"
    worker.close()
    assert len(done) == 5 and all(lab.cost.shape == (192, 512) for lab in done)  # images up to t = 3.9 s


def test_labels_from_the_worker_reach_the_learners_a_lag_later():
    """With a label process, a label is handed on at the first image at least ``label_lag_s`` after the sweep
    that made it ready (never sooner, so the loop need not wait), and ``wait`` hands on the rest."""
    K = np.array([[400.0, 0, 256], [0, 400.0, 192], [0, 0, 1]])
    cam = np.array([[0.0, 0, 1, 0], [-1, 0, 0, 0], [0, -1, 0, 1.5], [0, 0, 0, 1]])
    rng = np.random.default_rng(0)
    pipe = AlterPipeline(LabelWorker(np.eye(4)), {}, label_lag_s=2.0)
    handed: list[tuple[float, float]] = []
    try:
        for k in range(1, 120):
            t = 0.1 * k
            pipe.add_pose(PoseStamped(t, np.eye(4)))
            pts = rng.uniform([-30, -30, -1], [30, 30, 2], (5_000, 3)).astype(np.float32)
            pipe.add_sweep(LidarSweep(t - 0.1, t, pts, np.linspace(0, 0.1, 5_000, dtype=np.float32)))
            if k % 7 == 0:
                pipe.add_image(CameraImage(t, np.zeros((384, 512, 3), np.uint8), K, cam))
                handed += [(t, image.t) for image, _ in pipe.take_labels()]
        pipe.wait()
        left = [image.t for image, _ in pipe.take_labels()]
    finally:
        pipe.close()
    # an image's label is ready at the first sweep 5 s after it, and handed on 2 s after that at the earliest
    assert handed and all(at >= shot + 5.0 + 2.0 - 1e-6 for at, shot in handed), handed
    assert min(at - shot for at, shot in handed) < 5.0 + 2.0 + 0.75  # ... at the first image after that
    assert len(handed) + len(left) == len([k for k in range(7, 120, 7) if 0.1 * k + 5.0 <= 11.9 + 1e-9])


def test_the_lag_stays_under_the_learners_publication_delay():
    """3 s by default, half the shortest publication delay where that is less (0 for the Adaptive SVM, which
    predicts with each label at once); a lag a learner would notice is refused."""
    cache = FrameCache(FrozenEncoder(), ModelInput(128, 128))
    alter = AlterLearner(cache)  # its heads serve 10 s after their buffer is ready
    quick = AlterLearner(cache, LearnerConfig(publish_latency_s=2.0))
    frozen = AlterLearner(cache, LearnerConfig(adapt=False))
    labeler = NearToFarLabeler(np.eye(4))
    assert AlterPipeline(labeler, {"alter": alter, "lidar_only": LidarOnly()}).label_lag_s == 3.0
    assert AlterPipeline(labeler, {"alter": alter, "quick": quick}).label_lag_s == 1.0
    assert AlterPipeline(labeler, {"alter": alter, "svm": AdaptiveSvm()}).label_lag_s == 0.0
    assert AlterPipeline(labeler, {"frozen": frozen}, label_lag_s=30.0).label_lag_s == 30.0
    with pytest.raises(ValueError, match="under the learners' shortest publication delay"):
        AlterPipeline(labeler, {"alter": alter}, label_lag_s=12.0)
    with pytest.raises(ValueError, match="label_lag_s must be 0"):
        AlterPipeline(labeler, {"svm": AdaptiveSvm()}, label_lag_s=0.5)
