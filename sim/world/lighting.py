"""Light and weather as a timeline: the sun, the ambient light, the sky and the haze of a drive, changed by
scripted events (dusk falling, cloud coming over, fog rolling in) while the world stays the same.

A drive starts under its first biome's sky (``SkySpec``). Each ``LightEvent`` names a preset (a YAML file in
``sim/lighting``: a partial sky) and/or sky fields, and ramps from the light of its start time to that target
over ``ramp_s`` seconds; an event that starts while another still ramps starts from the light of that moment.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from sim.inputs import check_fields, check_number, show
from sim.world.biome import Biome, SkySpec
from sim.yaml_file import bundled_or_file, first_problem, read_mapping

LIGHTING_DIR = Path(__file__).resolve().parent.parent / "lighting"
SKY_FIELDS = tuple(SkySpec.model_fields)
"""What a preset or an event may set: the fields of a biome's ``sky``."""
BASE_PRESET = "base"
"""The preset that returns to the drive's starting light (its first biome's sky)."""
MAX_EVENTS = 256
MAX_RAMP_S = 3600.0


def bundled_presets() -> list[str]:
    """Names of the light presets in ``sim/lighting`` (and ``base``)."""
    return sorted([p.stem for p in LIGHTING_DIR.glob("*.yaml")] + [BASE_PRESET])


@lru_cache(maxsize=64)
def _read_preset(path: Path) -> dict[str, Any]:
    raw = read_mapping(path, "light preset", "sky")  # a YamlFileError is a ValueError
    raw.pop("description", None)
    check_fields(str(path), raw, SKY_FIELDS, ())
    return raw


def load_preset(name_or_path: str) -> dict[str, Any]:
    """A preset's sky fields by bundled name (``dusk``) or YAML path ({} for ``base``); ValueError naming
    the file and the field otherwise."""
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ValueError(f"preset: must be a preset name or a YAML path, got {show(name_or_path)}")
    if name_or_path == BASE_PRESET:
        return {}
    return dict(_read_preset(bundled_or_file(name_or_path, LIGHTING_DIR, "preset", bundled_presets()).resolve()))


@dataclass(frozen=True)
class LightEvent:
    """From ``at_s`` (simulated seconds), ramp over ``ramp_s`` seconds to the light that ``preset`` (a
    name, a path, ``base`` or None) and then ``sky`` (sky fields) make of the light at ``at_s``."""

    at_s: float
    ramp_s: float = 0.0
    preset: str | None = None
    sky: tuple[tuple[str, Any], ...] = ()
    """(field, value) pairs of the sky, colours as tuples (hashable, like every drive setting)."""

    def target(self, before: SkySpec, base: SkySpec) -> SkySpec:
        """The sky this event ramps to from ``before``; ``base`` is what preset ``base`` returns to."""
        start = base if self.preset == BASE_PRESET else before
        fields = {**(load_preset(self.preset) if self.preset else {}), **dict(self.sky)}
        try:
            return SkySpec.model_validate({**start.model_dump(), **_as_tuples(fields)})
        except ValidationError as exc:
            raise ValueError(f"the sky it makes at {self.at_s:g} s: {first_problem(exc)}") from None


def _as_tuples(fields: Mapping[str, Any]) -> dict[str, Any]:
    """Colours given as lists (from YAML) as the tuples the strict sky model takes."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}


def validate_light_spec(spec: Any, where: str = "light event") -> LightEvent:
    """A light event from a dict (``at_s``, optional ``ramp_s``, ``preset`` and sky fields), checked: a
    one-line ValueError naming ``where`` and the field otherwise."""
    if not isinstance(spec, Mapping):
        raise ValueError(f"{where}: must be a dict with at_s and a preset or sky fields, got {show(spec)}")
    check_fields(where, spec, ("at_s", "ramp_s", "preset", *SKY_FIELDS), ("at_s",))
    at = check_number(f"{where}.at_s", spec["at_s"], 0.0, unit="s")
    ramp = check_number(f"{where}.ramp_s", spec.get("ramp_s", 0.0), 0.0, MAX_RAMP_S, unit="s")
    preset = spec.get("preset")
    sky = tuple(_as_tuples({k: v for k, v in spec.items() if k in SKY_FIELDS}).items())
    if preset is None and not sky:
        raise ValueError(f"{where}: names neither a preset nor a sky field (fields: {', '.join(SKY_FIELDS)})")
    if preset is not None:
        try:
            load_preset(preset)
        except ValueError as exc:
            raise ValueError(f"{where}.{exc}") from None
    return LightEvent(at, ramp, preset, sky)


def _lerp(a: SkySpec, b: SkySpec, w: float) -> SkySpec:
    """The sky ``w`` of the way from ``a`` to ``b`` (every field linearly; w in [0, 1])."""
    if w >= 1.0:
        return b
    da, db = a.model_dump(), b.model_dump()
    mixed = {k: tuple(float(x) for x in (1 - w) * np.asarray(da[k], float) + w * np.asarray(db[k], float))
             if isinstance(da[k], tuple) else (1 - w) * da[k] + w * db[k] for k in da}
    return SkySpec.model_construct(**mixed)


MIN_SUN_ELEVATION_DEG = 0.5
"""The lowest sun a sequence draws (degrees): the sky's sun stays above the horizon."""


