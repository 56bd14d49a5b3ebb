"""Sweep files: the grid they expand to, and every bad file refused on one line naming the field, before any
output is written."""

from __future__ import annotations

import pytest
import yaml

from scenarios.cli import main
from scenarios.sweep_spec import SweepError, expand, load_run, load_sweep, set_path

TINY = {"name": "tiny_a", "route": [{"biome": "hill", "length_m": 140}], "speed_mps": 8, "duration_s": 12,
        "camera": {"width": 128, "height": 128}, "evaluation": [{"start_s": 2, "end_s": 12}],
        "methods": ["lidar_only"], "faults": [{"type": "dust", "start_s": 4, "end_s": 8}]}


@pytest.fixture
def files(tmp_path):
    (tmp_path / "tiny_a.yaml").write_text(yaml.safe_dump(TINY))
    (tmp_path / "tiny_b.yaml").write_text(yaml.safe_dump({**TINY, "name": "tiny_b"}))
    return tmp_path


def _sweep(folder, **fields):
    spec = {"name": "s", "scenarios": [str(folder / "tiny_a.yaml"), str(folder / "tiny_b.yaml")], **fields}
    path = folder / "s.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_the_grid_is_scenarios_times_seeds_times_every_combination(files):
    path = _sweep(files, seeds=2, seeds_of={"tiny_b": 1}, reference={"faults": []},
                  parameters={"faults.0.severity": [0.25, 1.0], "faults.0.type": ["dust", "range_noise"]})
    runs = expand(load_sweep(path), str(path))
    assert len(runs) == (2 + 1) * (4 + 1)
    assert [r.seed for r in runs] == sorted(r.seed for r in runs)  # seed by seed
    ids = {r.run_id for r in runs}
    assert len(ids) == len(runs) and "tiny_a__reference-seed1" in ids
    assert "tiny_a__faults.0.severity=0.25_faults.0.type=range_noise-seed0" in ids
    run = next(r for r in runs if r.run_id == "tiny_b__faults.0.severity=0.25_faults.0.type=range_noise-seed0")
    sc = load_run(run)
    assert (sc.faults[0].type, sc.faults[0].severity, sc.faults[0].start_s, sc.seed) == ("range_noise", 0.25, 4, 0)
    assert load_run(next(r for r in runs if r.reference)).faults == []


def test_set_reaches_nested_fields_and_refuses_paths_that_lead_nowhere():
    raw = {"selection": {}, "faults": [{"type": "dust"}]}
    set_path(raw, "selection.cd_new", 0.3, "here")
    set_path(raw, "training.steps_per_cycle", 5, "here")
    assert raw["selection"]["cd_new"] == 0.3 and raw["training"] == {"steps_per_cycle": 5}
    with pytest.raises(SweepError, match="faults has no item 3"):
        set_path(raw, "faults.3.severity", 0.5, "here")
    with pytest.raises(SweepError, match="is a value"):
        set_path(raw, "faults.0.type.x", 1, "here")


@pytest.mark.parametrize("fields,said", [
    ({"parameters": {"selection.cd_new": [0.2, 2.0]}}, "run tiny_a__selection.cd_new=2.0-seed0"),
    ({"parameters": {"selection.cd_nwe": [0.2]}}, "selection.cd_nwe"),
    ({"parameters": {"faults.1.severity": [0.5]}}, "faults has no item 1"),
    ({"parameters": {"seed": [1, 2]}}, "the sweep sets seed itself"),
    ({"parameters": {"camera..width": [128]}}, "not a dotted field path"),
    ({"parameters": {"selection.cd_new": [0.2, 0.2]}}, "listed twice"),
    ({"parameters": {"name_suffix": [None, "null"]}}, "two values would name the same run directory"),
    ({"parameters": {"selection.cd_new": []}}, "no values"),
    ({"seeds": 0}, "seeds: a count from 1 to 1000"),
    ({"seeds_of": {"nope": 2}}, "seeds_of: nope is not one of the scenarios"),
    ({"seeds_of": {"tiny_a": 10**9}}, "seeds_of.tiny_a: Input should be less than or equal to 1000"),
    ({"parameters": {f"labels.p{i}": list(range(100)) for i in range(8)}}, "0000000000000000 runs; at most 10000"),
    ({"cpus_per_run": 0}, "cpus_per_run"),
    ({"robustness": {"kind": "faults.0.type", "severity": "faults.0.severity"}}, "robustness.kind"),
    ({"frobnicate": 1}, "frobnicate"),
])
def test_bad_sweeps_are_refused_on_one_line_before_anything_is_written(files, tmp_path, capsys, fields, said):
    path = _sweep(files, **fields)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert not out.exists()


def test_unknown_sweeps_and_scenarios_name_what_exists(files, tmp_path, capsys):
    assert main(["sweep", "no_such_sweep", "--out", str(tmp_path / "o")]) == 2
    assert "bundled: robustness" in capsys.readouterr().err
    path = files / "bad.yaml"
    path.write_text(yaml.safe_dump({"name": "bad", "scenarios": ["no_such_scenario"]}))
    assert main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "no_such_scenario" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_the_bundled_robustness_sweep_expands_every_fault_kind_at_three_severities():
    from scenarios.schema import load_scenario
    from sim.faults.fault import FAULTS
    from sim.world.biome import bundled_biomes

    spec = load_sweep("robustness")
    kinds = spec.parameters[spec.robustness.kind]
    assert sorted(kinds) == sorted(FAULTS) and len(spec.parameters[spec.robustness.severity]) == 3
    assert {load_scenario(n).route[0].biome for n in spec.scenarios} == set(bundled_biomes())
    # every run validates: the whole grid of one scenario (the others differ only in their biome)
    one = spec.model_copy(update={"scenarios": spec.scenarios[:1]})
    runs = expand(one, "robustness")
    assert len(runs) == len(kinds) * 3 + 1 and sum(r.reference for r in runs) == 1


def test_every_bundled_sweep_expands_to_distinct_runs_and_null_reads_as_null():
    from scenarios.sweep_spec import SWEEPS

    for path in sorted(SWEEPS.glob("*.yaml")):
        runs = expand(load_sweep(path.stem), path.stem)
        assert len({r.run_id for r in runs}) == len(runs), path.name
    transition = expand(load_sweep("transition"), "transition")
    assert len(transition) == 3 * 3 * 2
    default = [r for r in transition if dict(r.values)["selection.inference_window_s"] is None]
    assert len(default) == 9 and all("inference_window_s=null" in r.run_id for r in default)
    assert load_run(default[0]).selection.inference_window_s is None
