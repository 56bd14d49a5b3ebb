"""The distance matrix of ``alter-sim distances --plot``: each log's query windows (rows) against each log's
bank (columns), the median cosine distance in every cell, coloured against model selection's thresholds."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import TwoSlopeNorm  # noqa: E402

from alter.domain_distance import Spread  # noqa: E402
from sim.output_dir import PNG_METADATA  # noqa: E402


def distance_matrix_png(table: dict[str, dict[str, Spread]], window: int, cd_new: float, cd_lidar: float,
                        out: Path) -> Path:
    """Draw the query-by-bank matrix of median distances (min-max under each) to ``out`` (PNG); the colour
    scale turns from blue to red at ``cd_new``, so a cell is red where training would spawn a head."""
    names = list(table)
    med = np.array([[table[q][b].median for b in names] for q in names])
    n = len(names)
    fig, ax = plt.subplots(figsize=(1.5 + 1.05 * n, 1.2 + 0.9 * n), dpi=110)
    top = max(float(med.max()), cd_lidar) * 1.02
    im = ax.imshow(med, cmap="coolwarm", norm=TwoSlopeNorm(vcenter=cd_new, vmin=0.0, vmax=top))
    for i, q in enumerate(names):
        for j, b in enumerate(names):
            s = table[q][b]
            ax.text(j, i, f"{s.median:.2f}\n{s.minimum:.2f}-{s.maximum:.2f}", ha="center", va="center", fontsize=7,
                    color="white" if abs(s.median - cd_new) > 0.5 * top * 0.6 else "black")
    ax.set_xticks(range(n), names, rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(n), names, fontsize=8)
    ax.set_xlabel("bank (every frame of the log)")
    ax.set_ylabel(f"query ({window}-frame windows)")
    bar = fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04)
    bar.ax.axhline(cd_new, color="k", lw=1.2)
    bar.ax.axhline(cd_lidar, color="k", lw=1.2, ls="--")
    bar.set_label(f"cosine distance (CD_new {cd_new:g} solid, CD_LiDAR {cd_lidar:g} dashed)", fontsize=8)
    ax.set_title("median (min-max) distance of a log's windows to a log's bank", fontsize=9)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, metadata=PNG_METADATA)
    plt.close(fig)
    return out
