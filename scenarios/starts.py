"""Methods run from each pretrained head (``Method.each_start``): their figures are the mean of the runs, as the
paper averages its adaptive methods without model selection over each starting model (Sec. V-C); each run's
own figures stay beside the mean under ``starts``."""

from __future__ import annotations

from typing import Any

import numpy as np

from scenarios.methods import START, is_start_run


def average_starts(summary: dict[str, dict]) -> dict[str, dict]:
    """``summary`` (method or start-run name -> figures) with each method's start runs folded into it: the
    mean of every figure over the runs (None where no run has one) and ``starts``, each run's own."""
    out = {m: v for m, v in summary.items() if not is_start_run(m)}
    for m in out:  # the start runs come in head order, as the runner made them
        runs = [summary[m]] + [v for n, v in summary.items() if is_start_run(n) and n.split(START)[0] == m]
        if len(runs) > 1:
            out[m] = {**_mean(runs), "starts": runs}
    return out


def _mean(runs: list[Any]) -> Any:
    first = runs[0]
    if isinstance(first, dict):
        return {k: _mean([r.get(k) for r in runs]) for k in first}
    if all(r == first for r in runs):  # the same in every run (a frame count, a name): kept as it is
        return first
    numbers = [r for r in runs if isinstance(r, int | float) and not isinstance(r, bool)]
    if not numbers:
        return None
    return round(float(np.mean(numbers)), 4)
