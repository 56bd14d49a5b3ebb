"""Colours the reports and figures share: the truth classes low / medium / high as RGB (uint8)."""

from __future__ import annotations

import numpy as np

TRAV_RGB = np.array([[40, 170, 60], [235, 200, 40], [220, 40, 40]], np.uint8)
"""Green low, yellow medium, red high."""
