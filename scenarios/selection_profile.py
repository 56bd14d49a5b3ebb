"""Selection profiles: model selection's thresholds as a file a scenario names (``selection: {profile:
lite0-sim}``), bundled in ``scenarios/selection`` or at a path; ``alter-sim calibrate`` writes them."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sim.yaml_file import bundled_or_file, first_problem, read_mapping

PROFILE_DIR = Path(__file__).parent / "selection"


class SelectionProfile(BaseModel):
    """The thresholds (cosine distances) and how they were chosen."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    name: str = Field(min_length=1, max_length=100)
    cd_new: float = Field(gt=0, le=1)
    cd_lidar: float = Field(gt=0, le=1)
    encoder: str = Field("", max_length=1000)
    input: list[int] | None = Field(None, min_length=2, max_length=2)
    """The model input (width, height, pixels) the distances were measured at; None: not stated."""
    rule: str = Field("", max_length=10_000)
    measured: dict[str, Any] = {}
    logs: dict[str, list[str]] = {}


def bundled_profiles() -> list[str]:
    return sorted(p.stem for p in PROFILE_DIR.glob("*.yaml"))


def load_profile(name_or_path: str) -> SelectionProfile:
    """A bundled profile by name (``paper``) or a profile YAML path; ValueError naming the file otherwise."""
    path = bundled_or_file(name_or_path, PROFILE_DIR, "selection profile", bundled_profiles())
    stat = path.stat()
    return _read(path.resolve(), stat.st_mtime_ns, stat.st_size)


@lru_cache(maxsize=64)
def _read(path: Path, mtime_ns: int, size: int) -> SelectionProfile:
    """A profile file, validated (cached while the file is unchanged: a scenario reads its profile twice)."""
    raw = read_mapping(path, "selection profile", "profile")  # a YamlFileError is a ValueError
    try:
        return SelectionProfile.model_validate(raw)
    except ValidationError as exc:
        raise ValueError(f"{path}: {first_problem(exc)}") from None
