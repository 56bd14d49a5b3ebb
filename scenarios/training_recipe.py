"""Training recipes: how the online heads are trained (steps, frames per step, decoder stages) as a file a
scenario names (``training: {recipe: lean}``), bundled in ``scenarios/recipes`` or at a path. A recipe holds
only what it changes from the schema's defaults (the paper's recipe, ``paper``, changes nothing); a scenario's
own ``training`` fields override its recipe's."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from sim.yaml_file import bundled_or_file, read_model_cached

RECIPE_DIR = Path(__file__).parent / "recipes"


class TrainingRecipe(BaseModel):
    """A named set of ``training`` fields and why they were chosen (the fields are checked as the scenario's
    ``training`` mapping is: ``scenarios.schema.Training``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    name: str = Field(min_length=1, max_length=100)
    description: str = Field("", max_length=10_000)
    training: dict[str, Any] = {}


def bundled_recipes() -> list[str]:
    return sorted(p.stem for p in RECIPE_DIR.glob("*.yaml"))


def load_recipe(name_or_path: str) -> tuple[TrainingRecipe, Path]:
    """A bundled recipe by name (``lean``) or a recipe YAML path, with its file; ValueError naming it otherwise."""
    path = bundled_or_file(name_or_path, RECIPE_DIR, "training recipe", bundled_recipes())
    recipe = read_model_cached(path, TrainingRecipe, "training recipe", ValueError)
    if "recipe" in recipe.training:
        raise ValueError(f"{path}: training.recipe: a recipe cannot name another recipe")
    return recipe, path
