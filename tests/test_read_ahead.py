"""The drive reads ahead of the loop on a thread of its own and changes nothing the loop sees: the same
sequence, never more than the bound ahead, the producer's error where the sequence broke, a producer stopped
when the consumer leaves; and one closed-loop drive with and without it gives the same labels, predictions
and training, bit for bit, with two learners training side by side."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
import torch

from alter.learner import AlterLearner, LearnerConfig
from alter.lidar_only import LidarOnly
from alter.model.encoder import FrozenEncoder
from alter.model.frame_cache import FrameCache, ModelInput
from alter.model.trainer import TrainConfig
from scenarios.closed_loop import run_drive
from scenarios.read_ahead import read_ahead
from sim.drive import DriveSpec
from sim.sensors.camera import CameraSpec


def _stamped(n: int, made: list[float] | None = None, fail_at: int | None = None):
    for k in range(n):
        if k == fail_at:
            raise RuntimeError(f"broke at {k}")
        if made is not None:
            made.append(0.1 * k)
        yield 0.1 * k, k


def test_the_same_items_in_order_made_on_another_thread():
    threads = set()

    def made_where():
        for item in _stamped(50):
            threads.add(threading.current_thread().name)
            yield item

    assert [k for _, k in read_ahead(made_where(), 1.0, stamp=lambda x: x[0])] == list(range(50))
    assert threads == {"alter-sim-drive"}
    assert [k for _, k in read_ahead(_stamped(5), 0.0, stamp=lambda x: x[0])] == list(range(5))


def test_the_producer_stays_within_the_bound_of_what_was_taken():
    made: list[float] = []
    for t, _ in read_ahead(_stamped(40, made), 0.5, stamp=lambda x: x[0]):
        time.sleep(0.002)  # a slow consumer: the producer would run to the end without the bound
        assert max(made) <= t + 0.5 + 0.1 + 1e-9  # queued within the bound; the next one made, held back


def test_the_producers_error_comes_after_the_items_made_before_it():
    got = []
    with pytest.raises(RuntimeError, match="broke at 7"):
        for _, k in read_ahead(_stamped(20, fail_at=7), 10.0, stamp=lambda x: x[0]):
            got.append(k)
    assert got == list(range(7))
    with pytest.raises(ValueError, match="ahead_s must be >= 0"):
        next(read_ahead(_stamped(3), -1.0, stamp=lambda x: x[0]))


def test_leaving_early_stops_the_producer():
    made: list[float] = []
    items = read_ahead(_stamped(10**6, made), 0.3, stamp=lambda x: x[0])
    for _, k in items:
        if k == 3:
            break
    items.close()
    assert not any(t.name == "alter-sim-drive" for t in threading.enumerate())
    assert len(made) < 20


SPEC = DriveSpec(camera_hz=1.4, camera=CameraSpec(native_width=256, native_height=188, width=128, height=128))


def _drive(world, read_ahead_s: float, learners: int = 1):
    torch.manual_seed(0)
    cache = FrameCache(FrozenEncoder(), ModelInput(128, 128))
    config = LearnerConfig(train=TrainConfig(steps_per_cycle=2, l_usable=1e9), publish_latency_s=2.0)
    alters = {f"alter{k}": AlterLearner(cache, config) for k in range(learners)}
    seen_drive_thread = []
    out = run_drive(world, 20.0, {**alters, "lidar_only": LidarOnly()}, SPEC, read_ahead_s=read_ahead_s,
                    on_frame=lambda f: seen_drive_thread.append(
                        any(t.name == "alter-sim-drive" for t in threading.enumerate())))
    return out, list(alters.values()), seen_drive_thread


def test_a_drive_read_ahead_gives_the_same_labels_predictions_and_training(small_world):
    """One learner on the loop's thread's drive, against two on a drive read ahead (their cycles on a training
    thread each, side by side): the same labels, predictions and losses."""
    (a, (la,), inline), (b, (lb, lb2), ahead) = _drive(small_world, 0.0), _drive(small_world, 5.0, learners=2)
    assert not any(inline) and any(ahead)  # (the drive thread ends when the drive does, before the last frames)
    assert len(a.labels) >= 20 and len(a.labels) == len(b.labels)
    for (ia, x), (ib, y) in zip(a.labels, b.labels, strict=True):
        assert ia.t == ib.t
        np.testing.assert_array_equal(x.cost, y.cost)
    assert len(a.frames) == len(b.frames) and a.sim_s == b.sim_s
    for fa, fb in zip(a.frames, b.frames, strict=True):
        assert (fa.route_m, fa.segment, fa.image.t) == (fb.route_m, fb.segment, fb.image.t)
        np.testing.assert_array_equal(fa.truth.cost, fb.truth.cost)
        for name, other in (("alter0", "alter0"), ("alter0", "alter1"), ("lidar_only", "lidar_only")):
            assert fa.predictions[name].source == fb.predictions[other].source
            np.testing.assert_array_equal(fa.predictions[name].cost, fb.predictions[other].cost)
    losses = [c.losses for c in la.cycles]
    assert len(losses) >= 1 and losses == [c.losses for c in lb.cycles] == [c.losses for c in lb2.cycles]


def test_an_error_in_the_loop_stops_the_drive_thread_before_the_drive_closes(small_world):
    def fail(_frame):
        raise RuntimeError("the loop failed")

    with pytest.raises(RuntimeError, match="the loop failed"):
        run_drive(small_world, 20.0, {"lidar_only": LidarOnly()}, SPEC, on_frame=fail)
    assert not any(t.name == "alter-sim-drive" for t in threading.enumerate())
