"""The CI regression gate: the CI-sized scenarios against the committed baseline, within tolerances derived
from the spread each figure showed under the nuisances (``make update-baseline``), and the orderings ALTER
exists for (determinism: ``test_run_scenario.py``; injected regressions: ``test_gate_injections.py``)."""

from __future__ import annotations

import copy

import pytest

from scenarios import gate


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return gate.run_gate(tmp_path_factory.mktemp("gate"), log=lambda s: None)


@pytest.fixture(scope="module")
def baseline():
    return gate.load_baseline()


def test_every_figure_matches_the_committed_baseline(runs, baseline):
    problems = gate.compare(baseline, {n: gate.figures(m) for n, m in runs.items()})
    assert not problems, "\n".join(problems) + "\nA deliberate change? `make update-baseline` and commit the file."


def test_the_comparison_catches_a_drop_just_beyond_the_tolerance(runs, baseline):
    current = {n: gate.figures(m) for n, m in runs.items()}
    worse = copy.deepcopy(baseline.figures)
    key, scenario = "alter.miou_h", "ci_forest_to_hill_dropout"
    tol = baseline.tolerance(scenario, key)
    worse[scenario][key] -= tol * 1.01
    problems = gate.compare(baseline, worse)
    assert len(problems) == 1 and key in problems[0], problems
    worse[scenario][key] = baseline.figures[scenario][key] - tol * 0.99
    assert not gate.compare(baseline, worse)
    del current["ci_hill_to_forest"]["lidar_only.miou_10"]
    assert any("missing" in p for p in gate.compare(baseline, current))


def test_tolerances_follow_the_measured_spread(baseline):
    """Every tolerance is K times its figure's spread (at least the typical spread of its method's figures) or
    the floor, and the spreads were measured under at least the sensor-seed, thread and precision nuisances."""
    names = " ".join(n["name"] for n in baseline.nuisances)
    assert "sensor seed" in names and "thread" in names and "precision" in names, names
    for scenario, spreads in baseline.spread.items():
        for key, s in spreads.items():
            tol = baseline.tolerance(scenario, key)
            assert s is None or tol == max(gate.floor(key), gate.K * max(s, baseline.typical_spread(scenario, key)))
            assert s is None or tol >= gate.K * s
    assert any(s and gate.K * s > gate.floor(k) for f in baseline.spread.values() for k, s in f.items()), \
        "no figure moved beyond the floor under any nuisance: the spreads were not measured"


# "after adaptation": frames 15 s or more into their route segment (the paper's F15 is the first 15 s)
HOLDS = ["ci_forest_to_hill_dropout: ALTER above ALTER w/o adaptation (mIoU-H)",
         "ci_forest_to_hill_dropout: ALTER above ALTER w/o adaptation after adaptation (mIoU-H)",
         "ci_forest_to_hill_dropout: ALTER above LiDAR-only after adaptation (mIoU-H)",
         "ci_forest_to_hill_dropout: LiDAR fallback within 10 frames of the dropout",
         "ci_forest_to_hill_dropout: a visual head serves again within 15 s after",
         "ci_hill_to_forest: ALTER above ALTER w/o adaptation (mIoU-H)",
         "ci_hill_to_forest: ALTER above LiDAR-only (mIoU-H)",
         "ci_hill_to_forest: ALTER above ALTER w/o adaptation after adaptation (mIoU-H)",
         "ci_hill_to_forest: ALTER above LiDAR-only after adaptation (mIoU-H)",
         "ci_forest_hill_forest: ALTER above ALTER w/o adaptation (mIoU-H)",
         "ci_forest_hill_forest: ALTER above LiDAR-only (mIoU-H)",
         "ci_forest_hill_forest: ALTER above ALTER w/o adaptation after adaptation (mIoU-H)",
         "ci_forest_hill_forest: ALTER above LiDAR-only after adaptation (mIoU-H)",
         "ci_forest_hill_forest: ALTER clearly above ALTER w/o model selection in the first 15 s of each segment "
         "(mIoU-H)",
         "ci_forest_hill_forest: ALTER serves a biome's head again within 5 s of returning"]
DOES_NOT_HOLD_YET = ["ci_forest_to_hill_dropout: ALTER above LiDAR-only (mIoU-H)"]


@pytest.mark.parametrize("what", HOLDS)
def test_ordering_holds(runs, baseline, what):
    ok, numbers = gate.orderings(runs, baseline)[what]
    assert ok, f"{what}: {numbers}"


def test_the_baseline_records_what_held(baseline):
    assert all(baseline.holds.get(what) for what in HOLDS)
    assert not any(baseline.holds.get(what) for what in DOES_NOT_HOLD_YET)


@pytest.mark.xfail(strict=True, reason="at CI size (256x192, 8 m/s, 32 s of pretraining) ALTER on forest -> hill "
                   "stays below LiDAR-only's interpolated mIoU-H over the whole run, beyond the noise margin; "
                   "after adaptation it is above; strict: when it starts to hold, move it to HOLDS")
@pytest.mark.parametrize("what", DOES_NOT_HOLD_YET)
def test_ordering_not_yet_reached(runs, baseline, what):
    ok, numbers = gate.orderings(runs, baseline)[what]
    assert ok, f"{what}: {numbers}"


def test_pretraining_on_two_biomes_makes_a_head_for_each(runs):
    """With the calibrated profile (lite0-sim-256) the model-selection gate scenario's two pretraining drives,
    forest and hill, make two heads, each usable, their banks further apart than CD_new (from the cache the
    gate run filled, or built here)."""
    from alter.model.encoder import FrozenEncoder
    from alter.model.ensemble import cosine_distance
    from alter.model.frame_cache import FrameCache, ModelInput
    from scenarios.pretrained import pretrained_heads
    from scenarios.runner import pretrain_config
    from scenarios.schema import load_scenario
    from scenarios.world_setup import label_config_for

    sc = load_scenario(gate.SELECTION_SCENARIOS[0])
    cache = FrameCache(FrozenEncoder(), ModelInput(sc.camera.width, sc.camera.height), precision=sc.training.precision)
    heads = pretrained_heads(sc.pretrained, cache, pretrain_config(sc), lambda s: None, False, label_config_for(sc))
    assert len(heads) == 2 and all(h.usable for h in heads), [(h.id, h.usable, len(h.bank)) for h in heads]
    assert cosine_distance(heads[0].bank, heads[1].bank) > sc.selection.cd_new


@pytest.mark.slow
def test_without_model_selection_runs_from_each_pretrained_head(runs, tmp_path):
    """The paper's protocol for ALTER w/o model selection: one run from each pretrained head (forest, hill),
    figures their mean, each run's own beside it; the two differ, as they start from different heads."""
    from scenarios.runner import run_scenario
    from scenarios.schema import load_scenario

    sc = load_scenario(gate.SELECTION_SCENARIOS[0], overrides={
        "ablation_starts": "each", "duration_s": 16, "evaluation": [{"start_s": 4, "end_s": 16}],
        "methods": ["alter_no_ms", "lidar_only"]})
    m = run_scenario(sc, tmp_path / "run", progress=False)["methods"]["alter_no_ms"]
    starts = m["starts"]
    assert len(starts) == 2 and starts[0]["miou_h"] != starts[1]["miou_h"]
    assert m["miou_h"] == pytest.approx((starts[0]["miou_h"] + starts[1]["miou_h"]) / 2, abs=1e-4)
    assert "the mean of its runs from each pretrained head" in (tmp_path / "run" / "report.md").read_text()
