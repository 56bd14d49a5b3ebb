"""The pretrained heads' cache key: it changes with anything that shaped the heads, code included."""

from __future__ import annotations

import dataclasses

import scenarios.pretrained as pretrained
from alter.learner import LearnerConfig
from scenarios.schema import load_scenario


def test_key_follows_scenarios_config_input_and_code(tmp_path, monkeypatch):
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
    source.write_text("J = 5\n")  # a labelling change, with every setting the same
    pretrained.code_fingerprint.cache_clear()
    assert key != pretrained.heads_key(sources, config, (256, 192))
    pretrained.code_fingerprint.cache_clear()
