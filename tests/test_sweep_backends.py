"""A tiny sweep (2 CI-sized scenarios x 2 seeds x 2 parameter values) on the local pool and on a Ray started
here with 2 CPUs: identical metrics and run directories, a Ray worker killed mid-sweep costs only its own run
(retried once), a stopped sweep resumes without redoing what finished, and a run that raises is recorded while
the sweep goes on. All in ``make test-all``: the 16 runs and Ray's start cost about 150 s on 2 cores, more than
``make test``'s budget leaves."""

from __future__ import annotations

import json
import os
import shutil
import signal
import threading
import time
from pathlib import Path

import pytest
import yaml

from scenarios.cli import main
from scenarios.sweep import run_sweep
from scenarios.sweep_spec import expand, load_sweep

BASE = {"speed_mps": 8, "duration_s": 4, "camera": {"width": 128, "height": 128, "hz": 1.4},
        "evaluation": [{"start_s": 0.5, "end_s": 4}], "methods": ["alter", "lidar_only"],
        "training": {"steps_per_cycle": 3, "pretrain_steps_per_cycle": 3}}
PRETRAIN = {**BASE, "name": "tiny_pretrain", "route": [{"biome": "forest", "sequence": 2, "length_m": 200}],
            "duration_s": 18, "evaluation": [{"start_s": 0, "end_s": 18}], "methods": ["ssl_labels"]}
FOREST = {**BASE, "name": "tiny_forest", "route": [{"biome": "forest", "length_m": 100}],
          "pretrained": ["tiny_pretrain.yaml"]}
HILL = {**BASE, "name": "tiny_hill", "route": [{"biome": "hill", "length_m": 100}]}
SWEEP = {"name": "tiny", "scenarios": ["tiny_forest.yaml", "tiny_hill.yaml"], "seeds": 2,
         "parameters": {"lidar.range_noise_m": [0.0, 0.1]}}
TIMING = ("wall_s", "realtime_factor")


def _write(folder: Path, name: str, doc: dict) -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(doc))
    return path


def _kill_one_run(stop: threading.Event, killed: list[str], after_s: float = 1.0) -> None:
    """SIGKILL the first Ray worker seen running a run (its title is ``ray::alter-sim RUN_ID``) once it has run
    ``after_s``, so it dies mid-run."""
    seen: dict[int, float] = {}
    while not stop.is_set() and not killed:
        for pid in (int(p) for p in os.listdir("/proc") if p.isdigit()):
            try:
                title = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")[0].decode(errors="replace")
            except OSError:
                continue
            if title.startswith("ray::alter-sim ") and "-seed" in title:
                first = seen.setdefault(pid, time.monotonic())
                if time.monotonic() - first >= after_s:
                    os.kill(pid, signal.SIGKILL)
                    killed.append(title.removeprefix("ray::alter-sim ").strip())
                    return
        time.sleep(0.1)


def _both_backends(root: Path, forest: dict, kill: bool) -> dict:
    """The tiny sweep on the local pool (the command line) and on a Ray started here with 2 CPUs; with ``kill``,
    one Ray worker is killed in the middle of a run."""
    from scenarios.sweep_backends import RayBackend  # ray is in the dev extra: its absence fails the test

    for name, doc in (("tiny_pretrain.yaml", PRETRAIN), ("tiny_forest.yaml", forest), ("tiny_hill.yaml", HILL)):
        _write(root, name, doc)
    spec_path = _write(root, "tiny.yaml", SWEEP)
    cwd = os.getcwd()
    os.chdir(root)  # the sweep names its scenarios relative to where it is started
    try:
        assert main(["sweep", str(spec_path), "--out", str(root / "local"), "--quiet"]) == 0
        spec = load_sweep(spec_path)
        runs = expand(spec, str(spec_path))
        backend = RayBackend(num_cpus=2)
        stop, killed, said = threading.Event(), [], []
        if kill:
            threading.Thread(target=_kill_one_run, args=(stop, killed), daemon=True).start()
        try:
            result, _ = run_sweep(spec, runs, root / "ray", backend, log=said.append, progress=False)
        finally:
            stop.set()
            backend.close()
    finally:
        os.chdir(cwd)
    return {"root": root, "spec": spec_path, "runs": runs, "result": result, "killed": killed, "said": said}


@pytest.fixture(scope="module")
def plain(tmp_path_factory):
    """Both scenarios from a fresh head: no pretraining to pay for in ``make test``."""
    forest = {k: v for k, v in FOREST.items() if k != "pretrained"}
    return _both_backends(tmp_path_factory.mktemp("plain"), forest, kill=False)


@pytest.fixture(scope="module")
def with_heads(tmp_path_factory):
    """The forest scenario from pretrained heads (built once per seed, shared through Ray's object store), and a
    Ray worker killed mid-run."""
    return _both_backends(tmp_path_factory.mktemp("heads"), FOREST, kill=True)


def _metrics(out: Path, run_id: str) -> dict:
    m = json.loads((out / "runs" / run_id / "metrics.json").read_text())
    return {k: v for k, v in m.items() if k not in TIMING}


def _files(d: Path) -> list[str]:
    return sorted(p.relative_to(d).as_posix() for p in d.rglob("*") if p.is_file())


def _identical(sweeps: dict) -> None:
    root = sweeps["root"]
    assert len(sweeps["runs"]) == 8
    for r in sweeps["runs"]:
        local, ray = _metrics(root / "local", r.run_id), _metrics(root / "ray", r.run_id)
        assert local == ray, r.run_id
        assert _files(root / "local" / "runs" / r.run_id) == _files(root / "ray" / "runs" / r.run_id)
    noise = {v["values"]["lidar.range_noise_m"]: v["methods"]["lidar_only"]["miou_h"]["mean"]
             for v in json.loads((root / "local" / "results.json").read_text())["variants"].values()
             if v["scenario"] == "tiny_hill"}
    assert noise[0.0] != noise[0.1]  # the parameter reached the runs
    assert (root / "local" / "plots" / "lidar.range_noise_m.png").stat().st_size > 10_000
    text = (root / "ray" / "sweep.md").read_text()
    assert "8 of 8 runs finished" in text and "lidar.range_noise_m = 0.1 (2 seeds)" in text


