"""The Adaptive SVM baseline (after Zhou et al. 2012): a linear SVM trained online by stochastic gradient
descent on per-patch colour and texture features, three classes (low / medium / high cost), from the same
near-to-far labels as ALTER. It is refit (``partial_fit``) on every 10 s buffer of labelled frames; until
its first fit the LiDAR-only view serves."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.linear_model import SGDClassifier
from sklearn.preprocessing import StandardScaler

from alter.frames import LIDAR, CameraImage, Prediction
from alter.patch_features import patch_features

CLASS_COST = np.array([1.25, 5.0, 8.75], np.float32)
"""The cost reported for each predicted class: the centre of its range ([0, 2.5), [2.5, 7.5), [7.5, 10])."""


@dataclass(frozen=True)
class SvmConfig:
    """Patch size (px), labelled share a patch needs to train on, SGD regularisation, buffer size."""

    patch: int = 8
    min_labelled: float = 0.25
    alpha: float = 1e-4
    frames_per_fit: int = 14
    top_fraction: float = 0.5
    seed: int = 0


def patch_classes(cost: np.ndarray, patch: int, min_labelled: float) -> np.ndarray:
    """(rows, W) cost with NaN holes -> (rows/p, W/p) majority class of labelled pixels, -1 when fewer than
    ``min_labelled`` of the patch is labelled."""
    r, w = cost.shape
    cls = np.where(np.isfinite(cost), np.digitize(np.nan_to_num(cost), [2.5, 7.5]), 3)
    blocks = cls.reshape(r // patch, patch, w // patch, patch).swapaxes(1, 2).reshape(r // patch, w // patch, -1)
    counts = np.stack([(blocks == c).sum(2) for c in range(3)], 2)
    labelled = counts.sum(2)
    return np.where(labelled >= min_labelled * patch * patch, counts.argmax(2), -1)


class AdaptiveSvm:
    """The learner interface of ``AlterPipeline``: ``add_label`` and ``predict``."""

    publication_delay_s = 0.0
    """It refits as labels come, and predicts with the fit at once."""

    def __init__(self, config: SvmConfig = SvmConfig()) -> None:
        self.config = config
        self.scaler = StandardScaler()
        self.svm = SGDClassifier(loss="hinge", alpha=config.alpha, random_state=config.seed)
        self.fitted = False
        self._features: dict[float, np.ndarray] = {}
        self._x: list[np.ndarray] = []
        self._y: list[np.ndarray] = []
        self._frames = 0

    def _crop(self, image: CameraImage) -> np.ndarray:
        rows = int(round(image.image.shape[0] * self.config.top_fraction))
        p = self.config.patch
        return image.image[: rows - rows % p, : image.image.shape[1] - image.image.shape[1] % p]

    def features(self, image: CameraImage) -> np.ndarray:
        """Patch features of an image (kept until its label arrives)."""
        f = self._features.get(image.t)
        if f is None:
            f = patch_features(self._crop(image), self.config.patch)
            self._features[image.t] = f
            while len(self._features) > 64:
                self._features.pop(next(iter(self._features)))
        return f

    def add_label(self, image: CameraImage, cost: np.ndarray, now: float) -> bool:
        """Collect the labelled patches; refit on every ``frames_per_fit`` frames. True when it refit."""
        f = self.features(image)
        y = patch_classes(cost[: f.shape[0] * self.config.patch, : f.shape[1] * self.config.patch],
                          self.config.patch, self.config.min_labelled)
        ok = y >= 0
        self._x.append(f[ok])
        self._y.append(y[ok])
        self._frames += 1
        if self._frames < self.config.frames_per_fit:
            return False
        x, y = np.concatenate(self._x), np.concatenate(self._y)
        self._x, self._y, self._frames = [], [], 0
        if len(y) == 0:
            return False
        self.scaler.partial_fit(x)
        self.svm.partial_fit(self.scaler.transform(x), y, classes=np.arange(3))
        self.fitted = True
        return True

    def predict(self, image: CameraImage, now: float, lidar_view) -> Prediction:
        if not self.fitted:
            return Prediction(image.t, lidar_view(), LIDAR)
        f = self.features(image)
        cls = self.svm.predict(self.scaler.transform(f.reshape(-1, f.shape[2]))).reshape(f.shape[:2])
        p = self.config.patch
        patch_cost = np.repeat(np.repeat(CLASS_COST[cls], p, 0), p, 1)
        rows = int(round(image.image.shape[0] * self.config.top_fraction))
        cost = np.full((rows, image.image.shape[1]), np.nan, np.float32)
        cost[: patch_cost.shape[0], : patch_cost.shape[1]] = patch_cost
        return Prediction(image.t, cost, "svm")
