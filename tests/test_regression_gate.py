"""The CI regression gate: the CI-sized scenarios against the committed baseline, the orderings ALTER
exists for (determinism: ``test_run_scenario.py``). A deliberate change re-records the baseline
(`make update-baseline`)."""

from __future__ import annotations

import copy

import pytest

from scenarios import gate


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return gate.run_gate(tmp_path_factory.mktemp("gate"), log=lambda s: None)


def test_every_figure_matches_the_committed_baseline(runs):
    problems = gate.compare(gate.load_baseline(), {n: gate.figures(m) for n, m in runs.items()})
    assert not problems, "\n".join(problems) + "\nA deliberate change? `make update-baseline` and commit the file."


def test_the_comparison_catches_a_drop(runs):
    current = {n: gate.figures(m) for n, m in runs.items()}
    worse = copy.deepcopy(current)
    worse["ci_forest_to_hill_dropout"]["alter.miou_h"] -= 0.05
    problems = gate.compare(current, worse)
    assert len(problems) == 1 and "alter.miou_h" in problems[0]
    del worse["ci_hill_to_forest"]["lidar_only.miou_10"]
    assert any("missing" in p for p in gate.compare(current, worse))


# "after adaptation": frames 15 s or more into their route segment (the paper's F15 is the first 15 s)
HOLDS = ["ci_forest_to_hill_dropout: ALTER above ALTER w/o adaptation (mIoU-H)",
         "ci_forest_to_hill_dropout: ALTER above ALTER w/o adaptation after adaptation (mIoU-H)",
         "ci_forest_to_hill_dropout: ALTER above LiDAR-only after adaptation (mIoU-H)",
         "ci_forest_to_hill_dropout: LiDAR fallback within 10 frames of the dropout",
         "ci_forest_to_hill_dropout: a visual head serves again within 15 s after",
         "ci_hill_to_forest: ALTER above ALTER w/o adaptation (mIoU-H)",
         "ci_hill_to_forest: ALTER above LiDAR-only (mIoU-H)",
         "ci_hill_to_forest: ALTER above ALTER w/o adaptation after adaptation (mIoU-H)",
         "ci_hill_to_forest: ALTER above LiDAR-only after adaptation (mIoU-H)"]
DOES_NOT_HOLD_YET = ["ci_forest_to_hill_dropout: ALTER above LiDAR-only (mIoU-H)"]


@pytest.mark.parametrize("what", HOLDS)
def test_ordering_holds(runs, what):
    ok, numbers = gate.orderings(runs)[what]
    assert ok, f"{what}: {numbers}"


@pytest.mark.xfail(strict=True, reason="at CI size (256x192, 8 m/s, 32 s of pretraining) ALTER on forest -> hill "
                   "stays below LiDAR-only's interpolated mIoU-H over the whole run (0.340 vs 0.536; after "
                   "adaptation it is above, 0.529 vs 0.510); strict: when it starts to hold, move it to HOLDS")
@pytest.mark.parametrize("what", DOES_NOT_HOLD_YET)
def test_ordering_not_yet_reached(runs, what):
    ok, numbers = gate.orderings(runs)[what]
    assert ok, f"{what}: {numbers}"
