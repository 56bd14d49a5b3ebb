"""The colour-only ceiling: how much of the truth's low / medium / high classes a per-pixel linear classifier
reads from colour and local texture alone, in the top half of the image (where the paper scores).

A world that such a classifier reads well is too easy for a camera: what ALTER learns beyond a colour rule
cannot show there. The features are what a colour-and-texture rule can see at a pixel: its colour (RGB,
chromaticity, hue, saturation, value), the colour of its neighbourhood, and the gradient and local spread
of brightness at two scales. No position, no depth.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from scenarios.metrics import Confusion

N_CLASSES = 3
MAX_TRAIN_PIXELS = 4000
"""Pixels drawn per training frame (stratified by class): enough for 16 weights per class."""


def pixel_features(image: np.ndarray) -> np.ndarray:
    """(H, W, 16) float32 colour and texture features of an (H, W, 3) uint8 RGB image."""
    rgb = image.astype(np.float32) / 255.0
    total = rgb.sum(-1, keepdims=True) + 1e-3
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV).astype(np.float32)
    hue = hsv[..., 0] * (np.pi / 90.0)  # OpenCV's hue is 0..180
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
    feats = [rgb, (rgb / total)[..., :2], np.stack([np.cos(hue), np.sin(hue)], -1), hsv[..., 1:] / 255.0,
             cv2.blur(rgb, (9, 9))]
    for sigma in (1.0, 3.0):
        smooth = cv2.GaussianBlur(grey, (0, 0), sigma)
        gx, gy = cv2.Sobel(smooth, cv2.CV_32F, 1, 0), cv2.Sobel(smooth, cv2.CV_32F, 0, 1)
        k = int(2 * round(2 * sigma) + 1)
        spread = np.sqrt(np.maximum(cv2.blur(grey * grey, (k, k)) - cv2.blur(grey, (k, k)) ** 2, 0))
        feats += [np.hypot(gx, gy)[..., None], spread[..., None]]
    return np.concatenate(feats, -1)


@dataclass(frozen=True)
class Sample:
    """One frame as the ceiling sees it: its image and the truth classes of the scored region."""

    image: np.ndarray
    """(H, W, 3) uint8 RGB."""
    classes: np.ndarray
    """(H, W) uint8 truth class (low 0, medium 1, high 2; 255 for sky and the vehicle)."""


def _scored(sample: Sample) -> tuple[np.ndarray, np.ndarray]:
    """Features (N, 16) and classes (N,) of the scored pixels of a frame's top half."""
    rows = sample.image.shape[0] // 2
    feats = pixel_features(sample.image)[:rows]
    feats = feats.reshape(-1, feats.shape[-1])
    cls = sample.classes[:rows].ravel()
    keep = cls < N_CLASSES
    return feats[keep], cls[keep]


def _training_set(samples: Sequence[Sample], rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = [], []
    for s in samples:
        x, y = _scored(s)
        per = MAX_TRAIN_PIXELS // N_CLASSES
        for c in range(N_CLASSES):
            idx = np.flatnonzero(y == c)
            if len(idx):
                pick = rng.choice(idx, min(per, len(idx)), replace=False)
                xs.append(x[pick])
                ys.append(y[pick])
    if not xs:
        raise ValueError("no scored pixel in the training frames (all sky or vehicle)")
    return np.concatenate(xs), np.concatenate(ys)


@dataclass(frozen=True)
class Ceiling:
    """What the linear classifier read of the held-out frames."""

    miou: float | None
    iou: tuple[float | None, ...]
    """Per class (low, medium, high); None where a class is in neither truth nor prediction."""
    train_frames: int
    test_frames: int
    test_pixels: int

    def as_dict(self) -> dict:
        return {"miou": self.miou, "iou": list(self.iou), "train_frames": self.train_frames,
                "test_frames": self.test_frames, "test_pixels": self.test_pixels}


def colour_ceiling(train: Sequence[Sample], test: Sequence[Sample], seed: int = 0) -> Ceiling:
    """Fit a class-balanced multinomial logistic regression on ``train``'s pixels and score ``test``'s: IoU per
    class accumulated over all test pixels, as a run's metrics are (``scenarios.metrics.Confusion``)."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.preprocessing import StandardScaler

    if not train or not test:
        raise ValueError("the colour ceiling needs at least one training and one test frame")
    x, y = _training_set(train, np.random.default_rng(seed))
    scaler = StandardScaler().fit(x)
    clf = LogisticRegression(max_iter=500, class_weight="balanced").fit(scaler.transform(x), y)
    confusion = Confusion()
    for s in test:
        xt, yt = _scored(s)
        if len(yt):
            confusion.add(yt, clf.predict(scaler.transform(xt)).astype(np.intp))
    return Ceiling(confusion.miou(), tuple(confusion.iou()), len(train), len(test), confusion.pixels)

