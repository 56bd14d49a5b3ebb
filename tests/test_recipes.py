"""Training recipes: a scenario or a flag names one, its fields fill what the scenario does not set, and a bad
one is refused naming its file and field before anything runs."""

from __future__ import annotations

import pytest

from scenarios.runner import learner_config
from scenarios.schema import CATALOG, ScenarioError, load_scenario
from scenarios.tables import Sweep, resume_sweep
from scenarios.training_recipe import bundled_recipes


@pytest.mark.parametrize("recipe", bundled_recipes())
def test_every_bundled_recipe_fits_every_catalog_scenario(recipe):
    for path in sorted(CATALOG.glob("*.yaml")):
        load_scenario(path, overrides={"training": {"recipe": recipe}})


def test_the_paper_recipe_is_the_defaults_and_lean_halves_the_batch():
    plain = load_scenario("forest2_to_hill2")
    paper = load_scenario("forest2_to_hill2", overrides={"training": {"recipe": "paper"}})
    lean = load_scenario("forest2_to_hill2", overrides={"training": {"recipe": "lean"}})
    assert paper.training.model_dump(exclude={"recipe"}) == plain.training.model_dump(exclude={"recipe"})
    assert lean.training.batch_frames == 5 and learner_config(lean).train.batch_frames == 5


def test_the_scenario_own_fields_win_over_its_recipe():
    sc = load_scenario("forest2_to_hill2", overrides={"training": {"recipe": "lean-s4", "batch_frames": 2}})
    assert sc.training.batch_frames == 2 and learner_config(sc).decoder_widths == (96, 64, 32)


@pytest.mark.parametrize(("text", "problem"), [
    ("name: x\ntraining: {batch_frames: 0}\n", "training.batch_frames: Input should be greater"),
    ("name: x\ntraining: {decoder_widths: [96, 64, 32, 16, 8]}\n", "training.decoder_widths"),
    ("name: x\ntraining: {batch_frams: 3}\n", "training.batch_frams: Extra inputs"),
    ("name: x\ntraining: {recipe: lean}\n", "cannot name another recipe"),
    ("- just a list\n", "expected a mapping"),
])
def test_a_bad_recipe_is_refused_naming_its_file_and_field(tmp_path, capsys, text, problem):
    from scenarios.cli import main

    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ScenarioError, match=problem):
        load_scenario("smoke", overrides={"training": {"recipe": str(bad)}})
    out = tmp_path / "out"
    assert main(["run", "smoke", "--recipe", str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--recipe" in err and str(bad) in err and not out.exists()


def test_a_sweep_lays_its_recipe_over_every_run_and_resumes_only_under_it(tmp_path):
    sweep = Sweep(seeds=1, recipe="lean")
    assert sweep.overrides() == {"training": {"recipe": "lean"}}
    out = tmp_path / "sweep"
    sweep.record(out)
    assert resume_sweep(out, None, {}, None) == sweep
    with pytest.raises(ValueError, match="--recipe paper: the runs in .* were made with recipe lean"):
        resume_sweep(out, None, {}, None, "paper")
