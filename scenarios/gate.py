"""The CI regression gate: run the CI-sized scenarios, compare every method's figures with the committed
baseline (``scenarios/ci_baseline.json``) within stated tolerances, and check the orderings ALTER exists
for. ``alter-sim gate --update`` (``make update-baseline``) rewrites the baseline and prints what changed.

Tolerances: a run is deterministic on one machine (same bytes, see ``tests/test_regression_gate.py``);
they absorb what differs between machines (bf16 autocast where the CPU has AMX, fp32 elsewhere; BLAS
kernels), not code changes."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from scenarios.runner import run_scenario
from scenarios.schema import load_scenario

GATE_SCENARIOS = ("ci_forest_to_hill_dropout", "ci_hill_to_forest")
BASELINE = Path(__file__).parent / "ci_baseline.json"
TOLERANCE = {"miou": 0.03, "fraction": 0.15}
"""Largest accepted absolute change: mIoU figures (0..1) and fractions of frames (0..1)."""
MIOU_KEYS = ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15", "miou_10_after_f15", "miou_h_after_f15")


def figures(metrics: dict) -> dict[str, float | None]:
    """The compared numbers of one run, flat: ``method.key`` and ``fault[i].type.window.method.key``."""
    out: dict[str, float | None] = {}
    for name, m in metrics["methods"].items():
        for key in (*MIOU_KEYS, "lidar_fallback_fraction"):
            out[f"{name}.{key}"] = m.get(key)
    for i, w in enumerate(metrics.get("faults", {}).get("windows", [])):
        for part in ("during", "after_15s"):
            for name, m in w[part].items():
                for key in ("miou_h", "lidar_fallback_fraction"):
                    out[f"fault[{i}].{w['type']}.{part}.{name}.{key}"] = m.get(key)
    return out


def tolerance(key: str) -> float:
    return TOLERANCE["fraction"] if key.endswith("fraction") else TOLERANCE["miou"]


def compare(baseline: dict[str, dict], current: dict[str, dict]) -> list[str]:
    """One line per figure that left its tolerance, appeared or disappeared (empty: the gate passes)."""
    problems = []
    for scenario in sorted(set(baseline) | set(current)):
        old, new = baseline.get(scenario, {}), current.get(scenario, {})
        for key in sorted(set(old) | set(new)):
            a, b = old.get(key, "missing"), new.get(key, "missing")
            if isinstance(a, float) and isinstance(b, float):
                if abs(a - b) > tolerance(key) + 1e-9:
                    problems.append(f"{scenario}: {key} {a:.3f} -> {b:.3f} (tolerance {tolerance(key):.2f})")
            elif a != b:
                problems.append(f"{scenario}: {key} {a} -> {b}")
    return problems


def orderings(runs: dict[str, dict]) -> dict[str, tuple[bool, str]]:
    """The behaviours the product exists to check, each with whether it holds and the numbers behind it."""
    out = {}
    for name, m in runs.items():
        for key, when in (("miou_h", ""), ("miou_h_after_f15", " after adaptation")):
            a = m["methods"]["alter"][key]
            for other, label in (("alter_no_adapt", "ALTER w/o adaptation"), ("lidar_only", "LiDAR-only")):
                b = m["methods"][other][key]
                out[f"{name}: ALTER above {label}{when} (mIoU-H)"] = (
                    (a > b, f"{a:.3f} vs {b:.3f}") if a is not None and b is not None
                    else (False, f"no evaluated frame for {key}"))
        for w in m.get("faults", {}).get("windows", []):
            if w["type"] != "camera_dropout":
                continue
            during = w["during"]["alter"]["lidar_fallback_fraction"]
            first, back = (w["switches"]["alter"][k] for k in ("lidar_from_frame", "visual_head_after_s"))
            out[f"{name}: LiDAR fallback within 10 frames of the dropout"] = (
                first is not None and first <= 10 and during >= 0.8,
                f"from frame {first}, {during:.2f} of its frames")
            out[f"{name}: a visual head serves again within 15 s after"] = (
                back is not None and back <= 15.0, f"{back} s after")
    return out


def run_gate(out: Path, log: Callable[[str], None] = print, progress: bool = False) -> dict[str, dict]:
    """Run every gate scenario into ``out/NAME``; returns their metrics by scenario name."""
    runs = {}
    for name in GATE_SCENARIOS:
        log(f"gate: running {name} ...")
        runs[name] = run_scenario(load_scenario(name), out / name, name, progress=progress)
    return runs


def load_baseline(path: Path = BASELINE) -> dict[str, dict]:
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no baseline yet; run `make update-baseline` to record one")
    return json.loads(path.read_text())["figures"]


def write_baseline(runs: dict[str, dict], path: Path = BASELINE) -> None:
    doc = {"about": "CI regression gate baseline: `make update-baseline` rewrites it (scenarios/gate.py)",
           "tolerance": TOLERANCE, "figures": {n: figures(m) for n, m in runs.items()}}
    path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")


def diff_lines(baseline: dict[str, dict], current: dict[str, dict]) -> list[str]:
    """Every figure that changed at all, old -> new."""
    lines = []
    for scenario in sorted(set(baseline) | set(current)):
        old, new = baseline.get(scenario, {}), current.get(scenario, {})
        for key in sorted(set(old) | set(new)):
            if old.get(key) != new.get(key):
                lines.append(f"{scenario}: {key}: {old.get(key)} -> {new.get(key)}")
    return lines
