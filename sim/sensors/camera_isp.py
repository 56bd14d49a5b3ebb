"""What a camera does to the light after the lens, applied to the render in linear light: motion blur along the
image motion of the shutter's time, lens softness, vignetting, a colour cast and the white balance that
partly corrects it, auto exposure that follows the scene with a lag, shot and read noise, then JPEG.

The render is taken as display-encoded (gamma 2.2) scene colour at the exposure the renderer's lights give.
Exposure and white balance meter the current frame but act from the next one on, as a real camera's control
loop does, so entering shade or turning towards the sun shows as a frame or two of wrong exposure. Every
random draw comes from the generator the camera was reset with.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from sim.sensors.camera_profile import CameraProfile

GAMMA = 2.2
MAX_BLUR_TAPS = 9
LUMA = np.array([0.2126, 0.7152, 0.0722], np.float32)
WB_LIMIT = 0.3
"""Largest white-balance correction (log gain per channel)."""
TO_LINEAR = ((np.arange(256, dtype=np.float32) / 255.0) ** GAMMA).astype(np.float32)
"""uint8 display value -> linear light."""
ENCODE_LEVELS = 4096
TO_DISPLAY = (np.linspace(0, 1, ENCODE_LEVELS, dtype=np.float32) ** (1 / GAMMA) * 255 + 0.5).astype(np.uint8)
"""Linear light quantised to ENCODE_LEVELS steps -> uint8 display value."""


def motion_flow(depth_m: np.ndarray, K: np.ndarray, v_cam: np.ndarray, w_cam: np.ndarray, shutter_s: float
                ) -> np.ndarray:
    """(H, W, 2) image motion (pixels) over ``shutter_s`` of static points at z-depth ``depth_m`` seen by a
    camera moving at ``v_cam`` (m/s) and turning at ``w_cam`` (rad/s), both in its own OpenCV axes."""
    h, w = depth_m.shape
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    u, v = np.meshgrid(np.arange(w, dtype=np.float32) + 0.5, np.arange(h, dtype=np.float32) + 0.5)
    x, y = (u - cx) / fx, (v - cy) / fy
    inv_z = 1.0 / np.maximum(depth_m, 0.05)
    vx, vy, vz = (float(c) for c in v_cam)
    wx, wy, wz = (float(c) for c in w_cam)
    dx = (x * vz - vx) * inv_z + x * y * wx - (1 + x * x) * wy + y * wz
    dy = (y * vz - vy) * inv_z + (1 + y * y) * wx - x * y * wy - x * wz
    return np.stack([dx * fx, dy * fy], -1).astype(np.float32) * np.float32(shutter_s)


def _motion_blur(lin: np.ndarray, flow: np.ndarray) -> np.ndarray:
    """The image averaged along each pixel's motion over the shutter (a box over the path, centred)."""
    longest = float(np.abs(flow).max()) if flow.size else 0.0
    taps = int(min(MAX_BLUR_TAPS, np.ceil(longest)))
    if taps < 2:
        return lin
    h, w = lin.shape[:2]
    u, v = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    out = np.zeros_like(lin)
    for k in np.linspace(-0.5, 0.5, taps, dtype=np.float32):
        out += cv2.remap(lin, u + k * flow[..., 0], v + k * flow[..., 1], cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REFLECT)
    return out / taps


@lru_cache(maxsize=8)
def _centre_weights(h: int, w: int) -> np.ndarray:
    """Centre-weighted metering: a Gaussian over the image, sigma a third of its size."""
    y = (np.arange(h, dtype=np.float32) + 0.5) / h - 0.5
    x = (np.arange(w, dtype=np.float32) + 0.5) / w - 0.5
    g = np.exp(-(y[:, None] ** 2 + x[None, :] ** 2) / (2 * (1 / 3) ** 2))
    return g / g.sum()


@lru_cache(maxsize=8)
def _falloff(h: int, w: int, strength: float) -> np.ndarray:
    """(H, W, 1) vignetting: 1 at the centre, 1 - strength in the corners, quadratic in the radius."""
    y = (np.arange(h, dtype=np.float32) + 0.5) / h * 2 - 1
    x = (np.arange(w, dtype=np.float32) + 0.5) / w * 2 - 1
    return (1 - strength * (x[None, :] ** 2 + y[:, None] ** 2) / 2)[..., None].astype(np.float32)


