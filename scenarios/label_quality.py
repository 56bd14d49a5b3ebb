"""Scoring self-supervised labels against the simulator's truth: 3-class IoU of labelled pixels and the
coverage of ground pixels by range bin (for near-to-far labels and for the LiDAR-only view)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.truth import FrameTruth
from sim.world.classes import Surface, Traversability

RANGE_BINS = ((10.0, 30.0), (30.0, 60.0), (60.0, 100.0))
GROUND = (Surface.TRAIL, Surface.GRASS, Surface.TALL_GRASS)


def cost_classes(cost: np.ndarray) -> np.ndarray:
    """low < 2.5 <= medium < 7.5 <= high; NaN -> 255."""
    cls = np.full(cost.shape, 255, np.uint8)
    cls[cost < 2.5] = 0
    cls[(cost >= 2.5) & (cost < 7.5)] = 1
    cls[cost >= 7.5] = 2
    return cls


@dataclass
class LabelScore:
    """Accumulates confusion (3x3) beyond ``min_range_m`` and ground-pixel coverage per range bin."""

    min_range_m: float = 10.0
    confusion: np.ndarray = field(default_factory=lambda: np.zeros((3, 3), np.int64))
    covered: np.ndarray = field(default_factory=lambda: np.zeros(len(RANGE_BINS), np.int64))
    ground: np.ndarray = field(default_factory=lambda: np.zeros(len(RANGE_BINS), np.int64))

    def update(self, cost: np.ndarray, truth: FrameTruth) -> None:
        rows = cost.shape[0]
        t_cls = truth.traversability[:rows]
        rng = truth.range_m[:rows]
        p_cls = cost_classes(cost)
        ok = (p_cls < 3) & (t_cls != Traversability.IGNORE) & (rng > self.min_range_m)
        np.add.at(self.confusion, (t_cls[ok], p_cls[ok]), 1)
        ground = np.isin(truth.surface[:rows], GROUND)
        for i, (lo, hi) in enumerate(RANGE_BINS):
            sel = ground & (rng >= lo) & (rng < hi)
            self.ground[i] += int(sel.sum())
            self.covered[i] += int((sel & (p_cls < 3)).sum())

    def iou(self) -> np.ndarray:
        c = self.confusion
        inter = np.diag(c).astype(float)
        union = c.sum(0) + c.sum(1) - np.diag(c)
        return np.where(union > 0, inter / np.maximum(union, 1), np.nan)

    def miou(self) -> float:
        return float(np.nanmean(self.iou()))

    def coverage(self) -> dict[str, float]:
        return {f"{int(lo)}-{int(hi)}m": float(c / g) if g else float("nan")
                for (lo, hi), c, g in zip(RANGE_BINS, self.covered, self.ground, strict=True)}
