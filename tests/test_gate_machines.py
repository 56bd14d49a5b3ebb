"""Folding another machine's gate run into the baseline: the figures stay, each spread widens to cover how
far that machine moved it, and folding the same machine again replaces its entry; a scenario added on one CPU
kind is gated on its orderings until the other kind is folded in."""

from __future__ import annotations

import dataclasses

from scenarios import gate
from scenarios.gate_noise import fold_in, spreads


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


def _with_selection(alter: float, no_ms: float, back_after: float | None) -> dict:
    m = _metrics(alter, 0.40, 0.50)
    m["methods"]["alter_no_ms"] = dict.fromkeys((*gate.MIOU_KEYS, "lidar_fallback_fraction"), no_ms)
    m["methods"]["alter"]["returns"] = [{"segment": 2, "biome": "forest", "entered_s": 34.0, "head": "head 0",
                                         "served_at_frame": 2, "served_after_s": back_after}]
    return m


def test_a_scenario_added_on_one_cpu_kind_gates_its_orderings_not_its_figures():
    """A gate scenario added later (``gate --extend``): its spreads come from the nuisance runs that measured
    it; its figures are not compared until a machine of the other CPU kind is folded in; model selection must
    keep ALTER clearly above ALTER w/o model selection and serve a biome's head again soon after returning."""
    name = gate.SELECTION_SCENARIOS[0]
    old, new = {"s": _metrics(0.60, 0.40, 0.50)}, {name: _with_selection(0.60, 0.40, 1.4)}
    nuisances = [{"name": "seed 1", "figures": {"s": gate.figures(old["s"])}, "orderings": gate.all_differences(old)},
                 {"name": "seed 1 (added)", "figures": {name: gate.figures(_with_selection(0.62, 0.40, 1.4))},
                  "orderings": gate.all_differences({name: _with_selection(0.62, 0.40, 1.4)})}]
    runs = {**old, **new}
    figs = {n: gate.figures(m) for n, m in runs.items()}
    fig_spread, ord_spread = spreads(figs, gate.all_differences(runs), nuisances)
    assert fig_spread["s"]["alter.miou_h"] == 0.0 and abs(fig_spread[name]["alter.miou_h"] - 0.02) < 1e-9
    clearly = f"{name}: ALTER clearly above ALTER w/o model selection in the first 15 s of each segment (mIoU-H)"
    assert abs(ord_spread[clearly] - 0.02) < 1e-9
    base = gate.Baseline(figs, fig_spread, gate.all_differences(runs), ord_spread, nuisances,
                         ungated={name: {"arithmetic": {"isa": "avx2"}}})
    moved = {n: gate.figures(m) for n, m in {**old, name: _with_selection(0.9, 0.40, 1.4)}.items()}
    assert not gate.compare(base, moved), "an ungated scenario's figures are not compared"
    checks = gate.orderings({name: _with_selection(0.45, 0.40, 1.4)}, base)
    assert not checks[clearly][0], "within the margin (0.06) is not clearly above"
    assert gate.orderings({name: _with_selection(0.60, 0.40, 1.4)}, base)[clearly][0]
    late = gate.orderings({name: _with_selection(0.60, 0.40, 9.0)}, base)
    assert not late[f"{name}: ALTER serves a biome's head again within 5 s of returning"][0]
    here = fold_in(base, runs, "this CPU").nuisances[-1]["arithmetic"]["isa"]
    kept = dataclasses.replace(base, ungated={name: {"arithmetic": {"isa": here}}})
    assert name in fold_in(kept, runs, "same kind").ungated, "a machine of the same kind leaves it ungated"
    other = dataclasses.replace(base, ungated={name: {"arithmetic": {"isa": "another kind"}}})
    assert not fold_in(other, runs, "other CPU").ungated, "the other kind folded in: its figures are compared"
