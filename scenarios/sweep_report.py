"""A sweep's figures over seeds: per scenario and point of the grid, each method's mean, standard deviation and
95% interval, with ALTER's orderings marked where the intervals separate (``sweep.md``, ``results.json``),
and a plot per swept parameter (``plots/PARAMETER.png``)."""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from scenarios.methods import LABELS, METHODS, REFERENCES  # noqa: E402
from scenarios.sweep_spec import RunSpec, SweepSpec  # noqa: E402
from scenarios.tables import METRIC_NAMES, ORDERING_LEGEND, UNRANKED, cell, interval, ordering_mark, provenance  # noqa: E402
from sim.output_dir import JSON_KEY  # noqa: E402

SHOWN = ("miou_h", "miou_10", "miou_h_f15")
"""The metrics ``sweep.md`` tabulates (every scored one is in ``results.json``)."""
SCORED = ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15", "miou_10_after_f15", "miou_h_after_f15",
          "lidar_fallback_fraction")


def finished(runs: list[RunSpec], out: Path) -> dict[str, dict]:
    """The metrics of every run of ``runs`` that has them, by run id."""
    got = {}
    for r in runs:
        path = out / "runs" / r.run_id / "metrics.json"
        if path.is_file():
            got[r.run_id] = json.loads(path.read_text())
    return got


def aggregate(runs: list[RunSpec], metrics: dict[str, dict]) -> dict:
    """Per variant (scenario and grid point): its values and, per method and metric, the seeds' values and
    their summary."""
    groups: dict[str, list[RunSpec]] = defaultdict(list)
    for r in runs:
        groups[r.variant].append(r)
    out = {}
    for variant, members in groups.items():
        done = [metrics[r.run_id] for r in members if r.run_id in metrics]
        methods = done[0]["scenario"]["methods"] if done else []
        per: dict = {}
        for m in methods:
            for key in SCORED:
                vals = [d["methods"][m][key] for d in done if d["methods"][m].get(key) is not None]
                if vals:
                    ci = interval(vals)
                    per.setdefault(m, {})[key] = {"values": vals, "mean": float(np.mean(vals)),
                                                  "std": float(np.std(vals)), "ci95": ci}
        first = members[0]
        out[variant] = {"scenario": first.stem, "values": dict(first.values), "reference": first.reference,
                        "seeds": len(done), "of": len(members), "methods": per}
    return out


def _variant_label(v: dict) -> str:
    if v["reference"]:
        return "reference"
    return ", ".join(f"{p} = {json.dumps(x) if not isinstance(x, str) else x}" for p, x in v["values"].items()) \
        or "(as written)"


def _table(variants: list[dict], metric: str) -> list[str]:
    methods = list(dict.fromkeys(m for v in variants for m in v["methods"]))
    if not any(metric in v["methods"].get(m, {}) for v in variants for m in methods):
        return []
    lines = [f"| {METRIC_NAMES[metric]} | " + " | ".join(LABELS[m] for m in methods) + " |",
             "|---|" + "---|" * len(methods)]
    for v in variants:
        cells = []
        for m in methods:
            vals = v["methods"].get(m, {}).get(metric, {}).get("values", [])
            ranked = m not in ("alter", *REFERENCES) and metric not in UNRANKED and "alter" in v["methods"]
            alter = v["methods"].get("alter", {}).get(metric, {}).get("values", [])
            cells.append(cell(vals, ordering_mark(alter, vals) if ranked else ""))
        seeds = f"{v['seeds']} seed" + ("" if v["seeds"] == 1 else "s")
        lines.append(f"| {_variant_label(v)} ({seeds}) | " + " | ".join(cells) + " |")
    return [*lines, ""]


def sweep_markdown(spec: SweepSpec, agg: dict, metrics: dict[str, dict], total: int, failed: dict[str, str],
                   wall_s: float | None) -> str:
    by_scenario: dict[str, list[dict]] = defaultdict(list)
    for v in agg.values():
        by_scenario[v["scenario"]].append(v)
    runs = list(metrics.values())
    head = [f"# Sweep {spec.name}", "", spec.description.strip(), "",
            f"{len(metrics)} of {total} runs finished" + (f", {len(failed)} failed" if failed else "") +
            (f"; {wall_s:.0f} s of wall time in this invocation" if wall_s is not None else "") + ". " +
            (provenance(runs) if runs else ""), ""]
    body: list[str] = []
    for stem, variants in by_scenario.items():
        body += [f"## {stem}", ""]
        for metric in SHOWN:
            body += _table(variants, metric)
    if failed:
        body += ["## Failed runs", "", *(f"- `{k}`: {v.splitlines()[0]}" for k, v in sorted(failed.items())), ""]
    return "\n".join(head + body + [ORDERING_LEGEND, ""])


def parameter_plots(spec: SweepSpec, agg: dict, folder: Path, metric: str = "miou_h") -> list[Path]:
    """For each swept parameter, ``metric`` against its values, one panel per scenario and a line per method
    (the mean over seeds and the other parameters' values; bars: their standard deviation)."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    stems = list(dict.fromkeys(v["scenario"] for v in agg.values()))
    for param, values in spec.parameters.items():
        fig, axes = plt.subplots(1, len(stems), figsize=(4.2 * len(stems), 3.4), squeeze=False, sharey=True)
        labels = [x if isinstance(x, str) else json.dumps(x) for x in values]
        numeric = all(isinstance(x, int | float) and not isinstance(x, bool) for x in values)
        xs = np.asarray(values, float) if numeric else np.arange(len(values))
        for ax, stem in zip(axes[0], stems, strict=True):
            _panel(ax, [v for v in agg.values() if v["scenario"] == stem and not v["reference"]], param, values,
                   xs, metric)
            ax.set_title(stem, fontsize=9)
            ax.set_xlabel(param)
            if not numeric:
                ax.set_xticks(xs, labels, rotation=40, ha="right", fontsize=7)
        axes[0][0].set_ylabel(f"{METRIC_NAMES[metric]}\n(mean ± std over seeds, other parameters)", fontsize=8)
        drawn = next((ax for ax in axes[0] if ax.get_legend_handles_labels()[0]), None)
        if drawn is not None:  # a scenario with no finished run yet draws an empty panel
            axes[0][-1].legend(*drawn.get_legend_handles_labels(), fontsize=7, loc="best")
        fig.tight_layout()
        path = folder / f"{param}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def _panel(ax, variants: list[dict], param: str, values: list, xs: np.ndarray, metric: str) -> None:
    methods = list(dict.fromkeys(m for v in variants for m in v["methods"]))
    for m in methods:
        means, spreads = [], []
        for x in values:
            got = [y for v in variants if json.dumps(v["values"].get(param)) == json.dumps(x)
                   for y in v["methods"].get(m, {}).get(metric, {}).get("values", [])]
            means.append(np.mean(got) if got else np.nan)
            spreads.append(np.std(got) if len(got) > 1 else 0.0)
        ax.errorbar(xs, means, yerr=spreads, marker="o", ms=3, capsize=2, lw=1.2,
                    color=METHODS[m].colour, label=LABELS[m])
    ax.grid(alpha=0.3)


def results_json(spec: SweepSpec, agg: dict, total: int, failed: dict[str, str]) -> str:
    return json.dumps({JSON_KEY: "alter-sim", "sweep": spec.name, "runs": total, "failed": failed,
                       "variants": agg}, indent=1) + "\n"
