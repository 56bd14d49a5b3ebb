"""Colour and texture features per image patch for the Adaptive SVM baseline (after Zhou et al. 2012):
mean and standard deviation of RGB and HSV, the mean magnitude of a 2-scale x 4-orientation Gabor bank,
and the patch's normalised row, for every ``patch`` x ``patch`` pixel block."""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

N_FEATURES = 12 + 8 + 1


@lru_cache(maxsize=2)
def gabor_bank(patch: int) -> tuple[np.ndarray, ...]:
    """Eight zero-mean Gabor kernels: wavelengths of one and two patches' quarter, four orientations."""
    kernels = []
    for lam in (patch / 2.0, patch):
        for theta in np.arange(4) * np.pi / 4:
            k = cv2.getGaborKernel((2 * patch + 1, 2 * patch + 1), 0.56 * lam, theta, lam, 0.5, 0.0, cv2.CV_32F)
            kernels.append(k - k.mean())
    return tuple(kernels)


def _blocks(x: np.ndarray, patch: int) -> np.ndarray:
    """(H,W,C) -> (H/p, W/p, p*p, C)."""
    h, w, c = x.shape
    return x.reshape(h // patch, patch, w // patch, patch, c).swapaxes(1, 2).reshape(h // patch, w // patch, -1, c)


def patch_features(image: np.ndarray, patch: int = 8) -> np.ndarray:
    """(H,W,3) uint8 RGB, H and W multiples of ``patch`` -> (H/p, W/p, 21) float32 features."""
    h, w = image.shape[:2]
    if h % patch or w % patch:
        raise ValueError(f"image {w}x{h} is not a whole number of {patch}-pixel patches")
    rgb = image.astype(np.float32) / 255.0
    hsv = cv2.cvtColor(image, cv2.COLOR_RGB2HSV).astype(np.float32) / np.array([180.0, 255.0, 255.0], np.float32)
    colour = _blocks(np.concatenate([rgb, hsv], 2), patch)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32) / 255.0
    gabor = np.stack([np.abs(cv2.filter2D(grey, -1, k)) for k in gabor_bank(patch)], 2)
    row = np.broadcast_to(((np.arange(h // patch) + 0.5) / (h // patch))[:, None, None], (h // patch, w // patch, 1))
    return np.concatenate([colour.mean(2), colour.std(2), _blocks(gabor, patch).mean(2), row], 2).astype(np.float32)
