"""A sweep scored as a corruption benchmark: per method and fault kind, the resilience rate (Robo3D: the metric
under the fault over the clean drive's, averaged over severities) and the corruption error relative to a
reference method (ImageNet-C: the method's summed error 1 - metric over the severities, over the
reference's), each averaged over the scenarios and seeds; a table and a heat map."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from scenarios.methods import LABELS  # noqa: E402
from scenarios.sweep_spec import RunSpec, SweepSpec  # noqa: E402

ADAPTED, UNADAPTED = "alter", "alter_no_adapt"
"""The pair whose difference is adaptation's gain (the same heads, trained online or not)."""


def value(run: dict, method: str, metric: str, window: int | None = None) -> float | None:
    """A method's metric in one run's ``metrics.json``: over the whole evaluation, or in one evaluation window."""
    m = run["methods"].get(method, {})
    if window is not None:
        windows = m.get("windows", [])
        m = windows[window] if window < len(windows) else {}
    return m.get(metric)


def scores(spec: SweepSpec, runs: list[RunSpec], metrics: dict[str, dict], window: int | None = None) -> dict:
    """{"resilience": {method: {kind: rate}}, "corruption_error": {method: {kind: ce}}, "clean": {...}, "gain":
    {kind: ALTER - ALTER w/o adaptation}, ...}, each averaged over the (scenario, seed) pairs whose clean run and
    every severity of that kind finished; ``window``: scored in that evaluation window of each run."""
    r = spec.robustness
    clean = {(x.stem, x.seed): metrics[x.run_id] for x in runs if x.reference and x.run_id in metrics}
    faulted: dict[tuple, dict] = defaultdict(dict)  # (stem, seed, kind) -> severity -> metrics
    for x in runs:
        if not x.reference and x.run_id in metrics:
            values = dict(x.values)
            faulted[(x.stem, x.seed, values[r.kind])][values[r.severity]] = metrics[x.run_id]
    severities = spec.parameters[r.severity]
    methods = spec_methods(clean, faulted)
    rr: dict = defaultdict(lambda: defaultdict(list))
    ce: dict = defaultdict(lambda: defaultdict(list))
    gain: dict = defaultdict(list)
    for (stem, seed, kind), by_sev in faulted.items():
        base = clean.get((stem, seed))
        if base is None or len(by_sev) < len(severities):
            continue
        under = {m: [value(by_sev[s], m, r.metric, window) for s in severities] for m in methods}
        ref = [value(by_sev[s], r.relative_to, r.metric, window) for s in severities]
        for m in methods:
            m_clean = value(base, m, r.metric, window)
            if None in under[m] or not m_clean:
                continue
            rr[m][kind].append(float(np.mean(under[m])) / m_clean)
            if None not in ref and sum(1 - v for v in ref) > 0:
                ce[m][kind].append(sum(1 - v for v in under[m]) / sum(1 - v for v in ref))
        if None not in under.get(ADAPTED, [None]) + under.get(UNADAPTED, [None]):
            gain[kind].append(float(np.mean(under[ADAPTED]) - np.mean(under[UNADAPTED])))
    kinds = list(spec.parameters[r.kind])
    mean = {name: {m: {k: float(np.mean(d[m][k])) for k in kinds if d[m][k]} for m in methods}
            for name, d in (("resilience", rr), ("corruption_error", ce))}
    counts = {m: {k: len(rr[m][k]) for k in kinds} for m in methods}
    clean_mean = {m: float(np.mean([v for c in clean.values() if (v := value(c, m, r.metric, window)) is not None]
                                   or [np.nan])) for m in methods}
    gains = {k: float(np.mean(gain[k])) for k in kinds if gain[k]}
    return {**mean, "pairs": counts, "clean": clean_mean, "kinds": kinds, "methods": methods, "metric": r.metric,
            "relative_to": r.relative_to, "severities": severities, "gain": gains,
            "gain_clean": (clean_mean[ADAPTED] - clean_mean[UNADAPTED]) if gains else None}


