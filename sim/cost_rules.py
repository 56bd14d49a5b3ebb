"""The traversability rules of truth, shared by the camera's truth and the vehicle's contact cost: a
continuous cost per surface hit from its class, object height and slope, and the paper's classes cut from it:

====================  ===========================  ===========  ===============================
surface               condition                    class        cost (0..10)
====================  ===========================  ===========  ===============================
sky / own vehicle     no hit / hits the body box   ignore       NaN
trail                 slope < 15 deg               low          0.5 + 1.5 * slope / 15
trail, grass          15 <= slope <= 35 deg        medium       4 + 3 * (slope - 15) / 20
grass / tall grass    slope < 15 deg               medium       4.5 / 6.0
bush, rock, log       object height < 1 m          medium       4 + 3 * height
anything              object height >= 1 m         high         10
terrain               slope > 35 deg               high         10
tree                  always (taller than 1 m)     high         10
====================  ===========================  ===========  ===============================

Classes are cut from the cost as low < 2.5 <= medium < 7.5 <= high, so cost and class always agree.
"""

from __future__ import annotations

import numpy as np

from sim.world.classes import Surface, Traversability

HIGH_OBJECT_M = 1.0
STEEP_DEG = 35.0
SLOPED_DEG = 15.0


def cost_from_attributes(surface: np.ndarray, height: np.ndarray, slope: np.ndarray) -> np.ndarray:
    """The table above: continuous cost per hit from its surface, object height (m) and slope (deg)."""
    cost = np.full(surface.shape, np.nan, np.float32)
    sloped = 4.0 + 3.0 * np.clip((slope - SLOPED_DEG) / (STEEP_DEG - SLOPED_DEG), 0, 1)
    trail = np.where(slope < SLOPED_DEG, 0.5 + 1.5 * slope / SLOPED_DEG, sloped)
    cost = np.where(surface == Surface.TRAIL, trail, cost)
    cost = np.where(surface == Surface.GRASS, np.maximum(4.5, sloped), cost)
    cost = np.where(surface == Surface.TALL_GRASS, np.maximum(6.0, sloped), cost)
    ground = np.isin(surface, (Surface.TRAIL, Surface.GRASS, Surface.TALL_GRASS))
    cost = np.where(ground & (slope > STEEP_DEG), 10.0, cost)
    obj = np.isin(surface, (Surface.BUSH, Surface.ROCK, Surface.LOG, Surface.TREE))
    cost = np.where(obj, np.where(height >= HIGH_OBJECT_M, 10.0, 4.0 + 3.0 * height), cost)
    cost = np.where(surface == Surface.TREE, 10.0, cost)
    return cost.astype(np.float32)


def classes_from_cost(cost: np.ndarray) -> np.ndarray:
    """low < 2.5 <= medium < 7.5 <= high; NaN -> ignore."""
    cls = np.full(cost.shape, Traversability.IGNORE, np.uint8)
    cls[cost < 2.5] = Traversability.LOW
    cls[(cost >= 2.5) & (cost < 7.5)] = Traversability.MEDIUM
    cls[cost >= 7.5] = Traversability.HIGH
    return cls
