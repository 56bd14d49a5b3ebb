"""Low-poly template meshes (unit size) for world objects, with per-vertex texture coordinates.

Each template is (vertices (V,3) float64, faces (F,3) int64 counter-clockwise seen from outside,
uv (V,2) in [0,1]). Objects are instances: a template scaled, rotated about z and translated.
"""

from __future__ import annotations

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray, np.ndarray]


def prism(sides: int, r_bottom: float = 1.0, r_top: float = 1.0, height: float = 1.0) -> Mesh:
    """A closed n-sided frustum standing on z=0; a cone when ``r_top`` is 0."""
    ring = _ring(sides)
    return _closed_band(np.column_stack([ring * r_bottom, np.zeros(sides)]),
                        np.column_stack([ring * r_top, np.full(sides, height)]), height, np.ones(sides), 1.0)


def _ring(sides: int) -> np.ndarray:
    """(sides, 2) unit circle points, counter-clockwise from +x."""
    a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    return np.stack([np.cos(a), np.sin(a)], 1)


def _closed_band(bottom: np.ndarray, top: np.ndarray, top_centre_z: float, top_v: np.ndarray,
                 top_centre_v: float) -> Mesh:
    """A closed mesh from a bottom and a top ring of n vertices each (n,3): the band between them, a bottom cap
    fanned from the origin and a top cap fanned from (0, 0, ``top_centre_z``); v runs 0 at the bottom to
    ``top_v`` (n,) at the top ring and ``top_centre_v`` at the top centre."""
    sides = len(bottom)
    verts = np.vstack([bottom, top, [[0, 0, 0], [0, 0, top_centre_z]]])
    i = np.arange(sides)
    j = (i + 1) % sides
    side = np.concatenate([np.stack([i, j, sides + j], 1), np.stack([i, sides + j, sides + i], 1)])
    cb, ct = 2 * sides, 2 * sides + 1
    caps = np.concatenate([np.stack([np.full(sides, cb), j, i], 1),
                           np.stack([np.full(sides, ct), sides + i, sides + j], 1)])
    uv = np.column_stack([np.concatenate([i / sides, i / sides, [0.5, 0.5]]),
                          np.concatenate([np.zeros(sides), top_v, [0.0, top_centre_v]])])
    return verts, np.concatenate([side, caps]).astype(np.int64), uv


def icosphere(subdivisions: int = 1) -> Mesh:
    """A unit sphere from a subdivided icosahedron, with spherical texture coordinates."""
    t = (1 + 5**0.5) / 2
    v = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                  [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
                  [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8],
                  [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    for _ in range(subdivisions):
        v, f = _subdivide(v, f)
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    uv = np.column_stack([0.5 + np.arctan2(v[:, 1], v[:, 0]) / (2 * np.pi), 0.5 + v[:, 2] / 2])
    return v, f, uv


def _subdivide(v: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split every triangle into four through its edge midpoints (shared midpoints merged)."""
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    uniq, inv = np.unique(edges, axis=0, return_inverse=True)
    mids = (v[uniq[:, 0]] + v[uniq[:, 1]]) / 2
    m = inv.reshape(3, -1).T + len(v)
    a, b, c = f.T
    ab, bc, ca = m.T
    nf = np.concatenate([np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1),
                         np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)])
    return np.vstack([v, mids]), nf


def instances(
    template: Mesh, scale: np.ndarray, yaw: np.ndarray, pos: np.ndarray, jitter: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Place N copies: vertices (N,V,3) and faces (N*F,3) indexing the flattened vertices.

    ``scale`` is (N,3) per-axis size, ``yaw`` (N,) radians, ``pos`` (N,3) metres; ``jitter`` (N,V) scales
    each vertex radially (rocks, bushes) so no two instances look the same.
    """
    v, f, _ = template
    local = v[None] * scale[:, None, :]
    if jitter is not None:
        local = local * jitter[..., None]
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    x = local[..., 0] * c - local[..., 1] * s
    y = local[..., 0] * s + local[..., 1] * c
    world = np.stack([x, y, local[..., 2]], -1) + pos[:, None, :]
    faces = (f[None] + (np.arange(len(pos)) * len(v))[:, None, None]).reshape(-1, 3)
    return world, faces


def tuft(sides: int = 6) -> Mesh:
    """A closed grass tuft of unit height: a narrow base flaring to a ragged crown of blade tips (alternately
    full and 0.7 high) around a dip, so it reads as blades rather than a cup."""
    ring = _ring(sides)
    tips = np.where(np.arange(sides) % 2 == 0, 1.0, 0.7)
    return _closed_band(np.column_stack([ring * 0.3, np.zeros(sides)]), np.column_stack([ring, tips]), 0.55, tips,
                        0.55)
