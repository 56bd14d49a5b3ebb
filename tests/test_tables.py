"""``tables``: runs over seeds on several processes, mean and std per cell, and never redoes a finished run."""

from __future__ import annotations

import pytest
import yaml

from scenarios.tables import provenance, run_tables

TINY = {"name": "tiny_table", "seed": 0, "route": [{"biome": "hill", "length_m": 140}], "speed_mps": 8,
        "duration_s": 12, "camera": {"width": 256, "height": 192, "hz": 1.4},
        "evaluation": [{"start_s": 6, "end_s": 12}], "methods": ["lidar_only", "ssl_labels"]}


@pytest.mark.slow
def test_tables_over_seeds_resume_without_redoing(tmp_path):
    path = tmp_path / "tiny_table.yaml"
    path.write_text(yaml.safe_dump(TINY))
    tables = {"Tiny table": ((str(path),), ("miou_10", "miou_h"))}
    out = tmp_path / "tables"
    md = run_tables(2, 2, out, log=lambda s: None, tables=tables)
    text = md.read_text()
    assert "Tiny table" in text and "LiDAR-only" in text and "±" in text and "over 2 seed(s)" in text
    runs = sorted((out / "runs").glob("*/metrics.json"))
    assert [p.parent.name for p in runs] == ["tiny_table-seed0", "tiny_table-seed1"]
    stamps = [p.stat().st_mtime_ns for p in runs]
    said = []
    run_tables(2, 1, out, log=said.append, tables=tables)
    assert [p.stat().st_mtime_ns for p in runs] == stamps
    assert "2 of 2 runs done already, 0 to run" in said[0]
    assert "Every run from code" in text


def test_tables_flag_runs_from_mixed_code():
    """A sweep resumed after a code change would mix versions silently: the tables say so."""
    assert provenance([{"code": "abc"}, {"code": "abc"}]) == "Every run from code abc."
    mixed = provenance([{"code": "abc"}, {"code": "def"}, {}])
    assert "3 versions" in mixed and "abc (1 runs)" in mixed and "unrecorded (1 runs)" in mixed