@pytest.mark.slow
def test_the_same_sweep_gives_identical_metrics_on_both_backends(plain):
    _identical(plain)


@pytest.mark.slow
def test_heads_shared_with_the_tasks_give_identical_metrics_on_both_backends(with_heads):
    _identical(with_heads)
    built = [s for s in with_heads["said"] if "pretrained heads tiny_pretrain" in s]
    assert sorted(built) == ["sweep: pretrained heads tiny_pretrain (seed 0) ready",
                             "sweep: pretrained heads tiny_pretrain (seed 1) ready"]


@pytest.mark.slow
def test_a_killed_ray_worker_loses_only_its_own_run_which_is_retried_once(with_heads):
    sweeps = with_heads
    killed, result = sweeps["killed"], sweeps["result"]
    assert len(killed) == 1, "no run was seen running to kill"
    assert result.retried == killed and not result.failed and len(result.done) == 8
    lost = [s for s in sweeps["said"] if "lost its worker" in s]
    assert len(lost) == 1 and killed[0] in lost[0] and "running it again" in lost[0]
    assert _metrics(sweeps["root"] / "ray", killed[0]) == _metrics(sweeps["root"] / "local", killed[0])


@pytest.mark.slow
def test_a_stopped_sweep_resumes_without_redoing_finished_runs(plain, tmp_path, capsys):
    sweeps = plain
    root, runs = sweeps["root"], sweeps["runs"]
    out = tmp_path / "resumed"
    shutil.copytree(root / "local", out)
    lost = runs[3].run_id
    shutil.rmtree(out / "runs" / lost)  # as if stopped before that run finished
    state = json.loads((out / "sweep.json").read_text())
    (out / "sweep.json").write_text(json.dumps({**state, "code": "0123456789abcdef"}))
    stamps = {r.run_id: (out / "runs" / r.run_id / "metrics.json").stat().st_mtime_ns for r in runs if r.run_id != lost}
    cwd = os.getcwd()
    os.chdir(root)
    try:
        assert main(["sweep", str(sweeps["spec"]), "--out", str(out), "--quiet"]) == 2
        assert "--resume" in capsys.readouterr().err
        assert main(["sweep", str(sweeps["spec"]), "--out", str(out), "--resume", "--quiet"]) == 0
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out
    assert "7 of 8 runs done already, 1 to run" in printed
    assert "the code changed since this sweep started (0123456789abcdef ->" in printed
    assert {k: (out / "runs" / k / "metrics.json").stat().st_mtime_ns for k in stamps} == stamps
    assert _metrics(out, lost) == _metrics(root / "local", lost)
    other = _write(tmp_path, "other.yaml", {**SWEEP, "name": "other"})
    os.chdir(root)
    try:
        assert main(["sweep", str(other), "--out", str(out), "--resume", "--quiet"]) == 2
    finally:
        os.chdir(cwd)
    assert "holds another sweep" in capsys.readouterr().err


@pytest.mark.slow
def test_a_run_that_raises_is_recorded_and_the_sweep_goes_on(tmp_path, capsys):
    _write(tmp_path, "short_pretrain.yaml", {**PRETRAIN, "name": "short_pretrain", "duration_s": 6,
                                             "evaluation": [{"start_s": 0, "end_s": 6}]})
    _write(tmp_path, "doomed.yaml", {**FOREST, "name": "doomed", "pretrained": ["short_pretrain.yaml"]})
    _write(tmp_path, "tiny_hill.yaml", HILL)
    spec = _write(tmp_path, "s.yaml", {"name": "s", "scenarios": ["doomed.yaml", "tiny_hill.yaml"], "seeds": 1})
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--quiet"]) == 1
    finally:
        os.chdir(cwd)
    assert "1 run(s) failed" in capsys.readouterr().out
    error = json.loads((tmp_path / "out" / "errors" / "doomed-seed0.json").read_text())
    assert "too few labelled frames" in error["error"] and error["attempts"] == 1
    assert (tmp_path / "out" / "runs" / "tiny_hill-seed0" / "metrics.json").is_file()
    text = (tmp_path / "out" / "sweep.md").read_text()
    assert "## Failed runs" in text and "doomed-seed0" in text and "1 of 2 runs finished, 1 failed" in text


def test_a_sweep_builds_each_set_of_heads_once_the_truth_trained_ones_too():
    """Table scenarios that share their pretraining and their offline baseline's drives share both sets of
    heads: one job each, whichever scenario asks first."""
    from scenarios.sweep_exec import heads_jobs, heads_keys
    from scenarios.sweep_spec import RunSpec

    runs = [RunSpec(name, 0, (), {}, f"{name}-seed0") for name in ("forest2_to_hill2", "hill2_to_forest2")]
    keys = [heads_keys(r) for r in runs]
    assert [k[0] for k in keys[0]] == ["labels", "truth"] and keys[0] == keys[1]
    assert keys[0][1][1] == ("desert_seq1", "snow_seq1", "wetland_seq1")
    jobs = heads_jobs(runs, 1, ".")
    assert sorted(j.key for j in jobs.values()) == [
        "heads forest_seq1+hill_seq1 (seed 0)", "truth-trained heads desert_seq1+snow_seq1+wetland_seq1 (seed 0)"]
