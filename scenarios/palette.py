"""Colours the reports and figures share: the truth classes low / medium / high as RGB (uint8)."""

from __future__ import annotations

import numpy as np

TRAV_RGB = np.array([[40, 170, 60], [235, 200, 40], [220, 40, 40]], np.uint8)
"""Green low, yellow medium, red high."""


def classes_rgb(cls: np.ndarray) -> np.ndarray:
    """Classes (0 low, 1 medium, 2 high, others none) as RGB (uint8): the truth's colours, white for none."""
    return np.where((cls < 3)[..., None], TRAV_RGB[np.minimum(cls, 2)], 255).astype(np.uint8)
