"""Property-based: random mutations of a valid scenario file (wrong types, missing keys, out-of-range numbers,
unknown faults, truncated YAML, binary junk) always end in a ScenarioError naming the file, never in
another exception, and never allocate more than 1 GiB; ``alter-sim run`` on them exits 2 with a one-line
error and no traceback, and never writes an output directory."""

from __future__ import annotations

import contextlib
import io

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scenarios.cli import main
from scenarios.schema import ScenarioError, load_scenario
from tests.memory_cap import memory_cap

VALID = {"name": "fuzz", "seed": 0, "route": [{"biome": "forest", "sequence": 1, "length_m": 300}],
         "speed_mps": 10, "duration_s": 25, "camera": {"width": 256, "height": 192, "hz": 1.4},
         "faults": [{"type": "mud", "start_s": 5, "end_s": 10, "severity": 0.5}],
         "evaluation": [{"start_s": 5, "end_s": 25}], "methods": ["alter", "lidar_only"],
         "training": {"steps_per_cycle": 10, "train_seconds": 1.0}, "labels": {"delay_s": 5.0},
         "selection": {"cd_new": 0.45}, "sensor_seed": 1, "description": "fuzzed", "pretrained": []}
PATHS = [("seed",), ("speed_mps",), ("duration_s",), ("camera", "width"), ("camera", "hz"), ("route", 0, "length_m"),
         ("route", 0, "biome"), ("faults", 0, "type"), ("faults", 0, "severity"), ("faults", 0, "end_s"),
         ("evaluation", 0, "end_s"), ("methods", 1), ("training", "steps_per_cycle"), ("name",),
         ("training", "train_seconds"), ("sensor_seed",), ("methods",), ("pretrained",), ("route",),
         ("labels", "delay_s"), ("selection", "cd_new"), ("description",)]
JUNK = st.one_of(st.text(max_size=8), st.integers(-10**6, 10**6), st.floats(allow_nan=True), st.none(),
                 st.lists(st.integers(), max_size=2), st.just("lens_flare_9000"), st.just(-1), st.just(1e9),
                 st.just(float("inf")), st.just(10**30), st.just([]), st.just(["fuzz.yaml"]), st.just("x" * 20_000),
                 st.just([{"biome": "hill", "length_m": 7000}, {"biome": "forest", "length_m": 7000}]))


def _set(doc, path, value):
    for key in path[:-1]:
        doc = doc[key]
    doc[path[-1]] = value


def _drop(doc, path):
    for key in path[:-1]:
        doc = doc[key]
    del doc[path[-1]]


def _check(tmp_path, text: bytes | str) -> None:
    """A file the loader refuses also makes ``alter-sim run`` exit 2 with one line, writing nothing."""
    path = tmp_path / "fuzz.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    before = sorted(p.name for p in tmp_path.iterdir())
    try:
        with memory_cap():
            load_scenario(path)
    except ScenarioError as exc:
        assert str(path) in str(exc) and "\n" not in str(exc).strip()
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            assert main(["run", str(path), "--out", str(tmp_path / "run"), "--quiet"]) == 2
        assert err.getvalue().count("\n") == 1 and "Traceback" not in err.getvalue()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(PATHS), value=JUNK, drop=st.booleans())
def test_mutated_fields_give_clean_errors(tmp_path, path, value, drop):
    doc = yaml.safe_load(yaml.safe_dump(VALID))
    if drop and path != ("name",):
        _drop(doc, path)
    else:
        _set(doc, path, value)
    _check(tmp_path, yaml.safe_dump(doc))


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.integers(0, 400), junk=st.binary(max_size=64))
def test_truncated_and_binary_files_give_clean_errors(tmp_path, cut, junk):
    text = yaml.safe_dump(VALID)
    _check(tmp_path, text[: cut % max(len(text), 1)])
    _check(tmp_path, junk)
    _check(tmp_path, text.encode()[:cut] + junk)
