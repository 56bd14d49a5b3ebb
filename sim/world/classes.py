"""Semantic surface classes carried by every world triangle, and the traversability classes of truth."""

from __future__ import annotations

from enum import IntEnum


class Surface(IntEnum):
    """What a triangle (or a camera pixel) is made of."""

    TRAIL = 0
    GRASS = 1
    TALL_GRASS = 2
    BUSH = 3
    TREE = 4
    ROCK = 5
    LOG = 6
    SKY = 7
    VEHICLE = 8


class Traversability(IntEnum):
    """The paper's three cost classes (low < 2.5 <= medium < 7.5 <= high) plus pixels never scored."""

    LOW = 0
    MEDIUM = 1
    HIGH = 2
    IGNORE = 255


GROUND_SURFACES = (Surface.TRAIL, Surface.GRASS, Surface.TALL_GRASS)
OBJECT_SURFACES = (Surface.BUSH, Surface.TREE, Surface.ROCK, Surface.LOG)
