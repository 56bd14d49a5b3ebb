"""How far apart sensor logs lie in the embedding space that ALTER's model selection works in: the cosine
distance between a query of a few consecutive frames of one log and the bank (all frames) of another, as
``Ensemble.for_training`` and ``for_inference`` compute it. It tells whether the thresholds CD_new (spawn a
head) and CD_LiDAR (fall back) separate the domains of some data with some encoder: the paper tuned them on its
own encoder and data (ALTER-NOTES.md section 5.1)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from alter.log import SensorLog
from alter.model.ensemble import cosine_distance
from alter.model.frame_cache import FrameCache


@dataclass(frozen=True)
class Spread:
    """Cosine distances of every query window of one log to another log's bank (dimensionless, [0, 1])."""

    minimum: float
    median: float
    maximum: float
    windows: int

    def as_dict(self) -> dict:
        return {"min": self.minimum, "median": self.median, "max": self.maximum, "windows": self.windows}


def log_embeddings(log: SensorLog, cache: FrameCache, every: int = 1,
                   progress: Callable[[int, int], None] | None = None) -> torch.Tensor:
    """(N,1280) L2-normalised embeddings of every ``every``-th image of a log, through ``cache``'s encoder
    and model input (the same crop and precision a learner uses)."""
    if every < 1:
        raise ValueError(f"every must be at least 1, got {every}")
    picks = range(0, len(log.camera["t"]), every)
    if len(picks) == 0:
        raise ValueError(f"{log.path}: the log has no camera images")
    out = []
    for k, i in enumerate(picks):
        out.append(cache.encode(log.image(i)).embedding)
        if progress is not None:
            progress(k + 1, len(picks))
    return torch.stack(out)


def query_spread(query: torch.Tensor, bank: torch.Tensor, window: int, step: int) -> Spread:
    """Distances of every ``window`` consecutive query rows (starting each ``step`` rows) to the bank; a
    query shorter than the window is one window."""
    if window < 1 or step < 1:
        raise ValueError(f"window and step must be at least 1, got {window} and {step}")
    starts = range(0, max(len(query) - window, 0) + 1, step)
    cds = np.array([cosine_distance(query[s:s + window], bank) for s in starts])
    return Spread(float(cds.min()), float(np.median(cds)), float(cds.max()), len(cds))


def distance_table(embeddings: dict[str, torch.Tensor], window: int = 8, step: int = 4
                   ) -> dict[str, dict[str, Spread]]:
    """``table[query][bank]``: the spread of a query log's windows against every log's bank (itself too)."""
    return {q: {b: query_spread(eq, eb, window, step) for b, eb in embeddings.items()}
            for q, eq in embeddings.items()}


def short_names(paths: list[str]) -> list[str]:
    """Each log's directory name, or its whole path where two logs share a name."""
    names = [Path(p).name for p in paths]
    return [n if names.count(n) == 1 else str(p) for n, p in zip(names, paths, strict=True)]


def table_md(table: dict[str, dict[str, Spread]], window: int, cd_new: float, cd_lidar: float) -> str:
    """The query-by-bank table of median (min-max) distances, with the thresholds they are read against."""
    names = list(table)
    lines = [f"cosine distance of {window}-frame query windows of a log (row) to a log's bank (column), median "
             f"(min-max) over windows; CD_new = {cd_new} (spawn a head), CD_LiDAR = {cd_lidar} (fall back)",
             "| query \\ bank | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for q in names:
        cells = [f"{s.median:.3f} ({s.minimum:.3f}-{s.maximum:.3f})" for s in table[q].values()]
        lines.append(f"| {q} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
