"""Two sweeps of the tables, cell by cell: whether each figure moved beyond its seed spread.

A cell moved when the 95% interval of the difference of its means (Welch's, over the seeds of each sweep)
excludes zero and the difference exceeds ``FLOOR`` (the gate's smallest mIoU tolerance): two sweeps of
unchanged behaviour then differ in about one cell in twenty by chance, and a cell with no spread at all
(a fallback share of exactly 0.512) is not called moved for a last-digit change.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from scenarios.methods import LABELS
from scenarios.tables import mean_std

FLOOR = 0.01


@dataclass(frozen=True)
class Cell:
    """One figure of one method in both sweeps (values per seed)."""

    table: str
    method: str
    figure: str
    old: tuple[float, ...]
    new: tuple[float, ...]

    @property
    def delta(self) -> float:
        return float(np.mean(self.new) - np.mean(self.old))

    @property
    def interval(self) -> tuple[float, float]:
        """95% interval of the difference of means (Welch); a point when neither sweep has spread."""
        a, b = np.asarray(self.old), np.asarray(self.new)
        va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
        se = float(np.sqrt(va + vb))
        if se == 0.0:
            return self.delta, self.delta
        dof = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
        half = float(stats.t.ppf(0.975, dof)) * se
        return self.delta - half, self.delta + half

    @property
    def moved(self) -> bool:
        lo, hi = self.interval
        return abs(self.delta) > FLOOR and (lo > 0 or hi < 0)


def cells(old: dict, new: dict) -> list[Cell]:
    """Every cell both sweeps hold (``tables.json``: table -> method -> figure -> values per seed), with at
    least two seeds on each side."""
    out = []
    for table, methods in old.items():
        for method, figures in methods.items():
            for figure, values in figures.items():
                other = new.get(table, {}).get(method, {}).get(figure)
                if other is None or len(values) < 2 or len(other) < 2 or None in values or None in other:
                    continue
                out.append(Cell(table, method, figure, tuple(values), tuple(other)))
    return out


def compare_md(old_path: Path, new_path: Path) -> str:
    """A Markdown summary: how many cells moved, and each cell's old and new mean ± std (population std,
    as in tables.md; the interval uses the sample variances)."""
    found = cells(json.loads(old_path.read_text()), json.loads(new_path.read_text()))
    moved = [c for c in found if c.moved]
    lines = [f"{len(found)} cells compared, {len(moved)} moved beyond their seed spread (95% interval of the "
             f"difference of means excludes 0 and |difference| > {FLOOR}).", "",
             "| table | method | figure | before | after | difference (95% interval) | moved |",
             "|---|---|---|---|---|---|---|"]
    for c in found:
        lo, hi = c.interval
        lines.append(f"| {c.table.split(':')[0]} | {LABELS.get(c.method, c.method)} | {c.figure} | "
                     f"{mean_std(c.old)} | {mean_std(c.new)} | {c.delta:+.3f} ({lo:+.3f}, {hi:+.3f}) | "
                     f"{'**yes**' if c.moved else 'no'} |")
    return "\n".join(lines) + "\n"


