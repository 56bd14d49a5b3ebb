"""``alter-sim sweep SPEC``: the sweep file and every run's scenario validated, then the output checked, before
anything is written or any backend started."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from sim.output_dir import check_output_dir, fresh_dir


def local_workers(requested: int | None, cpus_per_run: int) -> int:
    """Processes at once on this machine: as asked, or as many runs as its CPUs hold at ``cpus_per_run`` each."""
    cpus = os.cpu_count() or 1
    if requested is not None and requested * cpus_per_run > cpus:
        raise ValueError(f"--workers {requested}: {requested} runs of {cpus_per_run} CPU(s) each need more than this "
                         f"machine's {cpus} CPU(s) (each run holds ~1-1.5 GB)")
    return requested or max(1, cpus // cpus_per_run)


def sweep_command(args: argparse.Namespace) -> int:
    from scenarios.sweep_spec import expand, load_sweep, resolve_sweep_path

    spec = load_sweep(args.spec)
    runs = expand(spec, str(resolve_sweep_path(args.spec)))
    out = Path(args.out or Path("out") / "sweeps" / spec.name)
    if args.report_only and not (out / "sweep.json").is_file():
        raise ValueError(f"--report-only: {out} holds no sweep")
    if args.address is not None and args.backend != "ray":
        raise ValueError("--address: only with --backend ray")
    workers = local_workers(args.workers, spec.cpus_per_run) if args.backend == "local" else None
    check_output_dir(out, args.overwrite, resume=args.resume or args.report_only, resumable=True)
    if args.resume or args.report_only:
        from scenarios.sweep import check_resume

        check_resume(out, spec)  # another sweep's directory is refused before a backend starts
    if args.report_only:
        return _report(spec, runs, out, None, args)
    from scenarios.sweep_backends import make_backend

    backend = make_backend(args.backend, workers or 1, args.address)
    try:
        if args.overwrite and not args.resume:
            fresh_dir(out)
        return _report(spec, runs, out, backend, args)
    finally:
        backend.close()


def _report(spec, runs, out: Path, backend, args: argparse.Namespace) -> int:
    from scenarios.sweep import run_sweep

    result, path = run_sweep(spec, runs, out, backend, progress=not args.quiet, resume=args.resume,
                             run=backend is not None)
    if not args.quiet:
        print(path.read_text())
    failed = result.failed
    print(f"sweep: wrote {path}" + (f"; {len(failed)} run(s) failed (errors/ in {out})" if failed else ""))
    return 1 if failed else 0
