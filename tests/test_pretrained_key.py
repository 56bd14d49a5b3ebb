"""The pretrained heads' cache key: it changes with anything that shaped the heads, code included."""

from __future__ import annotations

import dataclasses

import torch

import scenarios.pretrained as pretrained
from alter.config import AlterLabelConfig, LabelConfig
from alter.learner import LearnerConfig
from scenarios.schema import load_scenario


def test_key_follows_scenarios_config_input_code_and_arithmetic(tmp_path, monkeypatch):
    (tmp_path / "alter").mkdir()
    source = tmp_path / "alter" / "cost.py"
    source.write_text("J = 6\n")
    monkeypatch.setattr(pretrained, "ROOT", tmp_path)
    pretrained.code_fingerprint.cache_clear()
    sources, config = [load_scenario("ci_pretrain_forest")], LearnerConfig()
    key = pretrained.heads_key(sources, config, (256, 192))
    assert key == pretrained.heads_key(sources, config, (256, 192))
    assert key != pretrained.heads_key([load_scenario("ci_pretrain_hill")], config, (256, 192))
    assert key != pretrained.heads_key(sources, dataclasses.replace(config, publish_latency_s=5.0), (256, 192))
    assert key != pretrained.heads_key(sources, config, (512, 384))
    later = AlterLabelConfig(labels=LabelConfig(delay_s=3.0))
    assert key != pretrained.heads_key(sources, config, (256, 192), labels=later)
    before = torch.get_num_threads()
    torch.set_num_threads(2 if before == 1 else 1)  # the arithmetic: torch's sums differ with the thread count
    try:
        assert key != pretrained.heads_key(sources, config, (256, 192))
    finally:
        torch.set_num_threads(before)
    source.write_text("J = 5\n")  # a labelling change, with every setting the same
    pretrained.code_fingerprint.cache_clear()
    assert key != pretrained.heads_key(sources, config, (256, 192))
    pretrained.code_fingerprint.cache_clear()


def test_key_follows_the_contents_of_a_biome_file(tmp_path):
    """A scenario names a biome file by path: editing the file (a denser forest) must rebuild the heads."""
    import yaml

    from sim.world.biome import resolve_biome_path

    biome = tmp_path / "mine.yaml"
    biome.write_text(resolve_biome_path("forest").read_text())
    doc = yaml.safe_load(resolve_biome_path("forest").parent.parent.parent.joinpath(
        "scenarios", "catalog", "ci_pretrain_forest.yaml").read_text())
    doc["route"][0]["biome"] = str(biome)
    scenario = tmp_path / "p.yaml"
    scenario.write_text(yaml.safe_dump(doc))
    config = LearnerConfig()
    key = pretrained.heads_key([load_scenario(scenario)], config, (256, 192))
    raw = yaml.safe_load(biome.read_text())
    raw["trees"]["density_per_ha"] = 500.0
    biome.write_text(yaml.safe_dump(raw))
    assert key != pretrained.heads_key([load_scenario(scenario)], config, (256, 192))