CLOUD_PRESET = "overcast"
"""The light a cloud cover of 1 gives (a preset laid over the sky); a cover c lies c of the way to it."""


def sequence_sky(biome: Biome, sequence: int) -> SkySpec:
    """The sky one recorded sequence of a biome starts under: its sun moved and its cloud cover drawn from the
    biome's ``sequences`` ranges by a generator seeded from the biome's name and the sequence, so a (biome,
    sequence) has its own light in every route that drives it. Zero ranges give the biome's sky itself."""
    sky, ranges = biome.sky, biome.sequences
    digest = hashlib.sha256(f"{biome.name}:{sequence}".encode()).hexdigest()
    rng = np.random.default_rng(int(digest[:8], 16))
    az = sky.sun_azimuth_deg + rng.uniform(*ranges.sun_azimuth_offset_deg)
    el = sky.sun_elevation_deg + rng.uniform(*ranges.sun_elevation_offset_deg)
    cloud = float(rng.uniform(*ranges.cloud_cover))
    if az == sky.sun_azimuth_deg and el == sky.sun_elevation_deg and cloud == 0.0:
        return sky
    moved = sky.model_copy(update={"sun_azimuth_deg": float(az if abs(az) <= 360 else az % 360),
                                   "sun_elevation_deg": float(np.clip(el, MIN_SUN_ELEVATION_DEG, 90.0))})
    return _lerp(moved, LightEvent(0.0, 0.0, CLOUD_PRESET).target(moved, moved), cloud) if cloud > 0 else moved


class LightSchedule:
    """The light of a drive at any simulated time: ``base`` changed by ``events`` in time order."""

    def __init__(self, base: SkySpec, events: tuple[LightEvent, ...] = ()) -> None:
        if len(events) > MAX_EVENTS:
            raise ValueError(f"light: at most {MAX_EVENTS} events, got {len(events)}")
        self.base = base
        order = sorted(range(len(events)), key=lambda i: events[i].at_s)
        self.events = tuple(events[i] for i in order)
        self._starts: list[SkySpec] = []
        self._targets: list[SkySpec] = []
        light = base
        for i, e in enumerate(self.events):
            nxt = self.events[i + 1].at_s if i + 1 < len(self.events) else np.inf
            self._starts.append(light)
            try:
                self._targets.append(e.target(light, base))
            except ValueError as exc:
                raise ValueError(f"light[{order[i]}]: {exc}") from None
            light = self._within(i, min(nxt, e.at_s + e.ramp_s))

    def _within(self, i: int, t: float) -> SkySpec:
        e = self.events[i]
        w = 1.0 if e.ramp_s == 0 else float(np.clip((t - e.at_s) / e.ramp_s, 0.0, 1.0))
        return _lerp(self._starts[i], self._targets[i], w)

    def at(self, t: float) -> SkySpec:
        """The sky at simulated time ``t`` (seconds)."""
        i = int(np.searchsorted([e.at_s for e in self.events], t, side="right")) - 1
        return self.base if i < 0 else self._within(i, t)

    @classmethod
    def from_specs(cls, base: SkySpec, specs: list[dict]) -> LightSchedule:
        """From event dicts (``validate_light_spec``), each a ValueError naming ``light[i]`` when bad."""
        if not isinstance(specs, list | tuple):
            raise ValueError(f"light: must be a list of light events, got {type(specs).__name__} {show(specs)}")
        return cls(base, tuple(validate_light_spec(s, f"light[{i}]") for i, s in enumerate(specs)))
