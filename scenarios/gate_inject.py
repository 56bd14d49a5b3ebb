"""Proof that the gate can fail: deliberate regressions, each scripted as a change of the gate scenarios'
fields, run through the gate one by one. Every one must fail it (a figure beyond its tolerance or an
ordering that held and no longer does); one that passes is a gate that cannot see that regression."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from scenarios.gate import Baseline, broken, figures, orderings, problems, run_gate

INJECTIONS: dict[str, tuple[str, dict]] = {
    "no_training": ("no optimizer step online (training.steps_per_cycle 0)", {"training": {"steps_per_cycle": 0}}),
    "no_model_selection": ("ALTER keeps one head (selection.model_selection false)",
                           {"selection": {"model_selection": False}}),
    "nearest_head_ignored": ("inference serves the head published last, not the nearest (selection.serve latest)",
                             {"selection": {"serve": "latest"}}),
    "label_delay_0s": ("labels from the map as it stands when the image is taken (labels.delay_s 0)",
                       {"labels": {"delay_s": 0.0}}),
    "label_delay_30s": ("labels 30 s late, from a map that has moved on (labels.delay_s 30)",
                        {"labels": {"delay_s": 30.0}}),
    "no_lidar_fallback": ("a head serves every frame, the camera failed or not (selection.lidar_fallback false)",
                          {"selection": {"lidar_fallback": False}}),
    "no_planarity": ("the cost without its planarity term (labels.planarity_scale 0)",
                     {"labels": {"planarity_scale": 0.0}}),
}
"""Name -> (what it breaks, the scenario fields that break it)."""


def resolve(names: list[str]) -> list[str]:
    """The injections named (``all``: every one), checked."""
    if "all" in names:
        return list(INJECTIONS)
    unknown = [n for n in names if n not in INJECTIONS]
    if unknown:
        raise ValueError(f"--inject: unknown regression {', '.join(unknown)} (known: all, {', '.join(INJECTIONS)})")
    return list(dict.fromkeys(names))


def inject(name: str, baseline: Baseline, out: Path, log: Callable[[str], None] = print,
           progress: bool = False) -> dict:
    """Run the gate with one injected regression; what caught it (empty lists and no error: nothing did). A
    gate run that fails with an error (the regression leaves too few labels to pretrain, say) fails the gate
    too, as it would fail ``make test``."""
    result = {"name": name, "what": INJECTIONS[name][0], "figures": [], "orderings": [], "error": None}
    try:
        runs = run_gate(out / name, log=log, progress=progress, overrides=INJECTIONS[name][1])
    except (ValueError, RuntimeError) as exc:
        return {**result, "error": f"the gate run failed: {exc}"}
    found = sorted(problems(baseline, {n: figures(m) for n, m in runs.items()}), reverse=True)
    return {**result, "figures": [line for _, line in found], "orderings": broken(baseline, orderings(runs, baseline))}


def caught(result: dict) -> bool:
    return bool(result["figures"] or result["orderings"] or result["error"])


def summary_md(results: list[dict]) -> str:
    """A Markdown table: each injection, whether the gate failed, and the figures (largest change first) and
    orderings that caught it."""
    lines = ["| injected regression | gate | figures out of tolerance | orderings broken | largest changes |",
             "|---|---|---|---|---|"]
    for r in results:
        verdict = "fails (caught)" if caught(r) else "**passes (not caught)**"
        largest = r["error"] or "; ".join(r["figures"][:3]) or "-"
        lines.append(f"| `{r['name']}`: {r['what']} | {verdict} | {len(r['figures'])} | {len(r['orderings'])} | "
                     f"{largest} |")
    return "\n".join(lines) + "\n"


def write_summary(results: list[dict], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "summary.md").write_text(summary_md(results))
