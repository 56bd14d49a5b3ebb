"""What a sweep's worker runs (a local process or a Ray task): pretrained heads for a set of runs, and one run.
Top-level functions with plain arguments, so either backend can ship them to another process or machine."""

from __future__ import annotations

import io
import os
import tarfile
import tempfile
from pathlib import Path

from scenarios.schema import load_scenario


def _prepare(threads: int, cwd: str | None) -> None:
    """The same arithmetic on every backend: ``threads`` torch threads, one BLAS thread; relative scenario
    paths resolved where the sweep was started, when this machine has that directory."""
    import torch

    from scenarios.blas_threads import single_threaded_blas

    torch.set_num_threads(threads)
    single_threaded_blas()
    if cwd is not None and Path(cwd).is_dir():
        os.chdir(cwd)


def heads_job(names: list[str], like: str, seed: int, overrides: dict | None, threads: int,
              cwd: str | None = None, truth: bool = False) -> dict[str, bytes]:
    """Build (or find in this machine's cache) the heads pretrained on ``names`` with the settings of run
    ``like`` (with ``truth``: the offline supervised baseline's, on their truth); returns the cache file by
    name, for the sweep to hand to runs on other machines."""
    _prepare(threads, cwd)
    from alter.model.encoder import FrozenEncoder
    from alter.model.frame_cache import FrameCache, ModelInput
    from scenarios.pretrained import heads_file, pretrained_heads, supervised_config
    from scenarios.runner import pretrain_config
    from scenarios.world_setup import label_config_for

    sc = load_scenario(like, seed=seed, overrides=overrides)
    cache = FrameCache(FrozenEncoder(), ModelInput(sc.camera.width, sc.camera.height), precision=sc.training.precision)
    config, labels = (supervised_config(sc) if truth else pretrain_config(sc)), label_config_for(sc)
    pretrained_heads(list(names), cache, config, lambda s: None, False, labels, truth)
    path = heads_file(list(names), cache, config, labels, truth)
    return {path.name: path.read_bytes()}


def install_heads(files: list) -> None:
    """Put heads built elsewhere into this machine's cache (written whole, under a temporary name first)."""
    from scenarios.pretrained import cache_dir

    folder = cache_dir() / "heads"
    for shipped in files:
        if not isinstance(shipped, dict):  # a reference into Ray's object store
            import ray

            shipped = ray.get(shipped)
        for name, data in shipped.items():
            target = folder / Path(name).name
            if target.is_file() and target.stat().st_size == len(data):
                continue
            folder.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", dir=folder)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.replace(tmp, target)


def run_job(scenario: str, seed: int, overrides: dict | None, threads: int, out: str | None,
            heads: list | None = None, cwd: str | None = None) -> dict:
    """One run. With ``out`` (a directory the sweep can see) the run directory is written there and the
    metrics returned; without, it is written here and returned packed (``archive``: a tar of its files)."""
    _prepare(threads, cwd)
    install_heads(heads or [])
    from scenarios.runner import run_scenario

    sc = load_scenario(scenario, seed=seed, overrides=overrides)
    if out is not None:
        return {"metrics": run_scenario(sc, Path(out), scenario, progress=False)}
    with tempfile.TemporaryDirectory(prefix="alter-sim-run-") as tmp:
        run_dir = Path(tmp) / "run"
        metrics = run_scenario(sc, run_dir, scenario, progress=False)
        return {"metrics": metrics, "archive": pack(run_dir)}


def pack(directory: Path) -> bytes:
    """The files under ``directory`` as an uncompressed tar (the images in a run are compressed already)."""
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as tar:
        for path in sorted(directory.rglob("*")):
            if path.is_file():
                tar.add(path, arcname=path.relative_to(directory).as_posix(), recursive=False)
    return buf.getvalue()


def unpack(archive: bytes, directory: Path) -> None:
    """Write a ``pack``ed run into ``directory`` (regular files only, no path outside it)."""
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r") as tar:
        tar.extractall(directory, filter="data")
