"""``alter-sim sweep SPEC.yaml``: every run of a sweep file on a backend, then its figures over seeds. The sweep
(its file's contents and the code's fingerprint) is kept in ``sweep.json``, so a resumed sweep runs the same
thing and says when the code changed under it."""

from __future__ import annotations

import json
import time
from pathlib import Path

from scenarios.pretrained import code_fingerprint
from scenarios.robustness import heat_map
from scenarios.robustness import markdown as robustness_markdown
from scenarios.robustness import scores as robustness_scores
from scenarios.runner import RUN_CODE
from scenarios.sweep_exec import SweepResult, execute
from scenarios.sweep_report import aggregate, finished, parameter_plots, results_json, sweep_markdown
from scenarios.sweep_spec import RunSpec, SweepError, SweepSpec
from sim.output_dir import JSON_KEY, mark

STATE = "sweep.json"


def check_resume(out: Path, spec: SweepSpec) -> dict | None:
    """The recorded state of the sweep in ``out`` (None if none); SweepError if it is another sweep."""
    path = out / STATE
    if not path.is_file():
        return None
    before = json.loads(path.read_text())
    if before.get("spec") != spec.model_dump(mode="json"):
        raise SweepError(f"--resume: {out} holds another sweep ({before.get('spec', {}).get('name')!r}, or the "
                         f"same one edited since); use another --out, or --overwrite")
    return before


def record(out: Path, spec: SweepSpec, resume: bool, log) -> None:
    """Write ``sweep.json``; on a resume, refuse another sweep and say when the code has changed."""
    code = code_fingerprint(RUN_CODE)[:16]
    path = out / STATE
    before = check_resume(out, spec) if resume else None
    if before is not None:
        if before.get("code") != code:
            log(f"sweep: the code changed since this sweep started ({before.get('code')} -> {code}): new runs come "
                f"from the new code; sweep.md says which runs came from which")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({JSON_KEY: "alter-sim", "spec": spec.model_dump(mode="json"), "code": code},
                               indent=2) + "\n")
    mark(out)


def run_sweep(spec: SweepSpec, runs: list[RunSpec], out: Path, backend, log=print, progress: bool = True,
              resume: bool = False, run: bool = True) -> tuple[SweepResult, Path]:
    """Run the missing runs (unless ``run`` is False), then write ``sweep.md``, ``results.json`` and the plots."""
    t0 = time.perf_counter()
    result = SweepResult()
    if run:
        record(out, spec, resume, log)
        todo = sum(not (out / "runs" / r.run_id / "metrics.json").is_file() for r in runs)
        log(f"sweep {spec.name}: {len(runs) - todo} of {len(runs)} runs done already, {todo} to run on "
            f"{backend.describe()}, {spec.cpus_per_run} CPU(s) each")
        try:
            result = execute(runs, out, backend, spec.cpus_per_run, log, progress)
        finally:
            mark(out)
    failed = result.failed | _recorded_failures(out, runs, result)
    wall = time.perf_counter() - t0 if run else None
    return result, write_outputs(spec, runs, out, failed, wall)


def _recorded_failures(out: Path, runs: list[RunSpec], result: SweepResult) -> dict[str, str]:
    """Failures left from an earlier invocation (``errors/``) for runs still without metrics."""
    got = {}
    for r in runs:
        path = out / "errors" / f"{r.run_id}.json"
        done = (out / "runs" / r.run_id / "metrics.json").is_file()
        if r.run_id not in result.failed and path.is_file() and not done:
            got[r.run_id] = json.loads(path.read_text()).get("error", "")
    return got


def _robustness(spec: SweepSpec, runs: list[RunSpec], metrics: dict, out: Path) -> str:
    """The robustness sections (one per named evaluation window, or one over the whole evaluation), their heat
    maps and ``robustness.json``."""
    windows = spec.robustness.windows or {"": None}
    text, scored = "", {}
    for name, index in windows.items():
        s = robustness_scores(spec, runs, metrics, index)
        where = "" if index is None else f"{name} (evaluation window {index})"
        png = f"robustness{'-' + name if name else ''}.png"
        heat_map(s, out / png, where)
        text += "\n" + robustness_markdown(spec, s, where) + f"\n![robustness]({png})\n"
        scored[name] = s
    body = scored[""] if "" in scored else {"windows": scored}
    (out / "robustness.json").write_text(json.dumps({JSON_KEY: "alter-sim", **body}, indent=1) + "\n")
    return text


def write_outputs(spec: SweepSpec, runs: list[RunSpec], out: Path, failed: dict[str, str],
                  wall_s: float | None) -> Path:
    metrics = finished(runs, out)
    agg = aggregate(runs, metrics)
    text = sweep_markdown(spec, agg, metrics, len(runs), failed, wall_s)
    if spec.parameters and metrics:
        plots = parameter_plots(spec, agg, out / "plots")
        text += "\n" + "\n".join(f"![{p.stem}](plots/{p.name})" for p in plots) + "\n"
    if spec.robustness is not None and metrics:
        text += _robustness(spec, runs, metrics, out)
    (out / "sweep.md").write_text(text)
    (out / "results.json").write_text(results_json(spec, agg, len(runs), failed))
    mark(out)
    return out / "sweep.md"
