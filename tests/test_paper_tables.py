"""The paper's tables as data, and a method's figures set beside them over the cells the paper prints."""

from __future__ import annotations

import pytest

from scenarios.paper_tables import beside_paper, beside_paper_lines, paper_cells
from scenarios.tables import TABLES


def test_every_paper_cell_belongs_to_a_table_scenario_and_metric():
    cells = paper_cells()
    wanted = {(s, m) for scenarios, metrics in TABLES.values() for s in scenarios for m in metrics}
    assert {(s, m) for s, m, _ in cells} <= wanted
    assert cells[("forest_seq1", "miou_10", "alter")] == 0.68
    assert cells[("hill2_dropout", "miou_h_f15", "alter")] == 0.60
    assert len(cells) == 4 * 2 * 6 + 2 * 4 * 5 + 2 * 4 * 5


def test_a_method_beside_the_paper_is_averaged_over_the_cells_the_paper_prints():
    ours = {"alter": {"forest_seq1.miou_10": [0.70, 0.80], "forest_seq1.miou_h": [0.75],
                      "forest_seq1.lidar_fallback_fraction": [0.5]},
            "alter_no_ms": {"forest_seq1.miou_10": [0.5]}}  # the paper's Table I has no such row
    rows = beside_paper(("forest_seq1",), ("miou_10", "miou_h", "lidar_fallback_fraction"), ours)
    assert rows == {"alter": {"ours": pytest.approx(0.75), "paper": pytest.approx(0.715),
                              "difference": pytest.approx(0.035), "within": 2, "cells": 2}}
    assert "| ALTER | ALTER (Ours) | 0.750 | 0.715 | +0.035 | 2 of 2 |" in "\n".join(beside_paper_lines(rows))
