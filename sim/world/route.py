"""A route (biome segments with lengths) and the trail that runs through it.

The trail is a smooth curve parametrised by arc length s (metres), sampled every ``ds`` metres. Its heading
wanders by fBm with a hard curvature bound so an ATV can hold 10+ m/s on it; its width varies smoothly
within 2.5-4 m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim.noise import fbm
from sim.world.limits import WorldSizeError, check_route_length


@dataclass(frozen=True)
class Segment:
    """One stretch of the route: a biome (bundled name or YAML path) for ``length_m`` metres of trail, as
    recorded sequence ``sequence`` of it (which sets its season and wetness, and the light a drive starting
    there has)."""

    biome: str
    length_m: float
    sequence: int = 1


@dataclass(frozen=True)
class RouteSpec:
    """The route and the trail's geometry limits."""

    segments: tuple[Segment, ...] = (Segment("forest", 800.0), Segment("hill", 800.0))
    min_width_m: float = 2.5
    max_width_m: float = 4.0
    max_curvature_per_m: float = 1.0 / 45.0
    transition_m: float = 40.0
    """Length over which one biome blends into the next (metres)."""
    lead_in_m: float = 40.0
    """Straight trail before the route's first metre, so the ATV starts aligned."""

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError("route: at least one segment is needed")
        for i, seg in enumerate(self.segments):
            if not np.isfinite(seg.length_m) or seg.length_m <= 0:
                raise WorldSizeError(f"route.segments[{i}].length_m: must be a positive finite number of metres, "
                                     f"got {seg.length_m}")
        check_route_length(seg.length_m for seg in self.segments)

    @property
    def length_m(self) -> float:
        return float(sum(s.length_m for s in self.segments))

    def segment_index_at(self, s_m: float) -> int:
        """Index of the segment that route position ``s_m`` (metres) lies in (the last beyond the end)."""
        ends = np.cumsum([seg.length_m for seg in self.segments])
        return int(min(np.searchsorted(ends, s_m, side="right"), len(self.segments) - 1))


def drive_route(biome: str, seconds: float, speed_mps: float = 12.0, margin: float = 1.3) -> RouteSpec:
    """A one-biome route (bundled name or YAML path) long enough to drive ``seconds`` at ``speed_mps``
    (``margin`` times that distance plus 100 m, and at least 300 m)."""
    from sim.world.biome import load_biome

    load_biome(biome)  # fail early, naming the bad biome or field
    return RouteSpec(segments=(Segment(biome, max(300.0, speed_mps * seconds * margin + 100.0)),))


@dataclass(frozen=True)
class Trail:
    """Centreline samples of the trail: position (N,2), heading (N,) rad, curvature (N,) 1/m, width (N,) m."""

    s: np.ndarray
    xy: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    width: np.ndarray
    biome_weights: np.ndarray
    """(N, B) blend weights of the route's distinct biomes along the trail."""
    biome_names: tuple[str, ...] = field(default=())

    @property
    def ds(self) -> float:
        return float(self.s[1] - self.s[0])

    def index_at(self, s: np.ndarray | float) -> np.ndarray:
        """Nearest sample index for arc length(s) s (metres), clipped to the trail."""
        return np.clip(np.rint((np.asarray(s) - self.s[0]) / self.ds), 0, len(self.s) - 1).astype(np.int64)


def _biome_weights(route: RouteSpec, s: np.ndarray, names: tuple[str, ...]) -> np.ndarray:
    """Per-sample blend weights: 1 inside a segment, a smooth ramp over ``transition_m`` at each boundary."""
    ends = np.cumsum([seg.length_m for seg in route.segments])
    starts = ends - [seg.length_m for seg in route.segments]
    half = route.transition_m / 2
    w = np.zeros((len(s), len(names)), np.float64)
    for i, seg in enumerate(route.segments):
        lo = -np.inf if i == 0 else starts[i]
        hi = np.inf if i == len(route.segments) - 1 else ends[i]
        rise = np.clip((s - (lo - half)) / route.transition_m, 0, 1) if np.isfinite(lo) else 1.0
        fall = np.clip(((hi + half) - s) / route.transition_m, 0, 1) if np.isfinite(hi) else 1.0
        ramp = np.minimum(rise, fall)
        w[:, names.index(seg.biome)] += ramp * ramp * (3 - 2 * ramp)
    return w / np.maximum(w.sum(axis=1, keepdims=True), 1e-9)


def build_trail(route: RouteSpec, rng: np.random.Generator, ds: float = 0.5) -> Trail:
    """Lay the trail: s in [-lead_in, length + 60 m run-out], starting at the origin heading +x."""
    s = np.arange(-route.lead_in_m, route.length_m + 60.0 + ds, ds)
    wander = fbm(rng, s, np.zeros_like(s), wavelength_m=220.0, octaves=3)
    wander -= wander[s <= 0].mean() if np.any(s <= 0) else 0.0
    kappa = np.gradient(wander, ds)
    scale = route.max_curvature_per_m / max(np.abs(kappa).max(), 1e-12)
    ramp = np.clip(s / 40.0, 0, 1)
    kappa = kappa * scale * ramp
    heading = np.cumsum(kappa) * ds
    heading -= heading[np.searchsorted(s, 0.0)]
    xy = np.stack([np.cumsum(np.cos(heading)), np.cumsum(np.sin(heading))], axis=1) * ds
    xy -= xy[np.searchsorted(s, 0.0)]
    wnoise = fbm(rng, s, np.full_like(s, 7.0), wavelength_m=120.0, octaves=2) * 0.5 + 0.5
    width = route.min_width_m + (route.max_width_m - route.min_width_m) * np.clip(wnoise, 0, 1)
    names = tuple(dict.fromkeys(seg.biome for seg in route.segments))
    return Trail(s, xy, heading, kappa, width, _biome_weights(route, s, names), names)

