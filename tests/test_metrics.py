"""The run metrics on hand-made frames: the first 15 s of a segment and the rest are scored apart."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.metrics import Scorer
from sim.truth import FrameTruth


def _truth(h: int = 8, w: int = 6) -> FrameTruth:
    cls = np.repeat(np.array([0, 1, 2, 1], np.uint8), h * w // 4).reshape(h, w)  # low / medium / high rows
    return FrameTruth(surface=np.zeros((h, w), np.uint8), range_m=np.full((h, w), 20.0, np.float32),
                      depth_m=np.full((h, w), 20.0, np.float32), traversability=cls,
                      cost=cls.astype(np.float32) * 5.0)


def test_after_f15_scores_only_frames_past_the_first_15_s_of_their_segment():
    truth = _truth()
    rows = truth.traversability.shape[0] // 2
    right = truth.cost[:rows].copy()  # costs 0 / 5: low and medium, exactly the truth of the top half
    wrong = np.where(right < 2.5, 5.0, 0.0).astype(np.float32)  # low and medium swapped
    scorer = Scorer(["m"])
    scorer.add(truth, {"m": right}, in_f15=True)
    scorer.add(truth, {"m": wrong}, in_f15=False)
    s = scorer.summary()["m"]
    assert s["miou_h_f15"] == pytest.approx(1.0) and s["miou_10_f15"] == pytest.approx(1.0)
    assert s["miou_h_after_f15"] == pytest.approx(0.0) and s["miou_10_after_f15"] == pytest.approx(0.0)
    assert 0.0 < s["miou_h"] < 1.0


def test_after_f15_is_none_without_such_frames():
    truth = _truth()
    scorer = Scorer(["m"])
    scorer.add(truth, {"m": truth.cost[:4]}, in_f15=True)
    assert scorer.summary()["m"]["miou_h_after_f15"] is None
