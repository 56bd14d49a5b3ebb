"""Comparing two sweeps of the tables: a cell moves only when its means differ beyond the seeds' spread."""

from __future__ import annotations

import json

from scenarios.table_compare import cells, compare_md


def _sweep(alter: list[float], lidar: list[float]) -> dict:
    return {"Table I: x": {"alter": {"forest_seq1.miou_h": alter}, "lidar_only": {"forest_seq1.miou_h": lidar}}}


def test_a_cell_moves_beyond_its_spread_and_not_within_it():
    old = _sweep([0.80, 0.82, 0.81], [0.512, 0.512, 0.512])
    same = {c.method: c.moved for c in cells(old, old)}
    assert same == {"alter": False, "lidar_only": False}
    shifted = {c.method: c.moved for c in cells(old, _sweep([0.70, 0.72, 0.71], [0.513, 0.513, 0.513]))}
    assert shifted == {"alter": True, "lidar_only": False}, "0.1 beyond a 0.01 spread moves; 0.001 is under FLOOR"
    noisy = {c.method: c.moved for c in cells(old, _sweep([0.60, 0.85, 0.95], [0.6, 0.6, 0.6]))}
    assert noisy == {"alter": False, "lidar_only": True}, "a wide spread hides a change of mean; none exposes it"


def test_the_summary_counts_and_lists_every_cell(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text(json.dumps(_sweep([0.80, 0.82, 0.81], [0.5, 0.52, 0.51])))
    b.write_text(json.dumps(_sweep([0.70, 0.72, 0.71], [0.5, 0.52, 0.51])))
    text = compare_md(a, b)
    assert text.startswith("2 cells compared, 1 moved") and "| ALTER |" in text and "**yes**" in text
