"""The offline supervised baseline: one head trained on the perfect truth of other drives, cached apart from the
heads pretrained on labels, serving every frame without adapting or falling back to LiDAR; scenarios that
name it without drives to train it on are refused."""

from __future__ import annotations

import json

import pytest
import torch
import yaml

from scenarios.cli import main
from scenarios.schema import ScenarioError, load_scenario

BASE = {"speed_mps": 8, "camera": {"width": 128, "height": 128, "hz": 1.4},
        "training": {"steps_per_cycle": 3, "pretrain_steps_per_cycle": 3}}
PRETRAIN = {**BASE, "name": "tiny_truth_source", "route": [{"biome": "forest", "sequence": 2, "length_m": 200}],
            "duration_s": 18, "evaluation": [{"start_s": 0, "end_s": 18}], "methods": ["ssl_labels"]}
RUN = {**BASE, "name": "tiny_supervised", "route": [{"biome": "forest", "length_m": 100}], "duration_s": 8,
       "evaluation": [{"start_s": 1, "end_s": 8}], "supervised_from": ["tiny_truth_source.yaml"],
       "methods": ["offline_supervised", "lidar_only"]}


def test_the_supervised_head_is_trained_on_truth_and_serves_every_frame(tmp_path, monkeypatch):
    monkeypatch.setenv("ALTER_SIM_CACHE", str(tmp_path / "cache"))
    monkeypatch.chdir(tmp_path)
    for name, doc in (("tiny_truth_source.yaml", PRETRAIN), ("tiny_supervised.yaml", RUN)):
        (tmp_path / name).write_text(yaml.safe_dump(doc))
    assert main(["run", "tiny_supervised.yaml", "--out", str(tmp_path / "run"), "--quiet"]) == 0
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    m = metrics["methods"]["offline_supervised"]
    assert m["miou_h"] is not None and m["lidar_fallback_fraction"] == 0.0  # an image model alone
    (cached,) = (tmp_path / "cache" / "heads").glob("*.pt")
    assert cached.name.startswith("truth-tiny_truth_source-")  # apart from heads pretrained on labels
    assert torch.load(cached, weights_only=False)["meta"]["trained_on"] == "truth"


def test_a_supervised_method_needs_drives_to_learn_from(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump({**RUN, "supervised_from": []}))
    with pytest.raises(ScenarioError, match="offline_supervised is trained on the truth of other drives"):
        load_scenario(path)
    assert "offline_supervised" not in load_scenario(path, overrides={"methods": ["lidar_only"]}).methods
    path.write_text(yaml.safe_dump({**RUN, "supervised_from": ["no_such_scenario"]}))
    with pytest.raises(ScenarioError, match="supervised_from.0"):
        load_scenario(path)
