"""Reading a Rerun recording back through the SDK's own reader (``rerun.chunk.RrdReader``): per entity path its
rows, whether it is static, its components and its ``sim_time`` range, for the recording tests."""

from __future__ import annotations

from pathlib import Path

import pyarrow as pa
from rerun.chunk import RrdReader


def entities(path: Path) -> dict[str, dict]:
    out: dict[str, dict] = {}
    for chunk in RrdReader(str(path)).stream():
        e = out.setdefault(chunk.entity_path, {"rows": 0, "static": chunk.is_static, "components": set(),
                                               "t": (float("inf"), float("-inf"))})
        batch = chunk.to_record_batch()
        e["rows"] += chunk.num_rows
        e["components"] |= {n.split(":")[0] for n in batch.schema.names if ":" in n}
        if "sim_time" in batch.schema.names:
            ns = batch.column("sim_time").cast(pa.int64()).to_numpy()
            e["t"] = (min(e["t"][0], ns.min() / 1e9), max(e["t"][1], ns.max() / 1e9))
    return out
