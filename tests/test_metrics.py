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


def test_a_shadow_run_is_scored_without_narrowing_the_shared_pixels():
    """A second run of a method (from another starting head) that predicts nothing must not shrink the pixels
    mIoU-10 compares the listed methods on, and is itself scored on those pixels."""
    truth = _truth()
    rows = truth.traversability.shape[0] // 2
    right = truth.cost[:rows].copy()
    alone, shadowed = Scorer(["m"]), Scorer(["m"], shadows=("m@start1",))
    alone.add(truth, {"m": right}, in_f15=True)
    shadowed.add(truth, {"m": right, "m@start1": np.full_like(right, np.nan)}, in_f15=True)
    a, s = alone.summary(), shadowed.summary()
    assert s["m"]["pixels_10"] == a["m"]["pixels_10"] > 0 and s["m"]["miou_10"] == pytest.approx(1.0)
    assert s["m@start1"]["pixels_10"] == a["m"]["pixels_10"] and s["m@start1"]["miou_10"] < 0.5


def test_start_runs_fold_into_their_mean():
    from scenarios.starts import average_starts

    summary = {"m": {"miou_h": 0.2, "frames": 10, "by": {"a": 0.1}, "x": None},
               "m@start1": {"miou_h": 0.6, "frames": 10, "by": {"a": 0.3}, "x": None},
               "k": {"miou_h": 0.5}}
    out = average_starts(summary)
    assert set(out) == {"m", "k"} and out["k"] == {"miou_h": 0.5}
    assert out["m"]["miou_h"] == pytest.approx(0.4) and out["m"]["by"]["a"] == pytest.approx(0.2)
    assert out["m"]["frames"] == 10 and out["m"]["x"] is None
    assert [r["miou_h"] for r in out["m"]["starts"]] == [0.2, 0.6]
