"""Vectorised procedural noise (value-noise fBm) on arbitrary sample points.

All noise is drawn from lattices made by a seeded ``numpy.random.Generator``, so a world is a pure
function of its seed. Coordinates are in metres; ``wavelength_m`` is the lattice spacing of the first
octave.
"""

from __future__ import annotations

import numpy as np


class ValueNoise2D:
    """Smooth 2-D value noise on a periodic random lattice, evaluated by bicubic-smoothstep blending."""

    def __init__(self, rng: np.random.Generator, period: int = 256) -> None:
        self.period = period
        self.lattice = rng.random((period, period)).astype(np.float32) * 2.0 - 1.0

    def sample(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Noise in [-1, 1] at lattice coordinates (x, y); any shape, float arrays."""
        x0 = np.floor(x)
        y0 = np.floor(y)
        fx = (x - x0).astype(np.float32)
        fy = (y - y0).astype(np.float32)
        ix = x0.astype(np.int64) % self.period
        iy = y0.astype(np.int64) % self.period
        jx = (ix + 1) % self.period
        jy = (iy + 1) % self.period
        sx = fx * fx * (3.0 - 2.0 * fx)
        sy = fy * fy * (3.0 - 2.0 * fy)
        lat = self.lattice
        top = lat[iy, ix] * (1 - sx) + lat[iy, jx] * sx
        bot = lat[jy, ix] * (1 - sx) + lat[jy, jx] * sx
        return top * (1 - sy) + bot * sy


def fbm(
    rng: np.random.Generator,
    x: np.ndarray,
    y: np.ndarray,
    wavelength_m: float,
    octaves: int = 4,
    persistence: float = 0.5,
) -> np.ndarray:
    """Fractal sum of value noise at world points (metres); result roughly in [-1, 1]."""
    total = np.zeros(np.broadcast(x, y).shape, np.float32)
    amp, norm, freq = 1.0, 0.0, 1.0 / wavelength_m
    for _ in range(octaves):
        layer = ValueNoise2D(rng)
        off = rng.random(2) * layer.period
        total += amp * layer.sample(x * freq + off[0], y * freq + off[1])
        norm += amp
        amp *= persistence
        freq *= 2.0
    return total / norm


def tileable_detail(rng: np.random.Generator, size: int, octaves: int = 5, first_cells: int = 16) -> np.ndarray:
    """A seamless (periodic) detail texture of shape (size, size) in [-1, 1], for texel-scale grain.

    Octave k has ``first_cells * 2**k`` lattice cells across the texture (capped at one per texel).
    """
    total = np.zeros((size, size), np.float32)
    amp, norm = 1.0, 0.0
    for o in range(octaves):
        cells = min(first_cells * 2**o, size)
        lat = rng.random((cells, cells)).astype(np.float32) * 2 - 1
        coords = np.arange(size, dtype=np.float32) * cells / size
        i0 = np.floor(coords).astype(np.int64)
        f = coords - i0
        s = f * f * (3 - 2 * f)
        i1 = (i0 + 1) % cells
        rows = lat[i0][:, i0] * (1 - s)[None, :] + lat[i0][:, i1] * s[None, :]
        rows2 = lat[i1][:, i0] * (1 - s)[None, :] + lat[i1][:, i1] * s[None, :]
        total += amp * (rows * (1 - s)[:, None] + rows2 * s[:, None])
        norm += amp
        amp *= 0.85
    return total / norm
