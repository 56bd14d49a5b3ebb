"""Selection profiles: model selection's thresholds as a file a scenario names (``selection: {profile:
lite0-sim}``), bundled in ``scenarios/selection`` or at a path; ``alter-sim calibrate`` writes them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from sim.yaml_file import YamlFileError, first_problem, read_yaml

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
    path = PROFILE_DIR / f"{name_or_path}.yaml"
    if not path.is_file():
        path = Path(name_or_path)
        if "\0" in name_or_path or not path.is_file():
            raise ValueError(f"profile {name_or_path!r}: neither a bundled selection profile "
                             f"({', '.join(bundled_profiles())}) nor a file")
    try:
        raw = read_yaml(path, "selection profile")
    except YamlFileError as exc:
        raise ValueError(str(exc)) from None
    if not isinstance(raw, dict):
        raise ValueError(f"{path}: expected a mapping of profile fields, got {type(raw).__name__}")
    try:
        return SelectionProfile.model_validate(raw)
    except ValidationError as exc:
        raise ValueError(f"{path}: {first_problem(exc)}") from None
