"""The paper's metrics and ours, accumulated over evaluated frames (IoU from summed confusion, never averaged
per frame), on the top part of the image without sky or vehicle:

- mIoU-10: pixels beyond 10 m where every compared method has a prediction;
- mIoU-H: every pixel, sparse predictions filled by linear interpolation (nearest outside their hull);
- F15: the same over frames within 15 s of entering a route segment;
- mIoU per range bin (10-30, 30-50, 50-100, > 100 m) over each method's own predicted pixels.

A pixel a method leaves unpredicted in mIoU-H (nothing to interpolate from) counts against the true class.
The self-supervised labels (``ssl_labels``) are a reference: scored on their own labelled pixels beyond
10 m for mIoU-10, so they never shrink the other methods' common mask.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.interpolate import griddata

from scenarios.methods import REFERENCES
from sim.truth import FrameTruth
from sim.world.classes import Traversability

RANGE_BINS = ((10.0, 30.0), (30.0, 50.0), (50.0, 100.0), (100.0, np.inf))
EDGES = (2.5, 7.5)
NONE = 3
"""The 'no prediction' column of a confusion matrix."""


def classes(cost: np.ndarray) -> np.ndarray:
    """Cost -> 0 low / 1 medium / 2 high, NaN -> 3 (no prediction)."""
    return np.where(np.isfinite(cost), np.digitize(np.nan_to_num(cost), EDGES), NONE).astype(np.uint8)


def fill_sparse(cost: np.ndarray, step: int = 4) -> np.ndarray:
    """Fill NaN pixels by linear interpolation of the predicted ones (nearest beyond their convex hull),
    computed on a grid ``step`` pixels apart and resized back."""
    ok = np.isfinite(cost)
    if ok.all() or not ok.any():
        return cost
    small = cost[::step, ::step]
    sok = np.isfinite(small)
    if sok.sum() < 3:
        return np.where(ok, cost, np.nanmean(cost)).astype(np.float32)
    pts = np.argwhere(sok)
    vals = small[sok]
    todo = np.argwhere(~sok)
    filled = small.copy()
    try:
        lin = griddata(pts, vals, todo, method="linear")
    except Exception:  # degenerate (collinear) point sets: nearest only
        lin = np.full(len(todo), np.nan)
    near = griddata(pts, vals, todo, method="nearest")
    filled[~sok] = np.where(np.isfinite(lin), lin, near)
    up = cv2.resize(filled.astype(np.float32), (cost.shape[1], cost.shape[0]), interpolation=cv2.INTER_LINEAR)
    return np.where(ok, cost, up).astype(np.float32)


def fill_each(costs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``fill_sparse`` of each method's map, once per distinct array: methods served by the LiDAR view on a
    frame hold the same map, and its interpolation is the costly part of scoring."""
    done: dict[int, np.ndarray] = {}
    out = {}
    for m, c in costs.items():
        if id(c) not in done:
            done[id(c)] = fill_sparse(c)
        out[m] = done[id(c)]
    return out


@dataclass
class Confusion:
    """Truth (3 classes) x prediction (3 classes + none) pixel counts."""

    counts: np.ndarray = field(default_factory=lambda: np.zeros((3, 4), np.int64))

    def add(self, truth_cls: np.ndarray, pred_cls: np.ndarray) -> None:
        cells = truth_cls.astype(np.intp) * 4 + pred_cls
        self.counts += np.bincount(cells.ravel(), minlength=12)[:12].reshape(3, 4)

    def iou(self) -> list[float | None]:
        c = self.counts
        inter = np.diag(c[:, :3]).astype(float)
        union = c.sum(1) + c[:, :3].sum(0) - inter
        return [float(i / u) if u > 0 else None for i, u in zip(inter, union, strict=True)]

    def miou(self) -> float | None:
        vals = [v for v in self.iou() if v is not None]
        return float(np.mean(vals)) if vals else None

    @property
    def pixels(self) -> int:
        return int(self.counts.sum())


