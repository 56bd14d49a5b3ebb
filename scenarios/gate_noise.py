"""The gate's noise: run the gate scenarios under conditions that must not count as a change (another seed of
the sensors' noise, another torch thread count, the other precision, the other CPU kind as approximated by
``cpu_kind``), each in a process of its own so that the environment and thread count apply from the start,
and measure how far every figure moves from the nominal run: its spread, stored with the baseline."""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import platform
import re
import subprocess
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

from scenarios.cpu_kind import env_for
from scenarios.gate import GATE_SCENARIOS, Baseline, Figures, all_differences, figures, orderings, run_gate


@dataclass(frozen=True)
class Condition:
    """What a gate run is made under: the sensors' seed (None: the scenario's), torch threads (None: torch's
    default), the precision (None: the scenario's, 'auto') and the CPU kind ('native' or 'avx2')."""

    name: str
    sensor_seed: int | None = None
    threads: int | None = None
    precision: str | None = None
    cpu: str = "native"

    def overrides(self) -> dict:
        out: dict = {}
        if self.sensor_seed is not None:
            out["sensor_seed"] = self.sensor_seed
        if self.precision is not None:
            out["training"] = {"precision": self.precision}
        return out

    @property
    def slug(self) -> str:
        return re.sub(r"[^a-z0-9]+", "-", self.name.lower()).strip("-")


def nuisances() -> tuple[list[Condition], list[str]]:
    """The conditions ``make update-baseline`` measures the spread under on this machine, and a line for each
    it cannot make here."""
    import torch

    from alter.model.device import amx_in_use, resolve_precision

    threads = 1 if torch.get_num_threads() != 1 else 2
    other = "fp32" if resolve_precision("auto", torch.device("cpu")) == "bf16" else "bf16"
    out = [Condition("sensor seed 1", sensor_seed=1), Condition("sensor seed 2", sensor_seed=2),
           Condition(f"torch on {threads} thread{'s' * (threads > 1)}", threads=threads),
           Condition(f"precision {other}", precision=other)]
    if torch.backends.cpu.get_cpu_capability() not in ("AVX2", "DEFAULT"):  # AVX-512: the AVX2 kind is a cap away
        out.append(Condition("AVX2-only CPU (approximated)", cpu="avx2"))
    if amx_in_use():
        return out, []
    return out, ["the AVX-512 + AMX CPU kind cannot be approximated without AMX; its bf16 arithmetic is measured "
                 "by 'precision bf16' (emulated here)"]


def measure(condition: Condition, out: Path, progress: bool = False,
            names: tuple[str, ...] = GATE_SCENARIOS) -> dict:
    """The gate's figures and ordering differences under ``condition`` (of the scenarios ``names``), from a run
    in a fresh process."""
    out.mkdir(parents=True, exist_ok=True)
    result = out / "measured.json"
    cmd = [sys.executable, "-m", "scenarios.gate_noise", "--out", str(out), "--json", str(result),
           "--condition", json.dumps(asdict(condition)), "--scenarios", *names]
    if not progress:
        cmd.append("--quiet")
    env = {**os.environ, **env_for(condition.cpu)}
    done = subprocess.run(cmd, env=env, stdout=None if progress else subprocess.PIPE,
                          stderr=None if progress else subprocess.STDOUT, text=True)
    if done.returncode != 0:
        last = (done.stdout or "").strip().splitlines()[-1:]
        raise RuntimeError(f"gate under '{condition.name}' failed (exit {done.returncode})"
                           + (f": {last[0]}" if last else ""))
    return json.loads(result.read_text())


def spread(base: dict[str, float | None], others: list[dict[str, float | None]]) -> dict[str, float | None]:
    """Per key, the largest absolute change from ``base`` over ``others`` (None: present in some, not all)."""
    out: dict[str, float | None] = {}
    for key, v0 in base.items():
        values = [o.get(key) for o in others]
        if v0 is None or any(v is None for v in values):
            out[key] = 0.0 if v0 is None and all(v is None for v in values) else None
        else:
            out[key] = round(max((abs(v - v0) for v in values), default=0.0), 4)
    return out


def spreads(figs: Figures, diffs: dict[str, float | None],
            measured: list[dict]) -> tuple[Figures, dict[str, float | None]]:
    """Each figure's and ordering difference's spread over the nuisance runs that measured its scenario (a
    scenario added later was measured by fewer of them)."""
    fig_spread = {n: spread(f, [m["figures"][n] for m in measured if n in m["figures"]]) for n, f in figs.items()}
    ord_spread: dict[str, float | None] = {}
    for key, v in diffs.items():
        ord_spread |= spread({key: v}, [m["orderings"] for m in measured if key in m["orderings"]])
    return fig_spread, ord_spread


def measure_all(conditions: list[Condition], out: Path, names: tuple[str, ...], log: Callable[[str], None],
                progress: bool, suffix: str = "") -> list[dict]:
    """One nuisance entry per condition (its name with ``suffix``), each from a gate run of ``names`` in a
    fresh process."""
    entries = []
    for i, c in enumerate(conditions, 1):
        log(f"gate: nuisance {i}/{len(conditions)} for {', '.join(names)}: {c.name} ...")
        m = measure(c, out / "nuisance" / c.slug, progress, names)
        entries.append({"name": c.name + suffix, "condition": asdict(c), "arithmetic": m["arithmetic"],
                        "figures": m["figures"], "orderings": m["orderings"]})
    return entries


