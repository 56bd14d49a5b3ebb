"""Running a sweep's missing runs on a backend: the pretrained heads first (each set once, then shared with the
runs), the runs streamed back as they finish with a progress bar. A run that raises is recorded with its error
(``errors/RUN.json``) and the sweep goes on; a run whose worker died is retried once; a run whose
``metrics.json`` exists is never redone, so a stopped sweep resumes where it stopped."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from tqdm import tqdm

from scenarios.sweep_backends import Job, Outcome
from scenarios.sweep_jobs import heads_job, run_job, unpack
from scenarios.sweep_spec import RunSpec, load_run
from sim.output_dir import JSON_KEY, write_atomically, write_file_atomically

RETRIES = 1
"""How many times a run whose worker died is run again."""


@dataclass
class SweepResult:
    done: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    """Run id -> its error, for the runs that raised (or lost their worker twice)."""
    retried: list[str] = field(default_factory=list)


def run_dir(out: Path, run: RunSpec) -> Path:
    return out / "runs" / run.run_id


def missing_runs(runs: list[RunSpec], out: Path) -> list[RunSpec]:
    return [r for r in runs if not (run_dir(out, r) / "metrics.json").is_file()]


def heads_keys(run: RunSpec) -> list[tuple]:
    """What makes two runs' prebuilt heads the same (kind, scenarios, seed, thresholds, input, training,
    labels), for each set the run needs: its pretrained heads (none from a fresh head) and the offline
    supervised baseline's (where it runs)."""
    sc = load_run(run)
    same = (sc.seed, sc.selection.cd_new, sc.selection.cd_lidar, sc.camera.width, sc.camera.height,
            sc.training.model_dump_json(), sc.labels.model_dump_json())
    keys = [("labels", tuple(sc.pretrained), *same)] if sc.pretrained else []
    if "offline_supervised" in sc.methods and sc.truth_sources:
        keys.append(("truth", tuple(sc.truth_sources), *same))
    return keys


def heads_jobs(runs: list[RunSpec], threads: int, cwd: str) -> dict[tuple, Job]:
    """One job per distinct set of prebuilt heads the runs need."""
    wanted: dict[tuple, RunSpec] = {}
    for r in runs:
        for key in heads_keys(r):
            wanted.setdefault(key, r)
    return {k: Job(f"{'truth-trained ' if k[0] == 'truth' else ''}heads {'+'.join(Path(n).stem for n in k[1])} "
                   f"(seed {k[2]})", heads_job,
                   (list(k[1]), r.scenario, r.seed, r.overrides, threads, cwd, k[0] == "truth"), cpus=threads)
            for k, r in wanted.items()}


def execute(runs: list[RunSpec], out: Path, backend, threads: int, log: Callable[[str], None] = print,
            progress: bool = True) -> SweepResult:
    """Run what is missing of ``runs`` into ``out/runs`` on ``backend``, ``threads`` CPUs (torch threads) each.
    Heads that fail to build fail the runs that need them; the others go on."""
    result, cwd = SweepResult(), os.getcwd()
    todo = missing_runs(runs, out)
    if not todo:
        return result
    keys = {r.run_id: heads_keys(r) for r in todo}
    shared: dict[tuple, object] = {}
    broken: dict[tuple, str] = {}
    heads = heads_jobs(todo, threads, cwd)
    by_job = {id(j): k for k, j in heads.items()}
    for job, outcome in backend.run(list(heads.values()), lambda: []):
        if outcome.status == "ok":
            log(f"sweep: pretrained {job.key} ready")
            shared[by_job[id(job)]] = backend.share(outcome.value)
        else:
            log(f"sweep: pretrained {job.key} FAILED: {outcome.error.splitlines()[0]}")
            broken[by_job[id(job)]] = f"its pretrained {job.key} failed: {outcome.error}"
    for r in todo:
        failed = [broken[k] for k in keys[r.run_id] if k in broken]
        if failed:
            _settle(out, r, Outcome("error", error=failed[0]), 1, result)
    todo = [r for r in todo if not any(k in broken for k in keys[r.run_id])]
    by_key = {r.run_id: r for r in todo}
    jobs = [Job(r.run_id, run_job, (r.scenario, r.seed, r.overrides, threads,
                                    str(run_dir(out, r)) if backend.shared_files else None,
                                    [shared[k] for k in keys[r.run_id]], cwd),
                cpus=threads) for r in todo]
    again: list[Job] = []
    say, settled = (tqdm.write if progress else log), 0
    with tqdm(total=len(jobs), unit="run", desc="sweep", disable=not progress) as bar:
        for job, outcome in backend.run(jobs, lambda: [again.pop() for _ in range(len(again))]):
            job.attempts += 1
            if outcome.status == "lost" and job.attempts <= RETRIES:
                say(f"sweep: {job.key} lost its worker ({outcome.error}); running it again")
                result.retried.append(job.key)
                again.append(job)
                continue
            _settle(out, by_key[job.key], outcome, job.attempts, result)
            settled += 1
            bar.update(1)
            bar.set_postfix_str(f"{len(result.failed)} failed" if result.failed else "")
            said = "done" if outcome.status == "ok" else f"FAILED: {result.failed[job.key].splitlines()[0]}"
            say(f"sweep: [{settled}/{len(jobs)}] {job.key} {said}")
    return result


def _settle(out: Path, run: RunSpec, outcome: Outcome, attempts: int, result: SweepResult) -> None:
    """Publish a finished run (unpacked here if it came back packed) or record why it has none."""
    error_file = out / "errors" / f"{run.run_id}.json"
    if outcome.status == "ok":
        if "archive" in outcome.value:
            write_atomically(run_dir(out, run), lambda tmp: unpack(outcome.value["archive"], tmp))
        error_file.unlink(missing_ok=True)
        result.done.append(run.run_id)
        return
    error = outcome.error if outcome.status == "error" else f"its worker died {attempts} times: {outcome.error}"
    result.failed[run.run_id] = error
    error_file.parent.mkdir(parents=True, exist_ok=True)
    write_file_atomically(error_file, json.dumps({JSON_KEY: "alter-sim", "run": run.run_id, "scenario": run.scenario,
                                                  "seed": run.seed, "values": dict(run.values), "error": error,
                                                  "attempts": attempts}, indent=2) + "\n")