@dataclass
class MethodScore:
    """Every accumulator of one method."""

    m10: Confusion = field(default_factory=Confusion)
    mh: Confusion = field(default_factory=Confusion)
    m10_f15: Confusion = field(default_factory=Confusion)
    mh_f15: Confusion = field(default_factory=Confusion)
    m10_after: Confusion = field(default_factory=Confusion)
    """Frames 15 s or more after entering their segment: what a method does once it had time to adapt."""
    mh_after: Confusion = field(default_factory=Confusion)
    by_range: list[Confusion] = field(default_factory=lambda: [Confusion() for _ in RANGE_BINS])
    frames: int = 0
    lidar_frames: int = 0

    def summary(self) -> dict:
        def r(x):
            return None if x is None else round(x, 4)

        return {"miou_10": r(self.m10.miou()), "miou_h": r(self.mh.miou()),
                "miou_10_f15": r(self.m10_f15.miou()), "miou_h_f15": r(self.mh_f15.miou()),
                "miou_10_after_f15": r(self.m10_after.miou()), "miou_h_after_f15": r(self.mh_after.miou()),
                "iou_per_class": {k: r(v) for k, v in zip(("low", "medium", "high"), self.mh.iou(), strict=True)},
                "iou_per_class_10": {k: r(v) for k, v in zip(("low", "medium", "high"), self.m10.iou(),
                                                              strict=True)},
                "miou_by_range": {_bin_name(lo, hi): r(c.miou()) for (lo, hi), c in zip(RANGE_BINS, self.by_range,
                                                                                       strict=True)},
                "lidar_fallback_fraction": r(self.lidar_frames / self.frames) if self.frames else None,
                "frames": self.frames, "pixels_10": self.m10.pixels}


def _bin_name(lo: float, hi: float) -> str:
    return f">{int(lo)}m" if not np.isfinite(hi) else f"{int(lo)}-{int(hi)}m"


def frame_miou(filled: np.ndarray, truth: FrameTruth) -> float | None:
    """One frame's mIoU-H from a filled cost map (for plots over time)."""
    c = Confusion()
    t = truth.traversability[: filled.shape[0]]
    ok = t != Traversability.IGNORE
    c.add(t[ok], classes(filled)[ok])
    return c.miou()


class Scorer:
    """Scores every method's prediction of an evaluated frame against its truth."""

    def __init__(self, methods: list[str], reference: tuple[str, ...] = REFERENCES,
                 shadows: tuple[str, ...] = ()) -> None:
        """``shadows``: further runs of a method (from another starting head) scored on the pixels the
        compared methods share, without narrowing them (mIoU-10's pixels stay those of the methods listed)."""
        self.methods = list(methods) + list(shadows)
        self.reference = reference
        self.compared = [m for m in methods if m not in reference]
        self.scores = {m: MethodScore() for m in self.methods}

    def add(self, truth: FrameTruth, costs: dict[str, np.ndarray], in_f15: bool,
            sources: dict[str, str] | None = None, filled: dict[str, np.ndarray] | None = None) -> None:
        """One frame: ``costs`` holds each method's (rows, W) cost (NaN: no prediction); ``filled`` the
        same maps after ``fill_sparse`` when the caller has them already."""
        if not costs:
            return
        rows = next(iter(costs.values())).shape[0]
        t_cls = truth.traversability[:rows]
        rng = truth.range_m[:rows]
        valid = t_cls != Traversability.IGNORE
        cls = {m: classes(c) for m, c in costs.items()}
        common = valid & (rng > 10.0)
        for m in self.compared:
            if m in cls:
                common &= cls[m] != NONE
        for m, c in costs.items():
            s = self.scores[m]
            s.frames += 1
            s.lidar_frames += int(sources is not None and sources.get(m) == "lidar")
            m10 = common if m not in self.reference else valid & (rng > 10.0) & (cls[m] != NONE)
            s.m10.add(t_cls[m10], cls[m][m10])
            dense = classes(filled[m] if filled is not None and m in filled else fill_sparse(c))
            s.mh.add(t_cls[valid], dense[valid])
            c10, ch = (s.m10_f15, s.mh_f15) if in_f15 else (s.m10_after, s.mh_after)
            c10.add(t_cls[m10], cls[m][m10])
            ch.add(t_cls[valid], dense[valid])
            own = valid & (cls[m] != NONE)
            for (lo, hi), conf in zip(RANGE_BINS, s.by_range, strict=True):
                sel = own & (rng >= lo) & (rng < hi)
                conf.add(t_cls[sel], cls[m][sel])

    def summary(self) -> dict:
        return {m: s.summary() for m, s in self.scores.items()}