class CameraIsp:
    """The camera's processing with its state (exposure, white balance) between frames."""

    def __init__(self, profile: CameraProfile, rng: np.random.Generator) -> None:
        self.profile, self.rng = profile, rng
        wb = profile.white_balance
        cast = rng.normal(0.0, wb.cast_sigma, 3) if wb is not None else np.zeros(3)
        self.cast = (cast - cast.mean()).astype(np.float32)
        """The drive's colour cast (log gain per channel, mean 0): the scene's light as this sensor sees it."""
        self.log_gain: float | None = None
        self.wb_log = np.zeros(3, np.float32)
        self.t: float | None = None

    def _lag(self, lag_s: float, t: float) -> float:
        """How far a control moves towards its target between the last frame and ``t``."""
        if self.t is None or lag_s <= 0:
            return 1.0
        return float(1.0 - np.exp(-max(t - self.t, 0.0) / lag_s))

    def _meter(self, lin: np.ndarray, t: float) -> None:
        """Move exposure and white balance towards what this frame calls for (used from the next frame on)."""
        p = self.profile
        if p.exposure is not None:
            e = p.exposure
            weights = _centre_weights(*lin.shape[:2])
            luma = float(np.einsum("hwc,c,hw->", lin, LUMA, weights, optimize=True))
            lo, hi = (np.log(2.0) * s for s in e.ev_range)
            target = float(np.clip(np.log(e.target / max(luma, 1e-4)), lo, hi))
            self.log_gain = target if self.log_gain is None else self.log_gain + self._lag(e.lag_s, t) * (
                target - self.log_gain)
        if p.white_balance is not None:
            means = np.log(np.maximum(lin.reshape(-1, 3).mean(0), 1e-4))
            want = np.clip(p.white_balance.strength * (means.mean() - means), -WB_LIMIT, WB_LIMIT)
            self.wb_log = (self.wb_log + self._lag(p.white_balance.lag_s, t) * (want - self.wb_log)).astype(
                np.float32)
        self.t = t

    def process(self, image: np.ndarray, t: float, flow: np.ndarray | None = None) -> np.ndarray:
        """The (H, W, 3) uint8 RGB image the camera delivers at ``t`` (s) from a render of the same size;
        ``flow`` (H, W, 2) is the image motion over the shutter in pixels (None: no motion blur)."""
        p = self.profile
        lin = TO_LINEAR[image]
        if flow is not None and p.shutter_s > 0:
            lin = _motion_blur(lin, flow)
        if p.lens_blur_px > 0:
            lin = cv2.GaussianBlur(lin, (0, 0), p.lens_blur_px)
        if p.vignetting > 0:
            lin = lin * _falloff(*lin.shape[:2], p.vignetting)
        lin *= np.exp(self.cast).astype(np.float32)
        if self.t is None:  # the first frame: a camera that has been running meets it converged
            self._meter(lin, t)
        gain = float(np.exp(self.log_gain)) if self.log_gain is not None else 1.0
        out = lin * (gain * np.exp(self.wb_log)).astype(np.float32)  # the controls when the frame was taken
        self._meter(lin, t)
        out = self._noise(out, gain)
        img = TO_DISPLAY[(np.clip(out, 0, 1) * (ENCODE_LEVELS - 1) + 0.5).astype(np.int32)]
        if p.jpeg_quality > 0:
            ok, buf = cv2.imencode(".jpg", img[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, p.jpeg_quality])
            img = cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1].copy()
        return img

    def _noise(self, signal: np.ndarray, gain: float) -> np.ndarray:
        """Shot noise (variance growing with signal and gain) and read noise (amplified by gain)."""
        p = self.profile
        if p.read_noise <= 0 and p.shot_noise <= 0:
            return signal
        var = np.maximum(signal, 0) * np.float32(p.shot_noise**2 * gain) + np.float32((p.read_noise * gain) ** 2)
        noise = self.rng.standard_normal(signal.shape, dtype=np.float32)
        noise *= np.sqrt(var, out=var)
        return signal + noise
