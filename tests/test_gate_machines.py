"""Folding another machine's gate run into the baseline: the figures stay, each spread widens to cover how
far that machine moved it, and folding the same machine again replaces its entry."""

from __future__ import annotations

from scenarios import gate
from scenarios.gate_noise import fold_in


def _metrics(alter: float, no_adapt: float, lidar: float) -> dict:
    keys = (*gate.MIOU_KEYS, "lidar_fallback_fraction")
    return {"methods": {m: dict.fromkeys(keys, v) for m, v in
                        (("alter", alter), ("alter_no_adapt", no_adapt), ("lidar_only", lidar))}}


def test_another_machine_widens_the_spreads_it_moves():
    nominal = {"s": _metrics(0.60, 0.40, 0.50)}
    figures = {n: gate.figures(m) for n, m in nominal.items()}
    diffs = gate.all_differences(nominal)
    base = gate.Baseline(figures, {"s": dict.fromkeys(figures["s"], 0.01)}, diffs, dict.fromkeys(diffs, 0.01),
                         nuisances=[{"name": "seed 1", "figures": {"s": {k: (v + 0.01 if v else v)
                                                                         for k, v in figures["s"].items()}},
                                     "orderings": diffs}])
    folded = fold_in(base, {"s": _metrics(0.66, 0.40, 0.50)}, "other CPU")
    assert folded.figures == base.figures and [n["name"] for n in folded.nuisances] == ["seed 1", "other CPU"]
    assert abs(folded.spread["s"]["alter.miou_h"] - 0.06) < 1e-9, "the other machine moved ALTER by 0.06"
    assert abs(folded.spread["s"]["lidar_only.miou_h"] - 0.01) < 1e-9, "LiDAR-only kept seed 1's spread"
    assert abs(folded.ordering_spread["s: ALTER above LiDAR-only (mIoU-H)"] - 0.06) < 1e-9
    again = fold_in(folded, {"s": _metrics(0.61, 0.40, 0.50)}, "other CPU")
    assert len(again.nuisances) == 2 and abs(again.spread["s"]["alter.miou_h"] - 0.01) < 1e-9
