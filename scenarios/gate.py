"""The CI regression gate: run the CI-sized scenarios, compare every method's figures with the committed
baseline (``scenarios/ci_baseline.json``) and check the orderings ALTER exists for.

A run is byte-for-byte repeatable on one machine, but its figures move with things that are not
regressions: the sensors' noise seed, torch's thread count, the precision and the CPU's instruction set
(online training amplifies a last-digit difference into hundredths of mIoU). ``alter-sim gate --update``
(``make update-baseline``, see ``gate_noise``) therefore records, beside each figure, how far it moved under
each such nuisance (its spread). A figure fails when it moves more than ``K`` times its spread (at least the
median spread of its method's figures of its kind in the scenario), or more than a small floor where that is
smaller; an ordering (ALTER above a baseline) fails when ALTER falls below
by more than the margin derived the same way from the spread of the difference."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenarios.runner import run_scenario
from scenarios.schema import load_scenario

GATE_SCENARIOS = ("ci_forest_to_hill_dropout", "ci_hill_to_forest", "ci_forest_hill_forest")
SELECTION_SCENARIOS = ("ci_forest_hill_forest",)
"""Gate scenarios with a head per biome pretrained and a route that returns to a biome: there model selection
must lift ALTER clearly (beyond the margin) above ALTER w/o model selection in F15, and serve a biome's head
again soon after returning to it."""
RETURN_WITHIN_S = 5.0
"""How soon after re-entering a biome ALTER must serve again the head that served there before (s)."""
BASELINE = Path(__file__).parent / "ci_baseline.json"
K = 3.0
"""A figure fails beyond this many times its spread under the nuisances."""
FLOOR = {"miou": 0.01, "fraction": 0.05}
"""Smallest tolerance: mIoU figures (0..1) and fractions of frames (0..1)."""
MIOU_KEYS = ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15", "miou_10_after_f15", "miou_h_after_f15")
COMPARED = (("alter_no_adapt", "ALTER w/o adaptation"), ("lidar_only", "LiDAR-only"))
WHEN = (("miou_h", ""), ("miou_h_after_f15", " after adaptation"))

Figures = dict[str, dict[str, float | None]]
"""Scenario name -> flat figure name -> value."""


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


def _pairs(name: str, metrics: dict) -> dict[str, tuple[float | None, float | None]]:
    """Each ordering of a run: ALTER's mIoU-H and the compared method's."""
    m = metrics["methods"]
    out = {f"{name}: ALTER above {label}{when} (mIoU-H)": (m["alter"][key], m[other][key])
           for key, when in WHEN for other, label in COMPARED}
    if name in SELECTION_SCENARIOS:
        out[f"{name}: ALTER clearly above ALTER w/o model selection in the first 15 s of each segment (mIoU-H)"] = (
            m["alter"]["miou_h_f15"], m["alter_no_ms"]["miou_h_f15"])
    return out


def differences(name: str, metrics: dict) -> dict[str, float | None]:
    """ALTER's mIoU-H minus each compared method's, by ordering (positive: ALTER above)."""
    return {what: None if a is None or b is None else round(a - b, 4)
            for what, (a, b) in _pairs(name, metrics).items()}


def all_differences(runs: dict[str, dict]) -> dict[str, float | None]:
    return {k: v for name, m in runs.items() for k, v in differences(name, m).items()}


@dataclass
class Baseline:
    """Committed figures, their spreads under the nuisances and the orderings' differences and spreads.
    A spread of None: the figure was missing (None) in some runs and present in others."""

    figures: Figures
    spread: Figures
    orderings: dict[str, float | None]
    ordering_spread: dict[str, float | None]
    nuisances: list[dict] = field(default_factory=list)
    recorded_on: dict = field(default_factory=dict)
    holds: dict[str, bool] = field(default_factory=dict)
    """Which orderings and fault checks held when the baseline was recorded: the gate fails if one stops."""
    ungated: dict[str, dict] = field(default_factory=dict)
    """Scenarios whose figures are recorded but not compared, with why (added on one CPU kind: the other kind
    may move them beyond spreads measured on this one); their orderings and checks are gated."""

    def tolerance(self, scenario: str, key: str) -> float | None:
        """The largest accepted change of a figure (None: any value, the figure's presence itself varies)."""
        return tolerance(key, self.effective_spread(scenario, key))

    def effective_spread(self, scenario: str, key: str) -> float | None:
        """A figure's own spread, at least the typical spread of its method's figures of its kind."""
        own = self.spread.get(scenario, {}).get(key, 0.0)
        return None if own is None else max(own, self.typical_spread(scenario, key))

    def typical_spread(self, scenario: str, key: str) -> float:
        """The median spread of the figures of the same method and kind in the scenario: a floor under each of
        them, since five nuisance runs can leave a noisy figure unmoved by chance (the Adaptive SVM's
        dropout-window mIoU moved 0.000 in all five and 0.07 under another seed on the AVX2 CPU)."""
        same = [s for k, s in self.spread.get(scenario, {}).items()
                if s is not None and method_of(k) == method_of(key) and floor(k) == floor(key)]
        return float(np.median(same)) if same else 0.0

    def margin(self, what: str) -> float | None:
        """How far ALTER may fall below the other method in an ordering before it fails (None: no margin)."""
        return tolerance("miou", self.ordering_spread.get(what, 0.0))


def method_of(key: str) -> str:
    """The method a flat figure name belongs to (``alter.miou_h``, ``fault[0].dust.during.alter.miou_h``)."""
    return key.split(".")[-2]


def floor(key: str) -> float:
    return FLOOR["fraction"] if key.endswith("fraction") else FLOOR["miou"]


def tolerance(key: str, spread: float | None) -> float | None:
    """``K`` times the spread, at least the floor of the figure's kind."""
    return None if spread is None else max(floor(key), K * spread)


def problems(baseline: Baseline, current: Figures) -> list[tuple[float, str]]:
    """Every figure that left its tolerance (with how far it moved), appeared or disappeared (moved 0)."""
    out = []
    for scenario in sorted((set(baseline.figures) | set(current)) - set(baseline.ungated)):
        old, new = baseline.figures.get(scenario, {}), current.get(scenario, {})
        for key in sorted(set(old) | set(new)):
            a, b = old.get(key, "missing"), new.get(key, "missing")
            tol = baseline.tolerance(scenario, key) if key in old else 0.0
            if isinstance(a, float) and isinstance(b, float):
                if tol is not None and abs(a - b) > tol + 1e-9:
                    out.append((abs(a - b), f"{scenario}: {key} {a:.3f} -> {b:.3f} (tolerance {tol:.3f}: {K:g} x "
                                f"spread {baseline.effective_spread(scenario, key):.3f}, floor {floor(key):.2f})"))
            elif a != b and not (tol is None and a != "missing" and b != "missing"):
                out.append((0.0, f"{scenario}: {key} {a} -> {b}"))
    return out


def compare(baseline: Baseline, current: Figures) -> list[str]:
    """One line per figure that left its tolerance, appeared or disappeared (empty: the gate passes)."""
    return [line for _, line in problems(baseline, current)]


def closest(baseline: Baseline, current: Figures) -> tuple[float, str]:
    """The figure that came nearest its tolerance: its change as a fraction of the tolerance, and its name."""
    best = (0.0, "-")
    for scenario, figs in current.items():
        if scenario in baseline.ungated:
            continue
        for key, b in figs.items():
            a, tol = baseline.figures.get(scenario, {}).get(key), baseline.tolerance(scenario, key)
            if isinstance(a, float) and isinstance(b, float) and tol:
                best = max(best, (round(abs(a - b) / tol, 3), f"{scenario}: {key} {a:.3f} -> {b:.3f}"))
    return best


def orderings(runs: dict[str, dict], baseline: Baseline | None = None) -> dict[str, tuple[bool, str]]:
    """The behaviours the product exists to check, each with whether it holds and the numbers behind it. An
    ordering holds unless ALTER falls below by more than the baseline's margin for it (none: strictly above)."""
    out = {}
    for name, m in runs.items():
        for what, (a, b) in _pairs(name, m).items():
            if a is None or b is None:
                out[what] = (False, "no evaluated frame")
                continue
            margin = (baseline.margin(what) or 0.0) if baseline is not None else 0.0
            d = a - b
            ok = d > margin if " clearly above " in what else d > -margin if margin else d > 0
            verdict = "above" if d > margin else "within noise" if d > -margin or (ok and not margin) else "below"
            out[what] = (ok, f"{a:.3f} vs {b:.3f}: {verdict} (margin {margin:.3f})")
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
        if name in SELECTION_SCENARIOS:
            out.update(_returns_check(name, m))
    return out


def _returns_check(name: str, metrics: dict) -> dict[str, tuple[bool, str]]:
    """Whether ALTER served each biome's earlier head again within ``RETURN_WITHIN_S`` of returning to it."""
    back = metrics["methods"]["alter"].get("returns", [])
    ok = bool(back) and all(r["served_after_s"] is not None and r["served_after_s"] <= RETURN_WITHIN_S for r in back)
    told = "; ".join(f"{r['biome']} at {r['entered_s']:g} s: {r['head'] or 'LiDAR'} after {r['served_after_s']} s"
                     for r in back) or "no return to a biome"
    return {f"{name}: ALTER serves a biome's head again within {RETURN_WITHIN_S:g} s of returning": (ok, told)}


def broken(baseline: Baseline, checks: dict[str, tuple[bool, str]]) -> list[str]:
    """The orderings and fault checks that held in the baseline and fail now, each with its numbers."""
    return [f"{what}: {numbers}" for what, (ok, numbers) in checks.items() if baseline.holds.get(what) and not ok]


def run_gate(out: Path, log: Callable[[str], None] = print, progress: bool = False,
             overrides: dict | None = None, names: tuple[str, ...] = GATE_SCENARIOS) -> dict[str, dict]:
    """Run the gate scenarios (every one by default) into ``out/NAME`` (``overrides`` laid over each
    scenario's fields); returns their metrics by scenario name."""
    runs = {}
    for name in names:
        log(f"gate: running {name} ...")
        runs[name] = run_scenario(load_scenario(name, overrides=overrides), out / name, name, progress=progress)
    return runs


def load_baseline(path: Path = BASELINE) -> Baseline:
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no baseline yet; run `make update-baseline` to record one")
    doc = json.loads(path.read_text())
    if "spread" not in doc:
        raise ValueError(f"{path}: a baseline without spreads (from before the noise-derived gate); "
                         "run `make update-baseline` to record one")
    return Baseline(doc["figures"], doc["spread"], doc["orderings"], doc["ordering_spread"],
                    doc.get("nuisances", []), doc.get("recorded_on", {}), doc.get("holds", {}), doc.get("ungated", {}))


def write_baseline(baseline: Baseline, path: Path = BASELINE) -> None:
    doc = {"about": "CI regression gate baseline: `make update-baseline` rewrites it (scenarios/gate.py, "
                    "scenarios/gate_noise.py); spread: the largest change of each figure under the nuisances",
           "rule": {"k": K, "floor": FLOOR}, "recorded_on": baseline.recorded_on,
           "figures": baseline.figures, "spread": baseline.spread,
           "orderings": baseline.orderings, "ordering_spread": baseline.ordering_spread,
           "holds": baseline.holds, "ungated": baseline.ungated, "nuisances": baseline.nuisances}
    path.write_text(json.dumps(doc, indent=1, sort_keys=True) + "\n")


def diff_lines(old: Figures, new: Figures) -> list[str]:
    """Every figure that changed at all, old -> new."""
    lines = []
    for scenario in sorted(set(old) | set(new)):
        a, b = old.get(scenario, {}), new.get(scenario, {})
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                lines.append(f"{scenario}: {key}: {a.get(key)} -> {b.get(key)}")
    return lines
