"""The model's shape as settings, without torch or OpenCV loaded (a scenario is validated against them before
any heavy import): the input crop the encoder sees and the decoder's stage widths."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_WIDTHS = (96, 64, 32, 16)
"""Channels after the decoder's stride-16, 8, 4 and 2 stages; fewer entries drop the finest stages."""


@dataclass(frozen=True)
class ModelInput:
    """The model sees the top ``top_fraction`` of the image resized to ``width`` x ``height`` pixels (the
    paper: the top half of 512x384). The cropped height and the width must be multiples of 32."""

    width: int = 512
    height: int = 384
    top_fraction: float = 0.5

    def __post_init__(self) -> None:
        if self.width % 32 or self.rows % 32 or self.rows <= 0:
            raise ValueError(f"model input {self.width}x{self.rows} (top {self.top_fraction:.2f} of "
                             f"{self.width}x{self.height}) must be a positive multiple of 32 both ways")

    @property
    def rows(self) -> int:
        return int(round(self.height * self.top_fraction))

    def crop(self, image: np.ndarray) -> np.ndarray:
        """(H,W,3) uint8 image -> (rows, width, 3) model input."""
        if image.shape[:2] != (self.height, self.width):
            import cv2  # here, so that validating a scenario loads neither OpenCV nor torch

            image = cv2.resize(image, (self.width, self.height), interpolation=cv2.INTER_AREA)
        return image[: self.rows]

    def to_model(self, label: np.ndarray) -> np.ndarray:
        """A label or prediction at the image's top-part resolution -> the model's (nearest, keeps NaN)."""
        if label.shape == (self.rows, self.width):
            return label
        import cv2

        return cv2.resize(label, (self.width, self.rows), interpolation=cv2.INTER_NEAREST)

    def to_image(self, cost: np.ndarray, rows: int, width: int) -> np.ndarray:
        """A model-resolution cost map -> the image's top-part resolution (bilinear)."""
        if cost.shape == (rows, width):
            return cost
        import cv2

        return cv2.resize(cost, (width, rows), interpolation=cv2.INTER_LINEAR)
