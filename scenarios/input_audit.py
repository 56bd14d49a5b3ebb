"""``python -m scenarios.input_audit``: every hostile input of issue 21's list, each in a fresh process, with its
exit code, wall seconds, peak memory (MB) and the one line it printed; a table (markdown) and, with
``--json FILE``, the figures. The cases live in ``scenarios/input_cases.py``."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from scenarios.input_cases import CASES, Case


def run_case(case: Case, work: Path, timeout_s: float = 60.0) -> dict:
    """Run one case in a fresh process under ``work``; its exit code, seconds, peak RSS (MB) and stderr."""
    argv = case.argv(work)
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYTHONPATH": str(Path(__file__).resolve().parent.parent)}
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    chunks: list[str] = []
    reader = threading.Thread(target=lambda: chunks.append(proc.stderr.read()))
    reader.start()
    status, usage = _wait(proc, timeout_s)
    reader.join()
    stderr = "".join(chunks) + ("" if status is not None else f"\n(killed after {timeout_s:g} s: a hang)")
    if status is None:
        status, usage = _wait(proc, None)
    seconds = time.perf_counter() - t0
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    return {"case": case.name, "expect": case.expect, "exit": os.waitstatus_to_exitcode(status),
            "seconds": round(seconds, 2), "peak_mb": round(usage.ru_maxrss / 1024), "lines": len(lines),
            "message": lines[-1][:300] if lines else "", "traceback": "Traceback" in stderr,
            "kept": case.kept(work)}


def _wait(proc: subprocess.Popen, timeout_s: float | None) -> tuple[int | None, object]:
    """(wait status, rusage) of the ended child, polled; (None, None) once ``timeout_s`` passed (it is killed)."""
    end = None if timeout_s is None else time.perf_counter() + timeout_s
    while True:
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG if end is not None else 0)
        if pid:
            proc.returncode = os.waitstatus_to_exitcode(status)
            return status, usage
        if time.perf_counter() > end:
            proc.kill()
            return None, None
        time.sleep(0.02)


def table_md(results: list[dict]) -> str:
    rows = ["| case | exit | s | peak MB | user data kept | message |", "|---|---|---|---|---|---|"]
    for r in results:
        ok = r["exit"] == r["expect"] and r["lines"] <= 1 and not r["traceback"] and r["kept"]
        rows.append(f"| {'' if ok else '**FAIL** '}{r['case']} | {r['exit']} | {r['seconds']:.2f} | {r['peak_mb']} | "
                    f"{'yes' if r['kept'] else '**no**'} | {r['message'].replace('|', '/')} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m scenarios.input_audit", description=__doc__)
    p.add_argument("--json", help="also write the figures here")
    p.add_argument("--only", help="run the cases whose name contains this")
    args = p.parse_args(argv)
    results = []
    for case in CASES:
        if args.only and args.only not in case.name:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            results.append(run_case(case, Path(tmp)))
        print(f"{results[-1]['case']}: exit {results[-1]['exit']}, {results[-1]['seconds']} s, "
              f"{results[-1]['peak_mb']} MB", file=sys.stderr, flush=True)
    print(table_md(results))
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n")
    bad = [r for r in results if r["exit"] != r["expect"] or r["lines"] > 1 or r["traceback"] or not r["kept"]]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
