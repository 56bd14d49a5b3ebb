"""``alter-sim tables``: the catalog over K seeds on W local processes (or Ray), then the paper's Tables I-III with the
mean, standard deviation and 95% interval over seeds, and the paper's orderings marked where the intervals
separate. Every run lands atomically in its own directory and a run whose ``metrics.json`` exists is never
redone, so an interrupted sweep resumes where it stopped."""

from __future__ import annotations

import contextlib
import json
import os
from collections import Counter
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats

from scenarios.methods import LABELS, REFERENCES
from scenarios.paper_tables import beside_paper, beside_paper_lines
from scenarios.schema import load_scenario
from sim.output_dir import mark

TABLES = {
    "Table I: new environments (45 s adaptation, 30 s evaluated)":
        (("forest_seq1", "forest_seq2", "hill_seq1", "hill_seq2"), ("miou_10", "miou_h")),
    "Table II: domain shift between environments, whole run and first 15 s of each (F15)":
        (("forest2_to_hill2", "hill2_to_forest2"), ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15")),
    "Table III: camera dropout (View Drop, 20 s and 50 s), whole run and first 15 s (F15)":
        (("forest2_dropout", "hill2_dropout"), ("miou_10", "miou_h", "miou_10_f15", "miou_h_f15",
                                                "lidar_fallback_fraction")),
}
ENSEMBLE_TABLE = {
    "Ensemble at work: out and back, a biome seen for the first time, fog rolling in (not in the paper)":
        (("forest_hill_forest", "forest_desert_forest", "forest2_fog"), ("miou_h", "miou_h_f15", "miou_h_after_f15")),
}
"""``--ensemble``: the catalog's model-selection scenarios, beside the paper's three."""
SEQUENCE_TABLE = {
    "Adaptation within a biome: sequence 2 from a head pretrained on sequence 1 (not in the paper)":
        (("forest2_from_forest1", "hill2_from_hill1"), ("miou_h", "miou_h_f15", "miou_h_after_f15")),
}
"""``--sequences``: what online training adds on a biome's other sequence (its own light, season and objects)."""


def chosen_tables(ensemble: bool = False, sequences: bool = False) -> dict:
    """The paper's three tables, with the ensemble's and the sequences' where asked for."""
    return {**TABLES, **(ENSEMBLE_TABLE if ensemble else {}), **(SEQUENCE_TABLE if sequences else {})}
METRIC_NAMES = {"miou_10": "mIoU-10", "miou_h": "mIoU-H", "miou_10_f15": "mIoU-10 F15", "miou_h_f15": "mIoU-H F15",
                "miou_h_after_f15": "mIoU-H after F15", "lidar_fallback_fraction": "LiDAR share"}
UNRANKED = ("lidar_fallback_fraction",)
"""Metrics where neither direction is better: no ordering is marked."""


@dataclass(frozen=True)
class Sweep:
    """What a sweep runs, kept in its ``sweep.json`` so that a resumed sweep runs the same thing."""

    seeds: int = 3
    seeds_of: dict[str, int] = field(default_factory=dict)
    """More (or fewer) seeds for the named scenarios (file stems), e.g. the shifts' 5."""
    profile: str | None = None
    """The selection profile of every run (a name in ``scenarios/selection`` or a path); None: each
    scenario's own."""
    recipe: str | None = None
    """The training recipe of every run (a name in ``scenarios/recipes`` or a path); None: each scenario's own."""

    def seeds_for(self, name: str) -> int:
        return self.seeds_of.get(Path(name).stem, self.seeds)

    def overrides(self) -> dict | None:
        over = {section: {key: getattr(self, key)} for key, (section, _) in SWEEP_SETTINGS.items()
                if getattr(self, key) is not None}
        return over or None

    def validate(self, names: list[str]) -> None:
        """Every scenario loads under this sweep's profile and recipe (one that does not fit fails here)."""
        for n in names:
            load_scenario(n, overrides=self.overrides())

    def record(self, out: Path) -> None:
        """Write ``sweep.json``; refuse a sweep whose profile or recipe differs from the runs already in ``out``."""
        _refuse_other_settings(out, self)
        out.mkdir(parents=True, exist_ok=True)
        (out / "sweep.json").write_text(json.dumps(asdict(self), indent=2) + "\n")
        mark(out)  # listed at once: a sweep still running (or killed) may be resumed or tabled


SWEEP_SETTINGS = {"profile": ("selection", "--profile"), "recipe": ("training", "--recipe")}
"""A sweep's settings laid over every run: the scenario section each sets, and its flag."""


def _setting_name(value: str | None) -> str:
    return value or "(each scenario its own)"


def recorded_sweep(out: Path) -> Sweep | None:
    path = out / "sweep.json"
    if not path.is_file():
        return None
    try:
        raw = json.loads(path.read_text())
        return Sweep(int(raw["seeds"]), {k: int(v) for k, v in raw["seeds_of"].items()}, raw["profile"],
                     raw.get("recipe"))
    except (ValueError, KeyError, TypeError, AttributeError):
        raise ValueError(f"{path}: not the record of an `alter-sim tables` sweep (another command's output?); "
                         f"use another --out") from None


def _refuse_other_settings(out: Path, sweep: Sweep) -> None:
    """The runs in ``out`` were made under another profile or recipe: ``sweep.json`` says so, or, in a sweep
    from before it was written, a run that names another one (or none) while one is asked for."""
    before = recorded_sweep(out)
    runs = None
    for key, (section, flag) in SWEEP_SETTINGS.items():
        want = getattr(sweep, key)
        if before is not None:
            clash, other = getattr(before, key) != want, getattr(before, key)
        elif want is None:
            clash, other = False, None
        else:
            if runs is None:
                runs = [json.loads(m.read_text())["scenario"] for m in (out / "runs").glob("*/metrics.json")]
            named = {r.get(section, {}).get(key) for r in runs} - {want}
            clash, other = bool(named), next(iter(sorted(named, key=str)), None)
        if clash:
            raise ValueError(f"{flag} {_setting_name(want)}: the runs in {out} were made with {key} "
                             f"{_setting_name(other)}; use another --out")


def resume_sweep(out: Path, seeds: int | None, seeds_of: dict[str, int], profile: str | None,
                 recipe: str | None = None) -> Sweep:
    """The sweep a ``--resume`` or ``--tables-only`` continues: the recorded one, with a seed count given here
    taking its place and ``seeds_of`` laid over its own; a different profile or recipe is refused."""
    before = recorded_sweep(out)
    if before is None:
        sweep = Sweep(seeds or 3, seeds_of, profile, recipe)
        _refuse_other_settings(out, sweep)
        return sweep
    _refuse_other_settings(out, Sweep(profile=before.profile if profile is None else profile,
                                      recipe=before.recipe if recipe is None else recipe))
    return Sweep(seeds or before.seeds, {**before.seeds_of, **seeds_of}, before.profile, before.recipe)


def _threads(workers: int) -> int:
    return max(1, (os.cpu_count() or 2) // workers)


def run_tables(sweep: Sweep, workers: int, out: Path, log=print, tables: dict | None = None,
               run: bool = True, backend=None) -> Path:
    """Run what is missing, then write ``tables.md`` and ``tables.json`` in ``out``. ``tables`` maps a
    title to (scenario names or paths, metric keys); the paper's three by default. ``run=False`` writes
    the tables of the runs done so far (a sweep still under way), saying how many are missing."""
    tables = TABLES if tables is None else tables
    over = sweep.overrides()
    names = table_scenarios(tables)
    sweep.validate(names)  # a profile that does not fit a scenario fails before anything runs
    if run:
        sweep.record(out)
    # seed by seed: an interrupted sweep has every scenario at the same number of seeds, give or take one
    todo = [(n, s, out / "runs" / f"{Path(n).stem}-seed{s}") for s in range(max(map(sweep.seeds_for, names)))
            for n in names if s < sweep.seeds_for(n)]
    missing = [t for t in todo if not (t[2] / "metrics.json").is_file()]
    log(f"tables: {len(todo) - len(missing)} of {len(todo)} runs done already, {len(missing)} to run on {workers} "
        f"process(es)" if run else f"tables: {len(todo) - len(missing)} of {len(todo)} runs done; tables of those")
    if run and missing:
        _run_missing(missing, workers, over, log, backend)
    return write_tables(todo, out, tables)


def table_scenarios(tables: dict) -> list[str]:
    return sorted({n for scen, _ in tables.values() for n in scen})


def _run_missing(missing: list[tuple[str, int, Path]], workers: int, over: dict | None, log, backend) -> None:
    """On the sweep executor (``scenarios/sweep_exec.py``): each set of pretrained heads once, then the runs,
    seed by seed in submission order, streamed back as they finish."""
    from scenarios.sweep_backends import LocalBackend
    from scenarios.sweep_exec import execute
    from scenarios.sweep_spec import RunSpec

    runs = [RunSpec(n, s, (), over or {}, d.name) for n, s, d in missing]
    with LocalBackend(workers) if backend is None else contextlib.nullcontext(backend) as used:
        result = execute(runs, missing[0][2].parent.parent, used, _threads(workers), log, progress=False)
    if result.failed:
        raise RuntimeError(f"tables: {len(result.failed)} run(s) failed ({', '.join(sorted(result.failed))}); the "
                           f"errors are in errors/; the rest are kept: --resume runs those again")


def interval(vals: list[float]) -> tuple[float, float] | None:
    """The 95% interval of the mean over seeds (Student's t); None below two seeds."""
    if len(vals) < 2:
        return None
    half = stats.t.ppf(0.975, len(vals) - 1) * np.std(vals, ddof=1) / np.sqrt(len(vals))
    return float(np.mean(vals) - half), float(np.mean(vals) + half)


def ordering_mark(alter: list[float], other: list[float]) -> str:
    """The paper's ordering (ALTER above the other method) where the 95% intervals separate: '▲' it holds,
    '▼' reversed; '' where they overlap, or with fewer than two seeds."""
    a, o = interval(alter), interval(other)
    if a is None or o is None:
        return ""
    return "▲" if a[0] > o[1] else "▼" if a[1] < o[0] else ""


def mean_std(vals) -> str:
    """A cell's mean ± standard deviation over seeds (population std), as every table writes it; a single
    seed's value alone (it has no spread to show)."""
    if len(vals) == 1:
        return f"{vals[0]:.3f}"
    return f"{np.mean(vals):.3f} ± {np.std(vals):.3f}"


def cell(vals: list[float], mark: str) -> str:
    if not vals:
        return "-"
    ci = interval(vals)
    span = f" [{ci[0]:.3f}, {ci[1]:.3f}]" if ci is not None else ""
    return f"{mean_std(vals)}{span}{' ' + mark if mark else ''}"


def _table_lines(title: str, scenarios: tuple, metrics: tuple, results: dict, data: dict) -> list[str]:
    ran = [s for s in scenarios if results.get(s)]
    if not ran:
        return [f"## {title}", "", "No runs yet.", ""]
    methods = results[ran[0]][0]["scenario"]["methods"]
    seeds = sorted({len(results.get(s, [])) for s in scenarios})
    columns = [*scenarios, ALL] if len(scenarios) > 1 else list(scenarios)
    head = " | ".join(f"{Path(s).stem} {METRIC_NAMES[m]}" for s in columns for m in metrics)
    lines = [f"## {title}", "", f"Seeds: {' / '.join(map(str, seeds))}.", "",
             f"| Method | {head} |", "|---|" + "---|" * (len(columns) * len(metrics))]

    def by_seed(method: str, s: str, m: str) -> dict[int, float]:
        return {r.get("seed", i): r["methods"][method][m] for i, r in enumerate(results.get(s, []))
                if method in r["methods"] and r["methods"][method].get(m) is not None}

    def values(method: str, s: str, m: str) -> list[float]:
        if s != ALL:
            return list(by_seed(method, s, m).values())
        each = [by_seed(method, x, m) for x in scenarios]  # a seed counts once every scenario has its figure
        return [float(np.mean([e[k] for e in each])) for k in sorted(set.intersection(*(set(e) for e in each)))]

    for method in methods:
        cells = []
        for s in columns:
            for m in metrics:
                vals = values(method, s, m)
                data.setdefault(title, {}).setdefault(method, {})[f"{s}.{m}"] = vals
                ranked = method not in ("alter", *REFERENCES) and m not in UNRANKED and "alter" in methods
                cells.append(cell(vals, ordering_mark(values("alter", s, m), vals) if ranked else ""))
        lines.append(f"| {LABELS[method]} | " + " | ".join(cells) + " |")
    beside = beside_paper(tuple(scenarios), tuple(metrics), data.get(title, {}))
    if beside:
        data.setdefault("beside the paper", {})[title] = beside
    return lines + ["", ORDERING_LEGEND, "", *beside_paper_lines(beside)]


ALL = "all"
"""The column of a table's scenarios taken together: per seed, the mean over every scenario run at that seed."""
ORDERING_LEGEND = ("Cells: mean ± standard deviation over seeds (population, ddof 0) [95% interval of the mean, "
                   "Student's t from the sample standard deviation]. ▲: ALTER's interval "
                   "lies above this method's (the paper's ordering holds, separated); ▼: below it (reversed, "
                   "separated); no mark: the intervals overlap. 'all': per seed, the mean over the table's scenarios.")


def write_tables(todo: list[tuple[str, int, Path]], out: Path, tables: dict) -> Path:
    results: dict[str, list[dict]] = {}
    done = [(name, d) for name, _, d in todo if (d / "metrics.json").is_file()]
    for name, d in done:
        results.setdefault(name, []).append(json.loads((d / "metrics.json").read_text()))
    lines: list[str] = []
    data: dict = {}
    for title, (scenarios, metrics) in tables.items():
        lines += _table_lines(title, scenarios, metrics, results, data)
    runs = [r for rs in results.values() for r in rs]
    partial = (f" **Partial: {len(done)} of {len(todo)} runs done; the sweep is still under way.**"
               if len(done) < len(todo) else "")
    said = f"{provenance(runs)} {selection_used(runs)}" if runs else "No run has finished yet."
    text = f"# ALTER in simulation: Tables I-III\n\nOver seeds, per table below. {said}{partial}\n\n" + "\n".join(lines)
    (out / "tables.md").write_text(text)
    (out / "tables.json").write_text(json.dumps(data, indent=2) + "\n")
    return out / "tables.md"


def selection_used(runs: list[dict]) -> str:
    """The model-selection thresholds the runs used (a sweep may set one profile for all)."""
    used = Counter((r["scenario"]["selection"].get("profile") or "paper defaults", r["scenario"]["selection"]["cd_new"],
                    r["scenario"]["selection"]["cd_lidar"]) for r in runs)
    return "Model selection: " + "; ".join(f"{p} (CD_new {a:g}, CD_LiDAR {b:g}; {n} runs)"
                                           for (p, a, b), n in sorted(used.items())) + "."


def provenance(runs: list[dict]) -> str:
    """Which code the runs came from (``metrics.json`` ``code``: the fingerprint of the source that shapes a
    run), flagged when a resumed sweep mixes versions."""
    counts = Counter(r.get("code", "unrecorded") for r in runs)
    if len(counts) == 1:
        return f"Every run from code {next(iter(counts))}."
    listed = ", ".join(f"{c} ({n} runs)" for c, n in sorted(counts.items()))
    return f"**Warning: the runs come from {len(counts)} versions of the code: {listed}.**"
