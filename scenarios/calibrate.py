"""``alter-sim calibrate``: model selection's thresholds for this encoder, measured on sensor logs grouped by
environment (``alter/selection_calibration.py`` holds the rule), written as a selection profile that a
scenario names (``selection: {profile: lite0-sim}``). Degenerate views (a black frame, mud, glare at full
severity) are made from the logs' own images with the simulator's camera faults."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import torch
import yaml

from alter.log import LogError, SensorLog
from alter.model.frame_cache import FrameCache
from alter.selection_calibration import Calibration, calibrate
from sim.faults.schedule import make_fault
from sim.output_dir import YAML_HEADER

DEGENERATE = ("camera_dropout", "mud", "glare")
"""The camera faults whose frames should go to the LiDAR view, at severity 1."""
PROFILE_HEADER = f"{YAML_HEADER} calibrate"


def environment_of(spec: str) -> tuple[str, Path]:
    """``NAME=PATH`` or ``PATH``: the environment a log belongs to (by default its recorded biome and light,
    else its directory's name) and the log's path."""
    name, sep, path = spec.partition("=")
    if sep and name and "/" not in name:
        return name, Path(path)
    path = Path(spec)
    try:
        source = SensorLog(path).meta.get("source", {})
    except LogError:
        source = {}
    biome = source.get("biome") if isinstance(source, dict) else None
    if not isinstance(biome, str):
        return path.name, path
    light = source.get("light")
    return (Path(biome).stem + (f"+{light}" if isinstance(light, str) else "")), path


def embed_log(log: SensorLog, cache: FrameCache, every: int, seed: int,
              tick: Callable[[], None] = lambda: None) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """(N,1280) embeddings of every ``every``-th image and of its degenerate views, kind by kind."""
    rng = np.random.default_rng(seed)
    faults = {k: make_fault(k, 0.0, 1.0, 1.0) for k in DEGENERATE}
    clean, bad = [], {k: [] for k in DEGENERATE}
    for i in range(0, len(log.camera["t"]), every):
        frame = log.image(i)
        clean.append(cache.encode(frame).embedding)
        for kind, fault in faults.items():
            bad[kind].append(cache.encode(dataclasses.replace(frame, image=fault.corrupt(frame.image, rng))).embedding)
        tick()
    return torch.stack(clean), {k: torch.stack(v) for k, v in bad.items()}


def run_calibration(specs: list[str], cache: FrameCache, every: int = 1, seed: int = 0,
                    progress: Callable[[str, int, int], None] = lambda name, done, total: None
                    ) -> tuple[Calibration, dict[str, list[str]]]:
    """Calibrate on the logs ``specs`` (``[NAME=]PATH``); also returns which logs made each environment."""
    groups: dict[str, list[Path]] = {}
    for spec in specs:
        name, path = environment_of(spec)
        groups.setdefault(name, []).append(path)
    logs = {name: [SensorLog(p) for p in paths] for name, paths in groups.items()}
    for group in logs.values():
        for log in group:
            log.check_files(("images",))
    envs: dict[str, list[torch.Tensor]] = {}
    degenerate: dict[str, list[torch.Tensor]] = {k: [] for k in DEGENERATE}
    total = sum(len(range(0, len(g.camera["t"]), every)) for group in logs.values() for g in group)
    done = [0]
    for name, group in logs.items():
        for log in group:
            tick = partial(_tick, done, progress, name, total)
            clean, bad = embed_log(log, cache, every, seed + sum(len(v) for v in envs.values()), tick)
            envs.setdefault(name, []).append(clean)
            for kind, e in bad.items():
                degenerate[kind].append(e)
    return calibrate(envs, degenerate), {k: [str(p) for p in v] for k, v in groups.items()}


def _tick(done: list[int], progress: Callable[[str, int, int], None], name: str, total: int) -> None:
    done[0] += 1
    progress(name, done[0], total)


def profile_text(name: str, cal: Calibration, logs: dict[str, list[str]], encoder: str,
                 input_size: tuple[int, int]) -> str:
    """The selection profile file: the thresholds, how they were chosen and what they were read from."""
    doc = {"name": name, "cd_new": cal.cd_new, "cd_lidar": cal.cd_lidar, "encoder": encoder,
           "input": list(input_size),
           "rule": "alter/selection_calibration.py (CD_new halfway across the within/between gap, CD_LiDAR halfway "
                   "between a first drive through a new environment and the nearest degenerate view)",
           "measured": _plain(cal.as_dict()), "logs": logs}
    return f"{PROFILE_HEADER}\n" + yaml.safe_dump(doc, sort_keys=False, width=110)


def _plain(value):
    """Tuples as lists and numpy floats as floats, for YAML."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return float(value) if isinstance(value, float | np.floating) else value


def summary(cal: Calibration) -> str:
    """What the thresholds were read from, in a few lines."""
    deg = ", ".join(f"{k} {v:.3f}" for k, v in cal.degenerate_min.items())
    lines = [f"CD_new = {cal.cd_new:.3f}: within an environment at most {cal.within_max:.3f} ({cal.within_env}), "
             f"between environments at least {cal.between_min:.3f} ({cal.between_pair[0]} to "
             f"{cal.between_pair[1]}'s bank)",
             f"CD_LiDAR = {cal.cd_lidar:.3f}: a first drive through an environment at most {cal.novel_max:.3f} from "
             f"the others' banks ({cal.novel_env}); degenerate views at least: {deg}"]
    if cal.uncaught:
        lines.append(f"not caught by CD_LiDAR (they lie as close as valid views): {', '.join(cal.uncaught)}")
    return "\n".join(lines)
