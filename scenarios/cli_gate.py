"""``alter-sim gate``: the regression gate's command (compare, ``--update``, ``--inject``), its flags checked
before its output directory is remade."""

from __future__ import annotations

import argparse
from pathlib import Path

from sim.output_dir import check_output_dir


def gate_command(args: argparse.Namespace) -> int:
    """Every flag checked before the output directory is (re)made; its marker lists what the gate wrote."""
    from sim.output_dir import fresh_dir, mark

    out = Path(args.out)
    check_output_dir(out, args.overwrite)
    from scenarios import gate_inject, gate_noise

    condition = gate_noise.Condition("as asked", args.sensor_seed, args.threads, args.precision, args.cpu)
    if args.add_machine is not None and (args.update or args.inject or condition != gate_noise.Condition("as asked")):
        raise ValueError("--add-machine runs the nominal gate on this machine: drop --update, --inject and the "
                         "nuisance flags")
    if args.extend is not None:
        _check_extend(args, condition)
    if args.update and condition != gate_noise.Condition("as asked"):
        raise ValueError("--update records the nominal run (and measures the nuisances itself): drop --sensor-seed, "
                         "--threads, --precision and --cpu")
    names = gate_inject.resolve(args.inject) if args.inject else []
    fresh_dir(out)
    try:
        return _gate_inject(args, names) if names else _gate_check(args, condition)
    finally:
        mark(out)


def _gate_check(args: argparse.Namespace, condition) -> int:
    from scenarios import gate, gate_noise

    nominal = condition == gate_noise.Condition("as asked")
    out = Path(args.out)
    names = tuple(args.extend) if args.extend else gate.GATE_SCENARIOS
    runs = (gate.run_gate(out, progress=not args.quiet, names=names) if nominal
            else gate_noise.measure(condition, out, progress=not args.quiet)["runs"])
    if args.extend:
        baseline = gate_noise.extend(gate.load_baseline(), runs, out, progress=not args.quiet)
        gate.write_baseline(baseline)
        for what, (ok, numbers) in gate.orderings(runs, baseline).items():
            print(f"  {'ok  ' if ok else 'FAIL'} {what}: {numbers}")
        print(f"gate: wrote {gate.BASELINE} ({', '.join(names)} added, figures not compared until the other CPU "
              "kind is folded in); commit it")
        return 0
    if args.update:
        return _gate_update(runs, out, args.quiet)
    if args.add_machine is not None:
        baseline = gate_noise.fold_in(gate.load_baseline(), runs, args.add_machine)
        gate.write_baseline(baseline)
        _print_widest(baseline)
        print(f"gate: wrote {gate.BASELINE} ('{args.add_machine}' folded in as a nuisance, {len(baseline.nuisances)} "
              f"in all); commit it")
        return 0
    baseline = gate.load_baseline()
    checks = gate.orderings(runs, baseline)
    for what, (ok, numbers) in checks.items():
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {numbers}")
    current = {n: gate.figures(m) for n, m in runs.items()}
    problems = gate.compare(baseline, current)
    broken = gate.broken(baseline, checks)
    ratio, which = gate.closest(baseline, current)
    print(f"gate: closest to its tolerance: {which} ({ratio:.2f} of it)")
    for p in problems:
        print(f"  REGRESSION {p}")
    for b in broken:
        print(f"  REGRESSION (held in the baseline) {b}")
    print(f"gate: {len(problems)} figure(s) out of tolerance, {len(broken)} ordering(s) broken"
          if problems or broken else "gate: every figure within tolerance, every ordering holds")
    return 1 if problems or broken else 0


def _check_extend(args: argparse.Namespace, condition) -> None:
    from scenarios import gate, gate_noise

    if args.update or args.inject or args.add_machine is not None or condition != gate_noise.Condition("as asked"):
        raise ValueError("--extend records new gate scenarios on this machine: drop --update, --add-machine, "
                         "--inject and the nuisance flags")
    held = gate.load_baseline().figures
    for name in args.extend:
        if name not in gate.GATE_SCENARIOS:
            raise ValueError(f"--extend {name}: not a gate scenario (scenarios/gate.py GATE_SCENARIOS: "
                             f"{', '.join(gate.GATE_SCENARIOS)})")
        if name in held:
            raise ValueError(f"--extend {name}: the baseline holds it already (`make update-baseline` re-records all)")


def _gate_update(runs: dict, out: Path, quiet: bool) -> int:
    from scenarios import gate, gate_noise

    old = _recorded_figures(gate.BASELINE)
    baseline = gate_noise.record(runs, out, progress=not quiet)
    gate.write_baseline(baseline)
    for what, (ok, numbers) in gate.orderings(runs, baseline).items():
        print(f"  {'ok  ' if ok else 'FAIL'} {what}: {numbers}")
    _print_widest(baseline)
    changes = gate.diff_lines(old, baseline.figures)
    print("\n".join(changes) if changes else "gate: the figures are unchanged")
    print(f"gate: wrote {gate.BASELINE} ({len(changes)} figure(s) changed, spreads from "
          f"{len(baseline.nuisances)} nuisance run(s)); commit it with the change")
    return 0


def _print_widest(baseline) -> None:
    """The five widest spreads of a baseline, the figures the gate is least sensitive to."""
    widest = sorted(((s, n, k) for n, f in baseline.spread.items() for k, s in f.items() if s), reverse=True)[:5]
    print("gate: widest spreads: " + "; ".join(f"{n}: {k} {s:.3f}" for s, n, k in widest))


def _recorded_figures(path: Path) -> dict:
    """The figures of a baseline file of any version (none if there is no file)."""
    import json

    return json.loads(path.read_text()).get("figures", {}) if path.is_file() else {}


def _gate_inject(args: argparse.Namespace, names: list[str]) -> int:
    from scenarios import gate, gate_inject

    baseline = gate.load_baseline()
    out = Path(args.out) / "inject"
    results = []
    for i, name in enumerate(names, 1):
        print(f"gate: injected regression {i}/{len(names)}: {name} ({gate_inject.INJECTIONS[name][0]}) ...",
              flush=True)
        r = gate_inject.inject(name, baseline, out, progress=not args.quiet)
        print(f"  {name}: {'caught' if gate_inject.caught(r) else 'NOT CAUGHT'} ({len(r['figures'])} figure(s), "
              f"{len(r['orderings'])} ordering(s){', ' + r['error'] if r['error'] else ''})", flush=True)
        for line in (r["figures"][:5] + r["orderings"]):
            print(f"    {line}")
        results.append(r)
        gate_inject.write_summary(results, out)  # after each: a killed run keeps what finished
    print(gate_inject.summary_md(results))
    missed = [r["name"] for r in results if not gate_inject.caught(r)]
    print(f"gate: {len(results) - len(missed)} of {len(results)} injected regressions fail the gate"
          + (f"; NOT caught: {', '.join(missed)}" if missed else "") + f" (summary: {out / 'summary.md'})")
    return 1 if missed else 0
