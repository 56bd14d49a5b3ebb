"""``alter-sim calibrate`` end to end on real recorded logs of two biomes: a profile a scenario can name, its
thresholds between the distances it reports, and clean refusals."""

from __future__ import annotations

import pytest
import yaml

from scenarios.cli import main
from scenarios.schema import ScenarioError, load_scenario


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    root = tmp_path_factory.mktemp("cal")
    for biome in ("forest", "hill"):
        for seed in (0, 1):
            assert main(["record", "--biome", biome, "--seconds", "4", "--hz", "2", "--width", "96", "--height",
                         "72", "--no-truth", "--quiet", "--seed", str(seed), "--out",
                         str(root / f"{biome}{seed}")]) == 0
    return root


def test_calibrate_writes_a_profile_scenarios_can_name(logs, tmp_path, capsys):
    out = tmp_path / "lite0-test.yaml"
    argv = ["calibrate", *(str(logs / n) for n in ("forest0", "forest1", "hill0", "hill1")), "--out", str(out),
            "--width", "128", "--height", "128", "--quiet"]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "CD_new" in printed and "CD_LiDAR" in printed
    profile = yaml.safe_load(out.read_text())
    m = profile["measured"]
    assert m["within_max"] < profile["cd_new"] < m["between_min"]
    assert set(profile["logs"]) == {"forest", "hill"} and len(profile["logs"]["hill"]) == 2
    scenario = tmp_path / "s.yaml"
    text = (f"name: s\nroute: [{{biome: forest, length_m: 200}}]\nevaluation: [{{start_s: 0, end_s: 5}}]\n"
            f"selection: {{profile: {out}}}\n")
    scenario.write_text(text + "camera: {width: 128, height: 128}\n")
    sel = load_scenario(scenario).selection
    assert (sel.cd_new, sel.cd_lidar) == (profile["cd_new"], profile["cd_lidar"]) and profile["input"] == [128, 128]
    scenario.write_text(text + "camera: {width: 256, height: 192}\n")
    with pytest.raises(ScenarioError, match="calibrated at a 128x128 model input"):
        load_scenario(scenario)
    assert main(argv) == 2 and "--overwrite" in capsys.readouterr().err  # never replaced unasked
    assert main([*argv, "--overwrite"]) == 0


def test_calibrate_refuses_one_environment_and_missing_logs(logs, tmp_path, capsys):
    out = tmp_path / "p.yaml"
    assert main(["calibrate", str(logs / "forest0"), str(logs / "forest1"), "--out", str(out), "--quiet",
                 "--width", "128", "--height", "128"]) == 2
    assert "two environments at least" in capsys.readouterr().err and not out.exists()
    assert main(["calibrate", f"x={tmp_path / 'nowhere'}", str(logs / "hill0"), "--out", str(out), "--quiet"]) == 2
    assert "no such log directory" in capsys.readouterr().err and not out.exists()
    out.write_text("cd_new: 0.3\n")  # someone's own file
    assert main(["calibrate", str(logs / "forest0"), str(logs / "hill0"), "--out", str(out), "--overwrite"]) == 2
    assert "not written by alter-sim" in capsys.readouterr().err and out.read_text() == "cd_new: 0.3\n"
