"""``tables``: runs over seeds on several processes, mean and std per cell, and never redoes a finished run."""

from __future__ import annotations

import pytest
import yaml

from scenarios.tables import Sweep, interval, ordering_mark, provenance, run_tables

TINY = {"name": "tiny_table", "seed": 0, "route": [{"biome": "hill", "length_m": 140}], "speed_mps": 8,
        "duration_s": 12, "camera": {"width": 256, "height": 192, "hz": 1.4},
        "evaluation": [{"start_s": 6, "end_s": 12}], "methods": ["lidar_only", "ssl_labels"]}


@pytest.mark.slow
def test_tables_over_seeds_resume_without_redoing(tmp_path):
    path = tmp_path / "tiny_table.yaml"
    path.write_text(yaml.safe_dump(TINY))
    tables = {"Tiny table": ((str(path),), ("miou_10", "miou_h"))}
    out = tmp_path / "tables"
    md = run_tables(Sweep(seeds=2), 2, out, log=lambda s: None, tables=tables)
    text = md.read_text()
    assert "Tiny table" in text and "LiDAR-only" in text and "±" in text and "Seeds: 2." in text
    runs = sorted((out / "runs").glob("*/metrics.json"))
    assert [p.parent.name for p in runs] == ["tiny_table-seed0", "tiny_table-seed1"]
    stamps = [p.stat().st_mtime_ns for p in runs]
    said = []
    run_tables(Sweep(seeds=2), 1, out, log=said.append, tables=tables)
    assert [p.stat().st_mtime_ns for p in runs] == stamps
    assert "2 of 2 runs done already, 0 to run" in said[0]
    assert "Every run from code" in text and "Model selection: paper defaults" in text
    with pytest.raises(ValueError, match="made with profile"):
        run_tables(Sweep(seeds=2, profile="lite0-sim-256"), 1, out, log=said.append, tables=tables)


@pytest.mark.slow
def test_sweep_takes_a_profile_and_seeds_per_scenario(tmp_path):
    """A sweep's profile reaches every run's selection, and one scenario may get more seeds than the rest."""
    path = tmp_path / "tiny_table.yaml"
    path.write_text(yaml.safe_dump(TINY))
    tables = {"Tiny table": ((str(path),), ("miou_h",))}
    out = tmp_path / "tables"
    md = run_tables(Sweep(seeds=1, seeds_of={"tiny_table": 2}, profile="lite0-sim-256"), 2, out,
                    log=lambda s: None, tables=tables)
    assert sorted(p.name for p in (out / "runs").iterdir()) == ["tiny_table-seed0", "tiny_table-seed1"]
    text = md.read_text()
    assert "Seeds: 2." in text and "lite0-sim-256 (CD_new 0.184" in text and "[" in text


def test_sweep_refuses_a_profile_that_does_not_fit_before_running(tmp_path):
    path = tmp_path / "tiny_table.yaml"
    path.write_text(yaml.safe_dump(TINY))
    tables = {"Tiny table": ((str(path),), ("miou_h",))}
    with pytest.raises(ValueError, match="calibrated at a 512x384"):
        run_tables(Sweep(seeds=1, profile="lite0-sim"), 1, tmp_path / "other", log=lambda s: None, tables=tables)
    assert not (tmp_path / "other").exists()


def test_orderings_are_marked_only_where_the_intervals_separate():
    assert interval([0.5]) is None
    lo, hi = interval([0.5, 0.6, 0.7])
    assert lo < 0.6 < hi and abs((lo + hi) / 2 - 0.6) < 1e-9
    assert ordering_mark([0.80, 0.81, 0.82], [0.50, 0.52, 0.51]) == "▲"
    assert ordering_mark([0.50, 0.52, 0.51], [0.80, 0.81, 0.82]) == "▼"
    assert ordering_mark([0.60, 0.70, 0.80], [0.62, 0.72, 0.66]) == ""
    assert ordering_mark([0.8], [0.5]) == ""


def test_tables_flag_runs_from_mixed_code():
    """A sweep resumed after a code change would mix versions silently: the tables say so."""
    assert provenance([{"code": "abc"}, {"code": "abc"}]) == "Every run from code abc."
    mixed = provenance([{"code": "abc"}, {"code": "def"}, {}])
    assert "3 versions" in mixed and "abc (1 runs)" in mixed and "unrecorded (1 runs)" in mixed


@pytest.mark.parametrize("argv, said", [
    (["--seeds-of", "nowhere=5"], "--seeds-of nowhere: not a scenario of these tables"),
    (["--seeds-of", "forest2_to_hill2"], "expected SCENARIO=N"),
    (["--profile", "no-such-profile"], "no-such-profile"),
    (["--tables-only"], "holds no runs of a sweep"),
])
def test_tables_command_refuses_bad_sweeps_on_one_line(tmp_path, capsys, argv, said):
    from scenarios.cli import main

    with pytest.raises(SystemExit) if "SCENARIO=N" in said else _no_raise():
        code = main(["tables", "--out", str(tmp_path / "t"), *argv])
        assert code == 2
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "t").exists()


def _no_raise():
    import contextlib

    return contextlib.nullcontext()


