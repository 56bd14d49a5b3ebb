"""The paper's Tables I-III as data (``paper_tables.yaml``), and each method's figures beside them: per table,
the mean of its cells here and in the paper over the cells the paper prints, and how many lie within 0.10."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from scenarios.methods import LABELS
from sim.yaml_file import read_mapping

PAPER_FILE = Path(__file__).parent / "paper_tables.yaml"
WITHIN = 0.10
"""How near the paper a cell counts as at its level."""


@lru_cache(maxsize=1)
def _paper() -> dict:
    return read_mapping(PAPER_FILE, "paper tables", "paper tables")


def paper_cells() -> dict[tuple[str, str, str], float]:
    """(scenario, metric, method) -> the paper's value."""
    raw = _paper()
    return {(scenario, metric, method): float(v)
            for scenario, entry in raw["cells"].items()
            for method, values in entry["methods"].items()
            for metric, v in zip(entry["metrics"], values, strict=True)}


def paper_rows() -> dict[str, str]:
    """Our method -> the paper's row that stands beside it."""
    return dict(_paper()["rows"])


def beside_paper(scenarios: tuple, metrics: tuple, ours: dict[str, dict[str, list[float]]]) -> dict[str, dict]:
    """Per method the paper prints in these cells: our mean (over seeds, then cells) and the paper's over the same
    cells, their difference and the cells within ``WITHIN``. ``ours``: method -> "scenario.metric" -> seeds' values."""
    paper, out = paper_cells(), {}
    for method, cells in ours.items():
        pairs = [(float(np.mean(cells[f"{s}.{m}"])), paper[(s, m, method)]) for s in scenarios for m in metrics
                 if (s, m, method) in paper and cells.get(f"{s}.{m}")]
        if pairs:
            here, there = (float(np.mean(x)) for x in zip(*pairs, strict=True))
            out[method] = {"ours": round(here, 3), "paper": round(there, 3), "difference": round(here - there, 3),
                           "within": sum(abs(a - b) <= WITHIN for a, b in pairs), "cells": len(pairs)}
    return out


def beside_paper_lines(rows: dict[str, dict]) -> list[str]:
    """The markdown of ``beside_paper``'s figures."""
    if not rows:
        return []
    names = paper_rows()
    lines = ["Beside the paper (the mean over the cells the paper prints, each cell first averaged over seeds):", "",
             f"| Method | paper's row | here | paper | difference | cells within {WITHIN:.2f} |",
             "|---|---|---|---|---|---|"]
    lines += [f"| {LABELS[m]} | {names.get(m, '-')} | {r['ours']:.3f} | {r['paper']:.3f} | {r['difference']:+.3f} | "
              f"{r['within']} of {r['cells']} |" for m, r in rows.items()]
    return lines + [""]
