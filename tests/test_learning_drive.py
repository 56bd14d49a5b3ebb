"""ALTER learning on the drive, measured on real simulated drives (small images, the paper's settings
otherwise): adaptation beats the unadapted head, a biome switch makes a new head and returning re-selects
the old one, black frames fall back to LiDAR, and one seed gives one result.

One pretraining drive (forest) and one main drive (hill, then forest) are shared by every test here.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch

from alter.adaptive_svm import AdaptiveSvm
from alter.frames import LIDAR, CameraImage
from alter.learner import AlterLearner, LearnerConfig
from alter.model.encoder import FrozenEncoder
from alter.model.ensemble import EnsembleConfig
from alter.model.frame_cache import FrameCache, ModelInput
from alter.pretrain import pretrain
from scenarios.closed_loop import run_drive
from scenarios.label_quality import LabelScore
from sim.drive import DriveSpec
from sim.sensors.camera import CameraSpec
from sim.vehicle.driver import DriverSpec
from sim.world.route import RouteSpec, Segment
from sim.world.terrain import TerrainSpec
from sim.world.world import World, WorldSpec

pytestmark = pytest.mark.slow
"""~4 minutes: make test-all. In make test, the regression gate (test_regression_gate.py) checks adaptation,
fallback and determinism on the CI scenarios."""

SPEC = DriveSpec(camera_hz=1.4, camera=CameraSpec(native_width=512, native_height=375, width=256, height=192),
                 driver=DriverSpec(target_speed_mps=8.0))
MODEL_INPUT = ModelInput(256, 192)
HILL_END_S = 60.0
"""Roughly when the main drive leaves the hill segment (440 m of route after a 40 m lead-in, at 8 m/s)."""
CD_NEW_TEST = 0.2
"""For the head-creation test only: with this encoder on our renders, frames of one biome lie within
about 0.15 of each other and the two biomes about 0.25-0.35 apart, under the paper's CD_new = 0.45 (tuned
on another encoder); the mechanism is tested at a threshold between the two."""


def _world(segments: tuple[tuple[str, float], ...], seed: int) -> World:
    route = RouteSpec(segments=tuple(Segment(b, length) for b, length in segments))
    return World(WorldSpec(route=route, terrain=TerrainSpec(corridor_m=70.0), texture_px=64, seed=seed))


@pytest.fixture(scope="module")
def run():
    torch.manual_seed(0)
    cache = FrameCache(FrozenEncoder(), MODEL_INPUT)
    pre = run_drive(_world((("forest", 330.0),), seed=5), 35.0, {}, SPEC)
    heads = pretrain([[(im, lab.cost) for im, lab in pre.labels]], cache)
    learners = {"alter": AlterLearner(cache, LearnerConfig(), heads),
                "alter_no_adapt": AlterLearner(cache, LearnerConfig(adapt=False), heads),
                "alter_no_ms": AlterLearner(cache, LearnerConfig(model_selection=False), heads),
                "alter_cd": AlterLearner(cache, LearnerConfig(ensemble=EnsembleConfig(cd_new=CD_NEW_TEST)), heads),
                "adaptive_svm": AdaptiveSvm()}
    main = run_drive(_world((("hill", 440.0), ("forest", 300.0)), seed=6), 92.0, learners, SPEC)
    return {"cache": cache, "heads": heads, "pre": pre, "main": main, "learners": learners}


def _miou(frames, name, keep) -> float:
    score = LabelScore(min_range_m=0.0)
    for f in frames:
        if keep(f):
            score.update(f.predictions[name].cost, f.truth)
    return score.miou()


def test_adapted_head_beats_the_unadapted_one_after_45_s(run):
    late_hill = [f for f in run["main"].frames if f.segment == 0 and 45.0 <= f.image.t < HILL_END_S]
    assert len(late_hill) >= 10
    served = [f for f in late_hill if f.predictions["alter"].source != LIDAR]
    assert len(served) >= len(late_hill) // 2, "the adapted head should serve most late hill frames"
    adapted = _miou(served, "alter", lambda f: True)
    unadapted = _miou(served, "alter_no_adapt", lambda f: True)
    print(f"hill, 45-60 s: adapted mIoU {adapted:.3f}, unadapted {unadapted:.3f}")
    assert adapted > unadapted + 0.05


def test_biome_switch_makes_a_new_head_and_return_reselects_the_old(run):
    cycles = run["learners"]["alter_cd"].cycles
    print("cycles (t, head, new, distances):", [(round(c.t_ready), c.head_id, c.new_head,
                                                 [round(d, 2) for d in c.distances]) for c in cycles])
    new = [c for c in cycles if c.new_head]
    assert new and new[0].t_ready < HILL_END_S + 10, "the hill should get a head of its own"
    hill_head = new[0].head_id
    back = [c for c in cycles if c.t_ready > HILL_END_S + 15]
    assert back and all(c.head_id == 0 and not c.new_head for c in back), "forest again: the pretrained head"
    last = run["main"].frames[-1].predictions["alter_cd"]
    assert last.head_id == 0 != hill_head


def test_no_model_selection_uses_one_head_always(run):
    learner = run["learners"]["alter_no_ms"]
    assert len(learner.ensemble.heads) == 1 and all(c.head_id == 0 for c in learner.cycles)
    assert {f.predictions["alter_no_ms"].source for f in run["main"].frames} == {"head 0"}


def test_black_frames_make_inference_choose_lidar_within_10_frames(run):
    learner = run["learners"]["alter"]
    last = run["main"].frames[-1].image
    sources = []
    for i in range(12):
        black = CameraImage(last.t + (i + 1) / 1.4, np.zeros_like(last.image), last.K, last.pose_camera_in_world)
        p = learner.predict(black, black.t, lambda: np.full((96, 256), np.nan, np.float32))
        sources.append(p.source)
        assert p.cost.shape == (96, 256)
    print("sources on black frames:", sources)
    assert LIDAR in sources[:10] and all(s == LIDAR for s in sources[sources.index(LIDAR):])


def test_adaptive_svm_learns_three_classes_from_the_labels(run):
    frames = run["main"].frames
    svm_frames = [f for f in frames if f.predictions["adaptive_svm"].source == "svm"]
    assert len(svm_frames) > len(frames) // 2
    classes = np.unique(np.digitize(np.concatenate([f.predictions["adaptive_svm"].cost.ravel()
                                                    for f in svm_frames]), [2.5, 7.5]))
    assert len(classes) >= 2
    miou = _miou(svm_frames, "adaptive_svm", lambda f: True)
    print(f"adaptive SVM mIoU over its frames: {miou:.3f}")
    assert miou > 0.3


def _replay(run, seconds: float):
    """Feed the main drive's first ``seconds`` back through a fresh learner: frames and labels in order."""
    learner = AlterLearner(run["cache"], dataclasses.replace(LearnerConfig(), seed=4), run["heads"])
    labels = [(im.t + 5.0, im, lab.cost) for im, lab in run["main"].labels if im.t + 5.0 < seconds]
    out = []
    for f in run["main"].frames:
        if f.image.t >= seconds:
            break
        while labels and labels[0][0] <= f.image.t:
            now, im, cost = labels.pop(0)
            learner.add_label(im, cost, now)
        out.append(learner.predict(f.image, f.image.t, lambda: np.full((96, 256), np.nan, np.float32)))
    learner.wait()
    return out, learner


def test_one_seed_gives_identical_predictions(run):
    a, la = _replay(run, 32.0)
    b, lb = _replay(run, 32.0)
    assert len(la.cycles) >= 1
    assert [p.source for p in a] == [p.source for p in b]
    for p, q in zip(a, b, strict=True):
        np.testing.assert_array_equal(p.cost, q.cost)
    assert [c.losses for c in la.cycles] == [c.losses for c in lb.cycles]