def test_partial_sweep_writes_the_tables_it_has(tmp_path):
    """``--tables-only`` on a sweep under way: the scenarios with runs fill their cells, the header says how
    many runs are missing (made here from a finished run of the tiny scenario copied as another seed)."""
    import json

    tables = {"Tiny table": (("tiny_table",), ("miou_h",)), "Other": (("other_table",), ("miou_h",))}
    run = tmp_path / "runs" / "tiny_table-seed0"
    run.mkdir(parents=True)
    fake = {"scenario": {"methods": ["lidar_only"], "selection": {"profile": None, "cd_new": 0.45, "cd_lidar": 0.75}},
            "code": "abc", "methods": {"lidar_only": {"miou_h": 0.5}}}
    (run / "metrics.json").write_text(json.dumps(fake))
    from scenarios.tables import write_tables

    todo = [("tiny_table", 0, run), ("tiny_table", 1, tmp_path / "runs" / "tiny_table-seed1"),
            ("other_table", 0, tmp_path / "runs" / "other_table-seed0")]
    text = write_tables(todo, tmp_path, tables).read_text()
    assert "Partial: 1 of 3 runs done" in text and "No runs yet." in text and "| 0.500 |" in text


def _old_sweep(tmp_path, profile=None):
    """A sweep directory as ``tables`` leaves it (marker and one run), optionally without ``sweep.json``."""
    import json

    from sim.output_dir import mark

    out = tmp_path / "sweep"
    run = out / "runs" / "forest_seq1-seed0"
    run.mkdir(parents=True)
    (run / "metrics.json").write_text(json.dumps({"scenario": {"methods": ["lidar_only"], "selection": {
        "profile": profile, "cd_new": 0.45, "cd_lidar": 0.75}}, "code": "abc",
        "methods": {"lidar_only": {"miou_10": 0.5, "miou_h": 0.5}}}))
    mark(out)
    return out


def test_resume_continues_the_recorded_sweep_and_refuses_another_profile(tmp_path):
    from scenarios.tables import Sweep, resume_sweep
    from sim.output_dir import check_output_dir

    out = _old_sweep(tmp_path, "lite0-sim")
    Sweep(3, {"forest_seq1": 5}, "lite0-sim").record(out)
    check_output_dir(out, resume=True)  # sweep.json is listed as the tool's own while the sweep still runs
    assert resume_sweep(out, None, {}, None) == Sweep(3, {"forest_seq1": 5}, "lite0-sim")
    assert resume_sweep(out, 4, {"hill_seq1": 2}, None) == Sweep(4, {"forest_seq1": 5, "hill_seq1": 2}, "lite0-sim")
    with pytest.raises(ValueError, match="made with profile lite0-sim"):
        resume_sweep(out, None, {}, "paper")


def test_a_sweep_from_before_sweep_json_is_judged_by_its_runs(tmp_path, capsys):
    """Runs that name no profile are not continued under one; ``--tables-only`` writes no ``sweep.json``."""
    from scenarios.cli import main

    out = _old_sweep(tmp_path)
    assert main(["tables", "--out", str(out), "--resume", "--profile", "lite0-sim"]) == 2
    assert "made with profile (each scenario its own)" in capsys.readouterr().err
    assert main(["tables", "--out", str(out), "--tables-only"]) == 0
    assert not (out / "sweep.json").exists()
    assert "Partial: 1 of 24 runs done" in (out / "tables.md").read_text()


def test_a_profile_that_does_not_fit_leaves_an_existing_sweep_alone(tmp_path, capsys):
    from scenarios.cli import main

    out = _old_sweep(tmp_path)
    assert main(["tables", "--out", str(out), "--overwrite", "--profile", "lite0-sim-256"]) == 2
    assert "calibrated at a 256x192" in capsys.readouterr().err
    assert (out / "runs" / "forest_seq1-seed0" / "metrics.json").is_file()


def test_the_all_column_averages_each_seed_over_the_scenarios_that_have_it(tmp_path):
    import json

    from scenarios.tables import write_tables

    def run(name: str, seed: int, value: float):
        d = tmp_path / "runs" / f"{name}-seed{seed}"
        d.mkdir(parents=True)
        (d / "metrics.json").write_text(json.dumps({
            "scenario": {"methods": ["lidar_only"], "selection": {"profile": None, "cd_new": 0.45, "cd_lidar": 0.75}},
            "code": "abc", "seed": seed, "methods": {"lidar_only": {"miou_h": value}}}))
        return name, seed, d

    todo = [run("a", 0, 0.2), run("b", 0, 0.4), run("a", 1, 0.6), run("b", 1, 0.8), run("a", 2, 0.9)]
    write_tables(todo, tmp_path, {"Two": (("a", "b"), ("miou_h",))})
    data = json.loads((tmp_path / "tables.json").read_text())["Two"]["lidar_only"]
    assert data["all.miou_h"] == pytest.approx([0.3, 0.7])  # seed 2 has no run of b: not in the mean
    assert "| all mIoU-H |" in (tmp_path / "tables.md").read_text()


def test_the_optional_tables_add_their_scenarios_to_the_paper_three():
    from scenarios.schema import load_scenario
    from scenarios.tables import TABLES, chosen_tables, table_scenarios

    assert chosen_tables() == TABLES
    both = table_scenarios(chosen_tables(ensemble=True, sequences=True))
    assert {"forest2_from_forest1", "hill2_from_hill1", "forest_hill_forest"} <= set(both)
    for name in both:
        load_scenario(name)


def test_another_commands_output_is_refused_as_a_sweep_on_one_line(tmp_path, capsys):
    """A directory ``alter-sim sweep`` wrote (its sweep.json is a sweep spec) is not taken for a tables sweep."""
    import json

    from scenarios.cli import main
    from sim.output_dir import mark

    out = tmp_path / "other"
    (out / "runs" / "forest_seq1-seed0").mkdir(parents=True)
    (out / "sweep.json").write_text(json.dumps({"written_by": "alter-sim", "spec": {"name": "x", "seeds": 3}}))
    mark(out)
    assert main(["tables", "--out", str(out), "--tables-only"]) == 2
    err = capsys.readouterr().err
    assert "not the record of an `alter-sim tables` sweep" in err and len(err.strip().splitlines()) == 1
    assert not (out / "tables.md").exists()
