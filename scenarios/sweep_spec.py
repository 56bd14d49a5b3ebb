"""Sweep files: a sweep is data, scenarios (catalog names or files) times seeds times the combinations of
parameter values laid over their fields. Validated like a scenario file: every problem is one line naming the
file, the field and what is wrong (``SweepError``), and every run's scenario is validated before any runs."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from scenarios.schema import Scenario, ScenarioError, Strict, load_scenario, merged, resolve_scenario_path
from sim.yaml_file import YamlFileError, read_budget, read_mapping, read_model

SWEEPS = Path(__file__).resolve().parent / "sweeps"
"""The bundled sweeps (``scenarios/sweeps/NAME.yaml``, shipped with the package)."""
MAX_RUNS = 10_000
PATH_PART = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*|\d+)$")


class SweepError(ValueError):
    """A sweep file that cannot be run; the message names the file, the field and the problem."""


class Robustness(Strict):
    """Score the sweep as a corruption benchmark (``scenarios/robustness.py``): which parameters name the
    fault kind and the severity, the metric, and the method the corruption error is relative to."""

    kind: str = Field(min_length=1, max_length=200)
    severity: str = Field(min_length=1, max_length=200)
    metric: Literal["miou_h", "miou_10"] = "miou_h"
    relative_to: str = Field("lidar_only", min_length=1, max_length=100)
    levels: dict[str, float] = Field(default_factory=dict, max_length=20)
    """Names of the severities (e.g. light: 0.33), for the tables; a severity without a name is shown as its value."""
    windows: dict[Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]{1,40}$")], Annotated[int, Field(ge=0, le=999)]] = \
        Field(default_factory=dict, max_length=8)
    """Score each named evaluation window of the runs apart (e.g. during: 0, after: 1: a fault's window and the
    drive after it); none: the whole evaluation."""


class SweepSpec(Strict):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=100)
    description: str = Field("", max_length=10_000)
    scenarios: list[str] = Field(min_length=1, max_length=1000)
    seeds: int | list[int] = 1
    """How many seeds (0 .. N-1), or which."""
    seeds_of: dict[str, Annotated[int, Field(ge=1, le=1000)]] = Field(default_factory=dict, max_length=1000)
    """Another seed count (1-1000) for the named scenarios (file stems)."""
    set: dict[str, Any] = Field(default_factory=dict)
    """Fields laid over every run's scenario before the parameters (mappings merged key by key)."""
    parameters: dict[str, list[Any]] = Field(default_factory=dict, max_length=8)
    """Dotted field paths (a number indexes a list: ``faults.0.severity``) and their values: every combination
    is a run of each scenario and seed."""
    reference: dict[str, Any] | None = None
    """Fields of one more run per scenario and seed, outside the grid (e.g. the clean drive, ``faults: []``)."""
    cpus_per_run: int = Field(1, ge=1, le=64)
    """CPUs each run requests (and torch threads it uses): the same on every backend, so their sums agree."""
    robustness: Robustness | None = None

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: int | list[int]) -> int | list[int]:
        if isinstance(v, int) and not 1 <= v <= 1000:
            raise ValueError(f"a count from 1 to 1000, got {v}")
        if isinstance(v, list) and (not v or len(set(v)) != len(v) or min(v) < 0):
            raise ValueError("a list of distinct seeds, at least one, none negative")
        return v

    @field_validator("parameters")
    @classmethod
    def _paths(cls, v: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for path, values in v.items():
            parts = path.split(".")
            if not all(PATH_PART.match(p) for p in parts) or parts[0].isdigit():
                raise ValueError(f"{path!r}: not a dotted field path (e.g. selection.cd_new, faults.0.severity)")
            if parts[0] in ("seed", "name"):
                raise ValueError(f"{path!r}: the sweep sets {parts[0]} itself")
            if not values:
                raise ValueError(f"{path}: no values")
            if len({json.dumps(x, sort_keys=True) for x in values}) != len(values):
                raise ValueError(f"{path}: a value is listed twice")
            if len({_label(x) for x in values}) != len(values):
                raise ValueError(f"{path}: two values would name the same run directory (e.g. null and 'null')")
        return v

    @model_validator(mode="after")
    def _robustness_names_parameters(self) -> SweepSpec:
        r = self.robustness
        if r is not None:
            for what in ("kind", "severity"):
                if getattr(r, what) not in self.parameters:
                    raise ValueError(f"robustness.{what}: {getattr(r, what)!r} is not one of the parameters")
            if self.reference is None:
                raise ValueError("robustness: needs a reference run (the clean drive each fault is scored against)")
        return self

    def seed_list(self, stem: str) -> list[int]:
        if stem in self.seeds_of:
            return list(range(self.seeds_of[stem]))
        return list(range(self.seeds)) if isinstance(self.seeds, int) else list(self.seeds)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: the scenario (as named), seed, the fields laid over it, and its directory name."""

    scenario: str
    seed: int
    values: tuple[tuple[str, Any], ...]
    """The parameter values of this run, in the sweep's order (empty for the reference and a gridless sweep)."""
    overrides: dict
    run_id: str
    reference: bool = False

    @property
    def stem(self) -> str:
        return Path(self.scenario).stem

    @property
    def variant(self) -> str:
        """The run's place in the grid, without the seed: what its seeds are averaged over."""
        return self.run_id.rsplit("-seed", 1)[0]


def _label(value: Any) -> str:
    """A value as it appears in a run's directory name: itself when short and plain, else a hash of it."""
    if value is None:
        return "null"
    if isinstance(value, bool | int | float | str) and re.fullmatch(r"[A-Za-z0-9_.+-]{1,40}", str(value)):
        return str(value)
    return "h" + hashlib.sha256(json.dumps(value, sort_keys=True).encode()).hexdigest()[:8]


def run_id(stem: str, seed: int, values: tuple[tuple[str, Any], ...], reference: bool = False) -> str:
    """``STEM-seedS`` (a gridless sweep, as ``alter-sim tables`` names its runs), ``STEM__reference-seedS``, or
    ``STEM__PATH=VALUE_PATH=VALUE-seedS`` (a value that is not a short plain word by its hash)."""
    tag = "__reference" if reference else ("__" + "_".join(f"{p}={_label(v)}" for p, v in values) if values else "")
    return f"{stem}{tag}-seed{seed}"


def set_path(raw: dict, path: str, value: Any, where: str) -> None:
    """Set the dotted ``path`` of ``raw`` (numbers index lists) to ``value``; SweepError naming ``where`` if the
    path leads nowhere (a list too short, a scalar on the way)."""
    parts = path.split(".")
    node: Any = raw
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise SweepError(f"{where}: {path}: {'.'.join(parts[:i]) or 'the scenario'} has no item {part} "
                                 f"(it holds {len(node)})")
            key: Any = int(part)
        elif isinstance(node, dict):
            key = part
            if not last and key not in node:
                node[key] = {}
        else:
            raise SweepError(f"{where}: {path}: {'.'.join(parts[:i])} is a value, not a mapping or a list")
        if last:
            node[key] = copy.deepcopy(value)
        else:
            node = node[key]


def load_sweep(path_or_name: str | Path) -> SweepSpec:
    """A sweep file (a path, or a name in ``scenarios/sweeps/``), validated; raises SweepError."""
    return read_model(resolve_sweep_path(path_or_name), SweepSpec, "sweep", SweepError)


def resolve_sweep_path(path_or_name: str | Path) -> Path:
    p = Path(path_or_name)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise SweepError(f"{p}: no such sweep file")
        return p
    bundled = SWEEPS / f"{path_or_name}.yaml"
    if not bundled.is_file():
        names = ", ".join(sorted(q.stem for q in SWEEPS.glob("*.yaml"))) or "none"
        raise SweepError(f"{path_or_name}: no such sweep file (bundled: {names})")
    return bundled


def expand(spec: SweepSpec, origin: str) -> list[RunSpec]:
    """Every run of the sweep, each scenario validated with its fields laid over (seed by seed, so a stopped
    sweep has every scenario at about the same number of seeds); SweepError naming the run that fails."""
    stems = [Path(s).stem for s in spec.scenarios]
    twice = sorted({s for s in stems if stems.count(s) > 1})
    if twice:
        raise SweepError(f"{origin}: scenarios: two scenarios share the name {twice[0]} (their runs would share "
                         f"directories)")
    unknown = sorted(set(spec.seeds_of) - set(stems))
    if unknown:
        raise SweepError(f"{origin}: seeds_of: {unknown[0]} is not one of the scenarios")
    per_seed = math.prod(len(v) for v in spec.parameters.values()) + (spec.reference is not None)
    total = sum(len(spec.seed_list(s)) for s in stems) * per_seed  # counted from the lists' lengths, built after
    if total > MAX_RUNS:
        raise SweepError(f"{origin}: {total} runs; at most {MAX_RUNS} (split the sweep)")
    grid = list(itertools.product(*spec.parameters.values()))
    runs: list[RunSpec] = []
    seeds = sorted({x for s in stems for x in spec.seed_list(s)})
    with read_budget():
        raws = {name: _raw(name, origin) for name in spec.scenarios}
    windows = 1 + max(spec.robustness.windows.values()) if spec.robustness and spec.robustness.windows else 0
    for seed in seeds:
        for name in spec.scenarios:
            if seed not in spec.seed_list(Path(name).stem):
                continue
            base = merged(raws[name], spec.set)
            if spec.reference is not None:
                runs.append(_run(name, seed, (), merged(base, spec.reference), origin, True, windows))
            for combo in grid:
                values = tuple(zip(spec.parameters, combo, strict=True))
                raw = copy.deepcopy(base)
                for p, v in values:
                    set_path(raw, p, v, f"{origin}: {name}")
                runs.append(_run(name, seed, values, raw, origin, windows=windows))
    return runs


def _raw(name: str, origin: str) -> dict:
    path = resolve_scenario_path(name)
    try:
        load_scenario(path)  # the file itself, and the scenarios it pretrains on, are valid
        return read_mapping(path, "scenario", "scenario")
    except (ScenarioError, YamlFileError) as exc:
        raise SweepError(f"{origin}: scenarios: {exc}") from None


def _run(name: str, seed: int, values: tuple, raw: dict, origin: str, reference: bool = False,
         windows: int = 0) -> RunSpec:
    """One run, its scenario validated (with at least ``windows`` evaluation windows)."""
    overrides = {k: v for k, v in raw.items() if k != "seed"}
    rid = run_id(Path(name).stem, seed, values, reference)
    said = ", ".join(f"{p}={v}" for p, v in values) or ("the reference" if reference else "the fields set")
    try:
        sc = load_scenario(name, seed=seed, overrides=overrides)
    except ScenarioError as exc:
        raise SweepError(f"{origin}: run {rid} ({said}): {exc}") from None
    if len(sc.evaluation) < windows:
        raise SweepError(f"{origin}: run {rid} ({said}): robustness.windows: names evaluation window {windows - 1}, "
                         f"but the scenario has {len(sc.evaluation)}")
    return RunSpec(name, seed, values, overrides, rid, reference)


def load_run(run: RunSpec) -> Scenario:
    """The validated scenario of one run."""
    return load_scenario(run.scenario, seed=run.seed, overrides=run.overrides)
