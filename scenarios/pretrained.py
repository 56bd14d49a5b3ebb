"""Pretrained starting heads, built on demand from the scenarios a run names and cached on disk under a hash
of everything that shaped them (those scenarios, the model input, the learner settings, the checkpoint
version and the source of the code that drives, labels and trains), so a second run reuses them and a
change to the simulator or to ALTER rebuilds them."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from alter.config import AlterLabelConfig
from alter.learner import LearnerConfig
from alter.model.checkpoint import VERSION, CheckpointError, load_heads, save_heads
from alter.model.device import arithmetic
from alter.model.ensemble import Head
from alter.model.frame_cache import FrameCache
from alter.pretrain import pretrain
from scenarios.closed_loop import run_drive
from scenarios.schema import Scenario, load_scenario
from scenarios.world_setup import drive_spec_for, label_config_for, world_for
from sim.sensors.camera_profile import profile_path as camera_profile_path
from sim.world.biome import resolve_biome_path


def cache_dir() -> Path:
    """``$ALTER_SIM_CACHE`` or ``~/.cache/alter-sim``."""
    return Path(os.environ.get("ALTER_SIM_CACHE", Path.home() / ".cache" / "alter-sim"))


ROOT = Path(__file__).resolve().parent.parent
SHAPING_CODE = ("alter/**/*.py", "sim/**/*.py", "sim/biomes/*.yaml", "scenarios/closed_loop.py",
                "scenarios/adapters.py", "scenarios/world_setup.py", "scenarios/pretrained.py")
"""Source files whose content shapes a pretrained head: the simulator, ALTER, and the drive that joins them."""


@lru_cache(maxsize=4)
def code_fingerprint(patterns: tuple[str, ...] = SHAPING_CODE) -> str:
    """sha256 over the source files matching ``patterns`` (path and bytes, in path order): by default those
    that shape a pretrained head."""
    h = hashlib.sha256()
    for path in sorted({p for pattern in patterns for p in ROOT.glob(pattern)}):
        h.update(str(path.relative_to(ROOT)).encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def heads_key(sources: list[Scenario], config: LearnerConfig, input_size: tuple[int, int],
              device: torch.device | None = None, labels: AlterLabelConfig = AlterLabelConfig(),
              truth: bool = False) -> str:
    """A hash of the pretraining scenarios (as validated) and the biome files they drive, the learner and
    labelling configuration, the input size, the checkpoint version, the shaping code and the arithmetic
    (precision, instruction set, torch threads, which also set the training's threads): torch's sums differ
    with each."""
    blob = json.dumps({"scenarios": [s.model_dump(mode="json") for s in sources], "biomes": biome_digests(sources),
                       "learner": repr(config),
                       "labels": repr(labels), "input": list(input_size), "checkpoint_version": VERSION,
                       "code": code_fingerprint(),
                       "arithmetic": arithmetic(config.train.precision, device or torch.device("cpu")),
                       **({"trained_on": "truth"} if truth else {})},
                      sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def biome_digests(sources: list[Scenario]) -> dict[str, str]:
    """sha256 of each biome file the scenarios drive and of each camera profile they see it through (a scenario
    names a file; its contents shape the drive)."""
    paths = {seg.biome: resolve_biome_path(seg.biome) for s in sources for seg in s.route}
    paths.update({f"camera:{s.camera.profile}": camera_profile_path(s.camera.profile) for s in sources})
    return {name: hashlib.sha256(path.read_bytes()).hexdigest() for name, path in sorted(paths.items())}


def heads_file(names: list[str], cache: FrameCache, config: LearnerConfig,
               labels: AlterLabelConfig = AlterLabelConfig(), truth: bool = False) -> Path:
    """Where the cache keeps the heads pretrained on the named scenarios with these settings (on their truth
    with ``truth``)."""
    sources = [load_scenario(n) for n in names]
    key = heads_key(sources, config, (cache.input.width, cache.input.height), cache.device, labels, truth)
    return cache_dir() / "heads" / f"{'truth-' if truth else ''}{'+'.join(s.name for s in sources)}-{key}.pt"


def pretrained_heads(names: list[str], cache: FrameCache, config: LearnerConfig,
                     log: Callable[[str], None] = print, show_progress: bool = True,
                     labels: AlterLabelConfig = AlterLabelConfig(), truth: bool = False) -> list[Head]:
    """Heads pretrained on the drives of the named scenarios (their whole duration), from the cache if
    there, else built and cached. The learner and labelling settings are the caller's (the run's): the
    named scenarios give only the drives. ``truth``: trained on each frame's perfect truth (its cost over
    the labelled rows, at once) instead of the near-to-far labels."""
    sources = [load_scenario(n) for n in names]
    size = (cache.input.width, cache.input.height)
    path = heads_file(names, cache, config, labels, truth)
    if path.is_file():
        try:
            heads, _ = load_heads(path, config.decoder_widths, size)
            log(f"pretrained heads: reusing {path}")
            return heads
        except CheckpointError as exc:
            log(f"pretrained heads: {exc}; rebuilding")
    sequences = [_labelled_frames(s, labels, truth, log, show_progress) for s in sources]
    log(f"pretrained heads: training on {sum(len(q) for q in sequences)} labelled frames ...")
    # a cache of its own: frames are keyed by time, and the pretraining drives' times repeat the run's
    own = FrameCache(cache.encoder, cache.input, precision=cache.precision)
    delay = 0.0 if truth else labels.labels.delay_s
    heads = pretrain(sequences, own, config, label_delay_s=delay, progress=lambda r: log(
        f"  cycle {len(r.losses)} steps on head {r.head_id}{' (new)' if r.new_head else ''}: loss "
        f"{r.losses[0] if r.losses else float('nan'):.2f} -> {r.losses[-1] if r.losses else float('nan'):.2f}, "
        f"recent {r.usable_loss:.2f}"))
    save_heads(path, heads, config.decoder_widths, size,
               {"scenarios": names, "trained_on": "truth" if truth else "labels"})
    log(f"pretrained heads: {len(heads)} head(s) cached at {path}")
    return heads


def _labelled_frames(s: Scenario, labels: AlterLabelConfig, truth: bool, log: Callable[[str], None],
                     show_progress: bool) -> list[tuple]:
    """(image, cost over the labelled rows) of every frame of a scenario's drive: its near-to-far labels, or
    with ``truth`` the perfect truth's cost."""
    log(f"pretrained heads: driving '{s.name}' ({s.seconds:.0f} s) for its {'truth' if truth else 'labels'} ...")
    frames: list = []
    with tqdm(total=round(s.seconds, 1), unit="sim s", desc=f"  {s.name}", disable=not show_progress,
              bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}]") as bar:
        def tick(f) -> None:
            bar.n = round(f.image.t, 1)
            bar.refresh()
            if truth:
                rows = int(round(f.truth.cost.shape[0] * labels.labels.top_fraction))
                frames.append((f.image, f.truth.cost[:rows].astype(np.float32)))

        drive_labels: list = []
        run_drive(world_for(s), s.seconds, {}, drive_spec_for(s, truth=truth), tick, keep=False,
                  on_labels=None if truth else drive_labels.extend, label_config=labels)
    return frames if truth else [(im, lab.cost) for im, lab in drive_labels]


def supervised_config(sc: Scenario) -> LearnerConfig:
    """The offline supervised baseline's training: the run's pretraining recipe, model selection off (one head
    for all of its drives)."""
    from scenarios.runner import pretrain_config  # the runner imports this module

    return dataclasses.replace(pretrain_config(sc), model_selection=False)


def supervised_heads(sc: Scenario, cache: FrameCache, log: Callable[[str], None] = print,
                     show_progress: bool = True) -> list[Head]:
    """The offline supervised baseline's one head: the run's network trained on the truth of the scenario's
    ``truth_sources`` drives (``supervised_config``)."""
    return pretrained_heads(sc.truth_sources, cache, supervised_config(sc), log, show_progress,
                            labels=label_config_for(sc), truth=True)
