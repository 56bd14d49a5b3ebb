"""Camera faults: each turns a rendered frame into what a failing camera would deliver while it is active.
``severity`` is in [0, 1]; random draws (blob positions, noise) come from the generator handed in, seeded
from the scenario."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import cv2
import numpy as np

from sim.faults.fault import Fault, fault_type
from sim.sensors.measurements import CameraFrame


@dataclass
class CameraFault(Fault):
    """Base: a window (judged at the frame's time) and a severity; ``corrupt`` changes the image while active."""

    sensor = "camera"

    def stamp(self, frame: CameraFrame) -> float:
        return frame.t

    def transform(self, frame: CameraFrame, rng: np.random.Generator) -> CameraFrame:
        return dataclasses.replace(frame, image=self.corrupt(frame.image, rng))

    def corrupt(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        raise NotImplementedError


@fault_type("camera_dropout")
class CameraDropout(CameraFault):
    """Black frames: the paper's View Drop. Below severity 1 each frame of the window is black with that
    probability (a loose connector); at 1 every frame is, and nothing is drawn."""

    def corrupt(self, image, rng):
        if self.severity < 1 and rng.random() >= self.severity:
            return image
        return np.zeros_like(image)


@fault_type("frozen_frame")
@dataclass
class FrozenFrame(CameraFault):
    """The camera keeps delivering the first frame of the window; below severity 1 each later frame is that
    frame again with that probability, else the live one (a stalling driver)."""

    _held: np.ndarray | None = field(default=None, repr=False)

    def corrupt(self, image, rng):
        if self._held is None:
            self._held = image.copy()
        elif self.severity < 1 and rng.random() >= self.severity:
            return image
        return self._held.copy()


@fault_type("mud")
@dataclass
class Mud(CameraFault):
    """Opaque brown blobs that stay put for the window, covering about ``severity`` / 2 of the image."""

    _mask: np.ndarray | None = field(default=None, repr=False)

    def _blobs(self, h: int, w: int, rng: np.random.Generator) -> np.ndarray:
        mask = np.zeros((h, w), np.uint8)
        target = 0.5 * self.severity
        while mask.mean() < target * 1.0:
            c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
            axes = (int(rng.uniform(0.04, 0.14) * w), int(rng.uniform(0.04, 0.14) * h))
            cv2.ellipse(mask, c, axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
        return cv2.GaussianBlur(mask.astype(np.float32), (0, 0), 2.0)[..., None] > 0.5

    def corrupt(self, image, rng):
        if self._mask is None:
            self._mask = self._blobs(*image.shape[:2], rng)
        mud = np.array([92, 64, 38], np.float32) * rng.uniform(0.85, 1.15, image.shape[:2])[..., None]
        return np.where(self._mask, mud, image).astype(np.uint8)


@fault_type("heavy_noise")
class HeavyNoise(CameraFault):
    """Sensor noise: Gaussian, standard deviation 80 grey levels at severity 1."""

    def corrupt(self, image, rng):
        noisy = image.astype(np.float32) + rng.normal(0, 80 * self.severity, image.shape)
        return np.clip(noisy, 0, 255).astype(np.uint8)


@fault_type("glare")
class Glare(CameraFault):
    """Over-exposure (gain up to 4x) and a bright flare near the top of the frame."""

    def corrupt(self, image, rng):
        h, w = image.shape[:2]
        out = image.astype(np.float32) * (1 + 3 * self.severity)
        yy, xx = np.mgrid[0:h, 0:w]
        flare = np.exp(-(((xx - 0.7 * w) / (0.25 * w)) ** 2 + ((yy - 0.15 * h) / (0.25 * h)) ** 2))
        return np.clip(out + 255 * self.severity * flare[..., None], 0, 255).astype(np.uint8)


@fault_type("motion_blur")
class MotionBlur(CameraFault):
    """Blur along the image rows, up to 31 px at severity 1."""

    def corrupt(self, image, rng):
        n = max(int(round(31 * self.severity)) | 1, 1)
        k = np.zeros((n, n), np.float32)
        k[n // 2] = 1.0 / n
        return cv2.filter2D(image, -1, k)


@fault_type("water_droplets")
@dataclass
class WaterDroplets(CameraFault):
    """Round drops that blur and brighten what is behind them; about 40 drops at severity 1, fixed."""

    _drops: list | None = field(default=None, repr=False)

    def corrupt(self, image, rng):
        h, w = image.shape[:2]
        if self._drops is None:
            n = max(int(40 * self.severity), 1)
            self._drops = [(int(rng.integers(0, w)), int(rng.integers(0, h)), int(rng.uniform(0.015, 0.05) * w))
                           for _ in range(n)]
        mask = np.zeros((h, w), np.uint8)
        for x, y, r in self._drops:
            cv2.circle(mask, (x, y), r, 1, -1)
        blurred = cv2.GaussianBlur(image, (0, 0), 6.0).astype(np.float32) * 1.1 + 12
        return np.where(mask[..., None] > 0, np.clip(blurred, 0, 255), image).astype(np.uint8)