def this_machine() -> dict:
    """What a baseline records of the machine that measured it: CPU, arithmetic of ``auto``, date."""
    import torch

    from alter.model.device import arithmetic

    return {"cpu": cpu_name(), "arithmetic": arithmetic("auto", torch.device("cpu")),
            "date": datetime.date.today().isoformat()}


def cpu_name() -> str:
    """The CPU's model name (lscpu's), for the record."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def record(runs: dict[str, dict], out: Path, log: Callable[[str], None] = print, progress: bool = False) -> Baseline:
    """A baseline from the nominal ``runs`` and the spread of every figure under this machine's nuisances."""
    conditions, skipped = nuisances()
    for line in skipped:
        log(f"gate: not measured: {line}")
    measured = measure_all(conditions, out, GATE_SCENARIOS, log, progress)
    base: Figures = {n: figures(m) for n, m in runs.items()}
    diffs = all_differences(runs)
    fig_spread, ord_spread = spreads(base, diffs, measured)
    baseline = Baseline(
        figures=base, spread=fig_spread, orderings=diffs, ordering_spread=ord_spread, nuisances=measured,
        recorded_on={**this_machine(), "not_measured": skipped})
    baseline.holds = {what: ok for what, (ok, _) in orderings(runs, baseline).items()}
    return baseline


def extend(baseline: Baseline, runs: dict[str, dict], out: Path, log: Callable[[str], None] = print,
           progress: bool = False) -> Baseline:
    """The baseline with the gate scenarios of ``runs`` (nominal runs on this machine) added beside the ones
    it holds: their figures and this machine's nuisances' spreads, their orderings and checks gated; their
    figures are not compared (``ungated``) until a machine of the other CPU kind is folded in."""
    names = tuple(runs)
    here = this_machine()
    measured = baseline.nuisances + measure_all(nuisances()[0], out, names, log, progress,
                                                f" ({', '.join(names)}, {here['cpu']})")
    figs = {**baseline.figures, **{n: figures(m) for n, m in runs.items()}}
    diffs = {**baseline.orderings, **all_differences(runs)}
    fig_spread, ord_spread = spreads(figs, diffs, measured)
    why = ("added on one CPU kind: its figures are compared once `alter-sim gate --add-machine` has folded in a "
           "machine of the other kind; its orderings and checks are gated")
    out_baseline = dataclasses.replace(baseline, figures=figs, spread=fig_spread, orderings=diffs,
                                       ordering_spread=ord_spread, nuisances=measured,
                                       ungated={**baseline.ungated, **{n: {**here, "why": why} for n in names}})
    out_baseline.holds = {**baseline.holds,
                          **{what: ok for what, (ok, _) in orderings(runs, out_baseline).items()}}
    return out_baseline


def fold_in(baseline: Baseline, runs: dict[str, dict], name: str) -> Baseline:
    """The baseline with the nominal gate ``runs`` of another machine as one more nuisance (replacing one of
    the same name): its figures stay, each spread widens to cover that machine. The real other CPU kind
    moves figures further than its approximation does (the AMD kind against an Intel baseline)."""
    here = this_machine()
    entry = {"name": name, "condition": {"machine": here["cpu"]}, "arithmetic": here["arithmetic"],
             "figures": {n: figures(m) for n, m in runs.items()}, "orderings": all_differences(runs)}
    measured = [n for n in baseline.nuisances if n["name"] != name] + [entry]
    fig_spread, ord_spread = spreads(baseline.figures, baseline.orderings, measured)
    isa = entry["arithmetic"].get("isa")
    still = {n: u for n, u in baseline.ungated.items() if n not in runs or u.get("arithmetic", {}).get("isa") == isa}
    return dataclasses.replace(baseline, nuisances=measured, spread=fig_spread, ordering_spread=ord_spread,
                               ungated=still)


def _child(argv: list[str]) -> int:
    """Runs in the fresh process ``measure`` starts: the gate under one condition, its figures to JSON."""
    p = argparse.ArgumentParser(prog="python -m scenarios.gate_noise")
    p.add_argument("--out", required=True)
    p.add_argument("--json", required=True)
    p.add_argument("--condition", required=True, help="a Condition as JSON")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--scenarios", nargs="+", default=list(GATE_SCENARIOS))
    args = p.parse_args(argv)
    condition = Condition(**json.loads(args.condition))
    import torch

    from alter.model.device import arithmetic
    from scenarios.blas_threads import single_threaded_blas

    single_threaded_blas()
    if condition.threads is not None:
        torch.set_num_threads(condition.threads)
    runs = run_gate(Path(args.out), log=(lambda s: None) if args.quiet else print, progress=not args.quiet,
                    overrides=condition.overrides(), names=tuple(args.scenarios))
    doc = {"figures": {n: figures(m) for n, m in runs.items()}, "orderings": all_differences(runs),
           "arithmetic": arithmetic(condition.precision or "auto", torch.device("cpu")),
           "runs": {n: m for n, m in runs.items()}}
    Path(args.json).write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "osmesa")
    sys.exit(_child(sys.argv[1:]))
