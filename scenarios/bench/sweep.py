"""``alter-sim bench sweep``: one small sweep (2 scenarios x 2 seeds x 2 parameter values) on the local pool and on
a Ray started here, back to back, with the heads built beforehand so neither pays for them: the wall time of
each, Ray's start, and what each backend adds per run beyond the run itself."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import torch
import yaml

from alter.model.device import arithmetic
from scenarios.bench.common import say
from scenarios.gate_noise import cpu_name
from scenarios.sweep_backends import LocalBackend
from scenarios.sweep_exec import execute
from scenarios.sweep_report import finished
from scenarios.sweep_spec import expand, load_sweep

BASE = {"speed_mps": 8, "camera": {"width": 128, "height": 128, "hz": 1.4}, "methods": ["alter", "lidar_only"],
        "training": {"steps_per_cycle": 3, "pretrain_steps_per_cycle": 3}}
FILES = {
    "bench_pretrain": {**BASE, "route": [{"biome": "forest", "sequence": 2, "length_m": 220}], "duration_s": 24,
                       "evaluation": [{"start_s": 0, "end_s": 24}], "methods": ["ssl_labels"]},
    "bench_forest": {**BASE, "route": [{"biome": "forest", "length_m": 140}], "pretrained": ["bench_pretrain.yaml"]},
    "bench_hill": {**BASE, "route": [{"biome": "hill", "length_m": 140}]},
}


def _write(folder: Path, seconds: float) -> Path:
    for name, doc in FILES.items():
        if name != "bench_pretrain":
            doc = {**doc, "duration_s": seconds, "evaluation": [{"start_s": 2, "end_s": seconds}]}
        (folder / f"{name}.yaml").write_text(yaml.safe_dump({"name": name, **doc}))
    spec = {"name": "bench", "scenarios": ["bench_forest.yaml", "bench_hill.yaml"], "seeds": 2,
            "parameters": {"lidar.range_noise_m": [0.0, 0.1]}}
    (folder / "bench.yaml").write_text(yaml.safe_dump(spec))
    return folder / "bench.yaml"


def _timed_sweep(runs, out: Path, backend) -> dict:
    t0 = time.perf_counter()
    result = execute(runs, out, backend, 1, log=lambda s: None, progress=False)
    wall = time.perf_counter() - t0
    if result.failed:
        raise RuntimeError(f"bench sweep: runs failed: {result.failed}")
    inside = sum(m["wall_s"] for m in finished(runs, out).values())
    workers = 2
    return {"wall_s": round(wall, 1), "runs": len(runs), "run_wall_s_sum": round(inside, 1),
            "outside_the_runs_s_per_run": round((wall * workers - inside) / len(runs), 2)}


def bench_sweep(quick: bool = False) -> dict:
    from scenarios.sweep_backends import RayBackend

    seconds = 6.0 if quick else 10.0
    with tempfile.TemporaryDirectory(prefix="alter-sim-bench-sweep-") as tmp:
        folder = Path(tmp)
        spec_path = _write(folder, seconds)
        cwd = os.getcwd()
        os.chdir(folder)
        try:
            runs = expand(load_sweep(spec_path), str(spec_path))
            say("building the heads once (not timed) ...")
            with LocalBackend(2) as warm:
                execute(runs[:1] + runs[4:5], folder / "warm", warm, 1, log=lambda s: None, progress=False)
            say(f"local pool: {len(runs)} runs on 2 processes ...")
            with LocalBackend(2) as pool:
                local = _timed_sweep(runs, folder / "local", pool)
            say("starting Ray here ...")
            t0 = time.perf_counter()
            with RayBackend(num_cpus=2) as backend:
                ray_start = time.perf_counter() - t0
                say(f"ray: {len(runs)} runs on 2 CPUs ...")
                ray = _timed_sweep(runs, folder / "ray", backend)
        finally:
            os.chdir(cwd)
    return {"what": "a sweep of 2 scenarios x 2 seeds x 2 values, 1 CPU per run, heads cached",
            "sim_seconds_per_run": seconds, "cpu": cpu_name(), "cpus": os.cpu_count(),
            "arithmetic": arithmetic("auto", torch.device("cpu")), "local": local,
            "ray": {**ray, "start_s": round(ray_start, 1)},
            "ray_overhead_s_per_run": round((ray["wall_s"] - local["wall_s"]) * 2 / len(runs), 2),
            "ray_overhead_s_per_run_with_start": round((ray["wall_s"] + ray_start - local["wall_s"]) * 2 / len(runs),
                                                       2)}
