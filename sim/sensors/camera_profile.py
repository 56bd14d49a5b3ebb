"""Camera profiles as data: how the renderer draws the sun's shade and what the camera does to the light after
the lens (exposure and its lag, white balance, vignetting, lens softness, motion blur, sensor noise, JPEG).

A profile is a YAML file (``sim/cameras/atv.yaml``); a scenario or a command names a bundled one or a path.
``ideal`` is the renderer's framebuffer as it is: no shade, no camera. Loading is strict: an unknown key or a
wrong type is an error that names the file and the field.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

from sim.yaml_file import bundled_or_file, read_model_cached

CAMERA_DIR = Path(__file__).resolve().parent.parent / "cameras"
DEFAULT_PROFILE = "atv"


def _as_tuple(v: object) -> object:
    return tuple(v) if isinstance(v, list) else v


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


class ShadowSpec(_Strict):
    """The sun's shadow map: a square of ``2 * half_m`` metres centred ``ahead_m`` in front of the camera (the
    light follows the vehicle), ``map_px`` texels a side. Beyond the square nothing is shaded."""

    map_px: int = Field(ge=256, le=8192)
    half_m: float = Field(gt=1, le=1000)
    ahead_m: float = Field(ge=0, le=1000)


class ExposureSpec(_Strict):
    """Auto exposure: the gain that brings the centre-weighted mean of linear luminance to ``target`` follows
    the scene with time constant ``lag_s`` (simulated seconds), within ``ev_range`` stops of the render's."""

    target: float = Field(gt=0, lt=1)
    lag_s: float = Field(ge=0, le=60)
    ev_range: Annotated[tuple[float, float], BeforeValidator(_as_tuple)]

    @model_validator(mode="after")
    def _ordered(self) -> ExposureSpec:
        lo, hi = self.ev_range
        if not -10 <= lo <= hi <= 10:
            raise ValueError(f"ev_range: ({lo}, {hi}) must be ordered within [-10, 10] stops")
        return self


class WhiteBalanceSpec(_Strict):
    """Auto white balance (grey world, lagged by ``lag_s``) that corrects only ``strength`` of the cast it
    measures, from a start cast drawn per drive with ``cast_sigma`` (log gain per channel)."""

    strength: float = Field(ge=0, le=1)
    lag_s: float = Field(ge=0, le=60)
    cast_sigma: float = Field(ge=0, le=0.5)


class CameraProfile(_Strict):
    """One camera: the renderer's shade (None: none) and what happens after the lens (None: nothing)."""

    name: str = Field(min_length=1, max_length=100)
    description: str = Field("", max_length=1000)
    shadows: ShadowSpec | None
    exposure: ExposureSpec | None
    white_balance: WhiteBalanceSpec | None
    vignetting: float = Field(ge=0, le=1, description="light lost in the image's corners (0: none)")
    lens_blur_px: float = Field(ge=0, le=10, description="Gaussian sigma of the lens's softness, output pixels")
    shutter_s: float = Field(ge=0, le=0.1, description="exposure time: motion blur from the camera's motion")
    read_noise: float = Field(ge=0, le=0.2, description="sensor read noise, sigma in linear full-scale units")
    shot_noise: float = Field(ge=0, le=0.2, description="shot noise sigma at full scale and unit gain (grows "
                                                        "with the square root of signal and with gain)")
    jpeg_quality: int = Field(ge=0, le=100, description="JPEG quality the image is compressed at (0: none)")

    @property
    def processes(self) -> bool:
        """Whether anything happens to the image after the render."""
        return (self.exposure is not None or self.white_balance is not None or self.vignetting > 0
                or self.lens_blur_px > 0 or self.shutter_s > 0 or self.read_noise > 0 or self.shot_noise > 0
                or self.jpeg_quality > 0)


class CameraProfileError(ValueError):
    """A camera profile that cannot be used; the message names the file and the field."""


def bundled_profiles() -> list[str]:
    """Names of the camera profiles shipped in ``sim/cameras``."""
    return sorted(p.stem for p in CAMERA_DIR.glob("*.yaml"))


def profile_path(name_or_path: str) -> Path:
    """The file of a camera profile named by bundled name or path; CameraProfileError when there is none."""
    try:
        return bundled_or_file(str(name_or_path), CAMERA_DIR, "camera profile", bundled_profiles())
    except ValueError as exc:
        raise CameraProfileError(str(exc)) from None


def load_profile(name_or_path: str) -> CameraProfile:
    """A camera profile by bundled name (``atv``) or YAML path; CameraProfileError naming the file otherwise."""
    return read_model_cached(profile_path(name_or_path), CameraProfile, "camera profile", CameraProfileError)
