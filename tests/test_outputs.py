"""No command loses a user's data: every command that writes refuses, before any work, an output that exists
(a non-empty directory, a file, the working directory or one above it, a place that cannot be written), and
``--overwrite`` replaces only what alter-sim wrote itself (its marker file)."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pytest
import yaml

from scenarios.cli import main
from sim.output_dir import MARKER, OutputError, check_output_dir, is_ours, mark, publish, staging_dir

TINY = {"name": "tiny", "route": [{"biome": "hill", "length_m": 300}], "duration_s": 3,
        "camera": {"width": 64, "height": 64, "hz": 1.0}, "evaluation": [{"start_s": 0, "end_s": 3}],
        "methods": ["lidar_only", "ssl_labels"]}
"""A valid run of three camera frames (the report's smoothing and sample picking meet their shortest input)."""


def _cli(argv: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code
    return code, err.getvalue()


@pytest.fixture()
def user_dir(tmp_path: Path) -> Path:
    d = tmp_path / "mine"
    d.mkdir()
    (d / "thesis.txt").write_text("years of work")
    return d


def _writers(out: str, scenario: Path) -> list[list[str]]:
    """Every command that writes, aimed at ``out``."""
    return [["run", str(scenario), "--out", out, "--quiet"], ["preview", "--biome", "hill", "--out", out],
            ["labels", "--biome", "hill", "--out", out], ["record", "--biome", "hill", "--out", out, "--quiet"],
            ["tables", "--out", out], ["gate", "--out", out, "--quiet"]]


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    return path


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_directory_alter_sim_did_not_write_is_never_touched(tmp_path, user_dir, overwrite):
    for argv in _writers(str(user_dir), _scenario(tmp_path)):
        code, err = _cli(argv + (["--overwrite"] if overwrite else []))
        assert code == 2 and err.count("\n") == 1 and str(user_dir) in err, (argv, err)
        assert ("not written by alter-sim" if overwrite else "--overwrite") in err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["mine", "tiny.yaml"], "work started (staging made)"
        assert sorted(p.name for p in user_dir.iterdir()) == ["thesis.txt"]
        assert (user_dir / "thesis.txt").read_text() == "years of work"


def test_files_cwd_and_unwritable_places_are_refused_before_any_work(tmp_path, monkeypatch):
    scenario = _scenario(tmp_path)
    a_file = tmp_path / "notes.txt"
    a_file.write_text("keep")
    monkeypatch.chdir(tmp_path)
    cases = {str(a_file): "not a directory", "/proc/x": "cannot write", "..": "working directory",
             ".": "working directory"}
    (tmp_path / "x.txt").write_text("something")  # so that "." is not empty
    for out, words in cases.items():
        for argv in _writers(out, scenario):
            code, err = _cli(argv)
            assert code == 2 and words in err and err.count("\n") == 1, (argv, err)
    assert a_file.read_text() == "keep"
    code, err = _cli(["bench", "sim", "--quick", "--json", str(a_file)])
    assert code == 2 and "--overwrite" in err and a_file.read_text() == "keep"
    code, err = _cli(["distances", str(tmp_path), "--json", str(tmp_path)])
    assert code == 2 and "not a file" in err


def test_run_replaces_its_own_output_only_with_overwrite(tmp_path):
    """A three-frame run writes a whole report; again without --overwrite it is refused, with it replaced."""
    scenario, out = _scenario(tmp_path), tmp_path / "run"
    assert _cli(["run", str(scenario), "--out", str(out), "--quiet"])[0] == 0
    assert is_ours(out) and {"report.md", "metrics.json", "miou_over_time.png", "samples.png"} <= {
        p.name for p in out.iterdir()}
    first = (out / "metrics.json").stat().st_mtime_ns
    code, err = _cli(["run", str(scenario), "--out", str(out), "--quiet"])
    assert code == 2 and "--overwrite" in err and (out / "metrics.json").stat().st_mtime_ns == first
    assert _cli(["run", str(scenario), "--out", str(out), "--quiet", "--overwrite"])[0] == 0
    assert (out / "metrics.json").stat().st_mtime_ns != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run", "tiny.yaml"]  # no staging left behind


def test_publish_refuses_to_replace_a_directory_it_did_not_write(tmp_path, user_dir):
    tmp = staging_dir(user_dir)
    (tmp / "result.txt").write_text("new")
    with pytest.raises(OutputError, match="not written by alter-sim"):
        publish(tmp, user_dir)
    assert not tmp.exists() and sorted(p.name for p in user_dir.iterdir()) == ["thesis.txt"]
    (user_dir / MARKER).write_text("")  # a marker that lists nothing: thesis.txt is still the user's
    with pytest.raises(OutputError, match=r"also holds files it did not write \(thesis.txt\)"):
        check_output_dir(user_dir, overwrite=True)
    mark(user_dir)  # a marker listing every file in it: replaceable
    check_output_dir(user_dir, overwrite=True)


def test_overwrite_keeps_what_the_user_added_to_an_output(tmp_path):
    """A run directory alter-sim wrote, with the user's notes (or the scenario itself) added: never replaced."""
    scenario, out = _scenario(tmp_path), tmp_path / "run"
    assert _cli(["run", str(scenario), "--out", str(out), "--quiet"])[0] == 0
    (out / "notes.md").write_text("what I saw")
    code, err = _cli(["run", str(scenario), "--out", str(out), "--quiet", "--overwrite"])
    assert code == 2 and "notes.md" in err and (out / "notes.md").read_text() == "what I saw"
    (tmp_path / "user.json").write_text('{"mine": 1}')
    code, err = _cli(["bench", "sim", "--quick", "--json", str(tmp_path / "user.json"), "--overwrite"])
    assert code == 2 and "not written by alter-sim" in err and (tmp_path / "user.json").read_text() == '{"mine": 1}'