def spec_methods(clean: dict, faulted: dict) -> list[str]:
    for d in (*clean.values(), *(m for by in faulted.values() for m in by.values())):
        return list(d["scenario"]["methods"])
    return []


def _mean_over_kinds(row: dict) -> float | None:
    return float(np.mean(list(row.values()))) if row else None


def markdown(spec: SweepSpec, s: dict, where: str = "") -> str:
    """The section of one scoring (``where``: which evaluation window, when scored by window)."""
    r = spec.robustness
    levels = {v: k for k, v in r.levels.items()}
    sev = ", ".join(f"{levels.get(x, x)} ({x:g})" for x in s["severities"])
    lines = [f"## Robustness{': ' + where if where else ''}", "",
             f"Metric: {s['metric']}; severities: {sev}. Resilience rate: the metric under the fault over the clean "
             f"drive's, averaged over the severities; 1 is unaffected. Corruption error: the summed error (1 - "
             f"metric) over the severities relative to {LABELS.get(s['relative_to'], s['relative_to'])}'s under "
             f"the same fault; below 1 is more robust than it. Each averaged over scenarios and seeds.", ""]
    for title, key, summary in (("Resilience rate", "resilience", "mRR"), ("Corruption error", "corruption_error",
                                                                          "mCE")):
        lines += [f"### {title}", "", "| Method | " + " | ".join(s["kinds"]) + f" | {summary} |",
                  "|---|" + "---|" * (len(s["kinds"]) + 1)]
        for m in s["methods"]:
            row = s[key].get(m, {})
            cells = [f"{row[k]:.3f}" if k in row else "-" for k in s["kinds"]]
            overall = _mean_over_kinds(row)
            lines.append(f"| {LABELS[m]} | " + " | ".join(cells) + f" | {overall:.3f} |" if overall is not None
                         else f"| {LABELS[m]} | " + " | ".join(cells) + " | - |")
        lines.append("")
    lines += ["Clean " + s["metric"] + ": " + ", ".join(f"{LABELS[m]} {v:.3f}" for m, v in s["clean"].items()), ""]
    if s["gain"]:
        lines += ["### Adaptation's gain", "",
                  f"{LABELS[ADAPTED]} minus {LABELS[UNADAPTED]} ({s['metric']}, averaged over the severities, "
                  f"scenarios and seeds): what online training on the faulted drive's labels adds to the same "
                  f"starting heads; on the clean drives {s['gain_clean']:+.3f}.", "",
                  "| | " + " | ".join(s["kinds"]) + " |", "|---|" + "---|" * len(s["kinds"]),
                  "| gain | " + " | ".join(f"{s['gain'][k]:+.3f}" if k in s["gain"] else "-" for k in s["kinds"])
                  + " |", ""]
    return "\n".join(lines)


def heat_map(s: dict, path: Path, where: str = "") -> Path:
    """Resilience rate, methods by fault kind."""
    grid = np.array([[s["resilience"].get(m, {}).get(k, np.nan) for k in s["kinds"]] for m in s["methods"]])
    fig, ax = plt.subplots(figsize=(1.0 + 0.62 * len(s["kinds"]), 1.2 + 0.45 * len(s["methods"])))
    im = ax.imshow(grid, cmap="RdYlGn", vmin=0.5, vmax=1.1, aspect="auto")
    for (i, j), v in np.ndenumerate(grid):
        if np.isfinite(v):
            ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=7)
    ax.set_xticks(range(len(s["kinds"])), s["kinds"], rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(s["methods"])), [LABELS[m] for m in s["methods"]], fontsize=8)
    ax.set_title(f"Resilience rate ({s['metric']} under the fault / clean){', ' + where if where else ''}",
                 fontsize=9)
    fig.colorbar(im, ax=ax, fraction=0.03)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
