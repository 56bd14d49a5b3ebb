"""Scenario files: the catalog validates, and every kind of bad file stops with one message naming the
file, the field and the problem, exit code 2, no traceback and no output directory."""

from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from scenarios.schema import CATALOG, ScenarioError, load_scenario

GOOD = {"name": "t", "seed": 1, "route": [{"biome": "forest", "sequence": 1, "length_m": 300}], "speed_mps": 10,
        "duration_s": 25, "evaluation": [{"start_s": 5, "end_s": 25}], "methods": ["alter", "lidar_only"]}


def _mutated(**change) -> dict:
    raw = yaml.safe_load(yaml.safe_dump(GOOD))
    for key, value in change.items():
        raw[key] = value
    return raw


CASES = {
    "unknown key": (_mutated(colour="red"), "colour", "Extra inputs are not permitted"),
    "wrong type": (_mutated(seed="zero"), "seed", "valid integer"),
    "window outside the run": (_mutated(evaluation=[{"start_s": 10, "end_s": 90}]), "evaluation[0]", "after the run"),
    "missing biome file": (_mutated(route=[{"biome": "nowhere/desert.yaml", "length_m": 300}]), "route.0.biome",
                           "desert"),
    "unknown method": (_mutated(methods=["alter", "gpt"]), "methods.1", "Input should be"),
    "threshold out of range": (_mutated(selection={"cd_new": 1.5}), "selection.cd_new", "less than or equal to 1"),
    "overlapping dropouts": (_mutated(faults=[{"type": "camera_dropout", "start_s": 2, "end_s": 9},
                                              {"type": "camera_dropout", "start_s": 5, "end_s": 12}]),
                             "faults", "overlap"),
}


def test_experiments_validate_and_set_the_thresholds():
    """The experiment files load, and a scenario's thresholds reach the learner (the paper's by default)."""
    from scenarios.runner import learner_config

    assert learner_config(load_scenario(CATALOG / "forest2_to_hill2.yaml")).ensemble.cd_new == 0.45
    for path in sorted((CATALOG.parent / "experiments").glob("*.yaml")):
        sc = load_scenario(path)
        cfg = learner_config(sc).ensemble
        assert (cfg.cd_new, cfg.cd_lidar) == (sc.selection.cd_new, sc.selection.cd_lidar)
        assert cfg.cd_new != 0.45, "an experiment file that changes nothing"


def test_the_catalog_validates():
    names = sorted(p.stem for p in CATALOG.glob("*.yaml"))
    for required in ("forest_seq1", "forest_seq2", "hill_seq1", "hill_seq2", "forest2_to_hill2", "hill2_to_forest2",
                     "forest2_dropout", "hill2_dropout", "smoke"):
        assert required in names
    for name in names:
        sc = load_scenario(name)
        assert sc.name == name and sc.seconds > 0
        for other in sc.pretrained:
            load_scenario(other)


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_file_names_field_and_problem(tmp_path, case):
    raw, field, problem = CASES[case]
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(raw))
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert str(path) in msg and field in msg and problem in msg, msg


def _cli(tmp_path, path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "scenarios.cli", "run", str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    return proc, out


def test_broken_yaml_and_bad_fields_exit_2_cleanly_from_the_command_line(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: t\nroute: [ {biome: forest, length_m: 300\n")
    binary = tmp_path / "junk.yaml"
    binary.write_bytes(bytes(range(256)) * 4)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(yaml.safe_dump(_mutated(speed_mps="fast")))
    for path, words in ((broken, "not valid YAML"), (binary, "not UTF-8 text"), (wrong, "speed_mps"),
                        (tmp_path / "absent.yaml", "no such scenario file")):
        proc, out = _cli(tmp_path, path)
        assert proc.returncode == 2, proc.stderr
        assert words in proc.stderr and str(path) in proc.stderr and "Traceback" not in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
        assert not out.exists() and not list(tmp_path.glob(".run*"))
