"""``alter-sim tables``: the catalog over K seeds on W local processes, then the paper's Tables I-III with the
mean and standard deviation over seeds. Every run lands atomically in its own directory and a run whose
``metrics.json`` exists is never redone, so an interrupted sweep resumes where it stopped."""

from __future__ import annotations

import json
import multiprocessing
import os
from collections import Counter
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

from scenarios.methods import LABELS
from scenarios.schema import load_scenario

TABLES = {
    "Table I: new environments (45 s adaptation, 30 s evaluated)":
        (("forest_seq1", "forest_seq2", "hill_seq1", "hill_seq2"), ("miou_10", "miou_h")),
    "Table II: domain shift between environments, whole run and first 15 s of each (F15)":
        (("forest2_to_hill2", "hill2_to_forest2"), ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15")),
    "Table III: camera dropout (View Drop)":
        (("forest2_dropout", "hill2_dropout"), ("miou_10", "miou_h", "lidar_fallback_fraction")),
}
METRIC_NAMES = {"miou_10": "mIoU-10", "miou_h": "mIoU-H", "miou_10_f15": "mIoU-10 F15", "miou_h_f15": "mIoU-H F15",
                "lidar_fallback_fraction": "LiDAR share"}


def _threads(workers: int) -> int:
    return max(1, (os.cpu_count() or 2) // workers)


def _run_one(name: str, seed: int, out: str, threads: int) -> str:
    import torch

    from scenarios.blas_threads import single_threaded_blas
    from scenarios.runner import run_scenario

    torch.set_num_threads(threads)
    single_threaded_blas()
    sc = load_scenario(name, seed=seed)
    run_scenario(sc, Path(out), name, progress=False)
    return out


def _heads_one(names: tuple[str, ...], threads: int, like: str) -> str:
    import torch

    from alter.model.encoder import FrozenEncoder
    from alter.model.frame_cache import FrameCache, ModelInput
    from scenarios.blas_threads import single_threaded_blas
    from scenarios.pretrained import pretrained_heads
    from scenarios.runner import pretrain_config

    torch.set_num_threads(threads)
    single_threaded_blas()
    sc = load_scenario(like)
    cache = FrameCache(FrozenEncoder(), ModelInput(sc.camera.width, sc.camera.height), precision=sc.training.precision)
    pretrained_heads(list(names), cache, pretrain_config(sc), log=lambda s: None, show_progress=False)
    return "+".join(names)


def run_tables(seeds: int, workers: int, out: Path, log=print, tables: dict | None = None) -> Path:
    """Run what is missing, then write ``tables.md`` and ``tables.json`` in ``out``. ``tables`` maps a
    title to (scenario names or paths, metric keys); the paper's three by default."""
    tables = TABLES if tables is None else tables
    names = sorted({n for scen, _ in tables.values() for n in scen})
    todo = [(n, s, out / "runs" / f"{Path(n).stem}-seed{s}") for n in names for s in range(seeds)]
    missing = [t for t in todo if not (t[2] / "metrics.json").is_file()]
    log(f"tables: {len(todo) - len(missing)} of {len(todo)} runs done already, {len(missing)} to run on {workers} "
        f"process(es)")
    threads = _threads(workers)
    # spawn, not fork: a forked child of a process whose torch / Open3D thread pools are running can deadlock
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        heads = {tuple(load_scenario(n).pretrained): n for n, _, _ in missing if load_scenario(n).pretrained}
        for f in as_completed([pool.submit(_heads_one, k, threads, v) for k, v in heads.items()]):
            log(f"tables: pretrained heads ready: {f.result()}")
        futures = {pool.submit(_run_one, n, s, str(d), threads): (n, s) for n, s, d in missing}
        for i, f in enumerate(as_completed(futures), 1):
            f.result()
            log(f"tables: [{i}/{len(missing)}] {futures[f][0]} seed {futures[f][1]} done")
    return write_tables(todo, out, tables)


def write_tables(todo: list[tuple[str, int, Path]], out: Path, tables: dict) -> Path:
    results: dict[str, list[dict]] = {}
    for name, _, d in todo:
        results.setdefault(name, []).append(json.loads((d / "metrics.json").read_text()))
    lines, data = [], {}
    for title, (scenarios, metrics) in tables.items():
        methods = results[scenarios[0]][0]["scenario"]["methods"]
        head = " | ".join(f"{Path(s).stem} {METRIC_NAMES[m]}" for s in scenarios for m in metrics)
        lines += [f"## {title}", "", f"| Method | {head} |", "|---|" + "---|" * (len(scenarios) * len(metrics))]
        for method in methods:
            cells = []
            for s in scenarios:
                for m in metrics:
                    vals = [r["methods"][method][m] for r in results[s] if r["methods"][method][m] is not None]
                    data.setdefault(title, {}).setdefault(method, {})[f"{s}.{m}"] = vals
                    cells.append(f"{np.mean(vals):.3f} ± {np.std(vals):.3f}" if vals else "-")
            lines.append(f"| {LABELS[method]} | " + " | ".join(cells) + " |")
        lines.append("")
    seeds = len(next(iter(results.values())))
    text = (f"# ALTER in simulation: Tables I-III\n\nMean ± standard deviation over {seeds} seed(s). "
            f"{provenance([r for runs in results.values() for r in runs])}\n\n" + "\n".join(lines))
    (out / "tables.md").write_text(text)
    (out / "tables.json").write_text(json.dumps(data, indent=2) + "\n")
    return out / "tables.md"


def provenance(runs: list[dict]) -> str:
    """Which code the runs came from (``metrics.json`` ``code``: the fingerprint of the source that shapes a
    run), flagged when a resumed sweep mixes versions."""
    counts = Counter(r.get("code", "unrecorded") for r in runs)
    if len(counts) == 1:
        return f"Every run from code {next(iter(counts))}."
    listed = ", ".join(f"{c} ({n} runs)" for c, n in sorted(counts.items()))
    return f"**Warning: the runs come from {len(counts)} versions of the code: {listed}.**"
