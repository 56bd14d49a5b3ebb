"""Returns to an environment: when a route comes back to a biome it drove before, how soon an ALTER method
serves again the head that served there (what the ensemble exists for: a head kept, chosen again on return,
so a shift back costs seconds, not a relearning)."""

from __future__ import annotations

from collections import Counter

import numpy as np

from alter.frames import LIDAR


def dominant_head(sources: list[str]) -> str | None:
    """The head that served most of these frames (a source other than LiDAR; None if only LiDAR served)."""
    heads = Counter(s for s in sources if s != LIDAR)
    return heads.most_common(1)[0][0] if heads else None


def returns(t: list[float], segment: list[int], sources: list[str], biomes: list[str]) -> list[dict]:
    """For each segment whose biome an earlier segment drove: the head that served most there, the frame
    (1 = the segment's first) and the seconds from entering at which it first served again (None: never)."""
    t_arr, seg, src = np.asarray(t), np.asarray(segment), np.asarray(sources, dtype=object)
    order = list(dict.fromkeys(segment))
    out = []
    for k, s in enumerate(order):
        earlier = [p for p in order[:k] if biomes[p] == biomes[s]]
        if not earlier:
            continue
        head = dominant_head(list(src[seg == earlier[-1]]))
        here = seg == s
        hits = np.flatnonzero(src[here] == head) if head is not None else np.array([], int)
        entered = float(t_arr[here][0])
        out.append({"segment": int(s), "biome": biomes[s], "entered_s": round(entered, 2), "head": head,
                    "served_at_frame": int(hits[0]) + 1 if len(hits) else None,
                    "served_after_s": round(float(t_arr[here][hits[0]] - entered), 2) if len(hits) else None})
    return out
