"""Property-based: mutated biome files and junk command lines end in one clean line (BiomeError, or exit 2 from
``alter-sim``), within a memory cap, and never touch what the user has on disk."""

from __future__ import annotations

import contextlib
import io
import math

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scenarios.cli import main
from sim.world.biome import BiomeError, load_biome, resolve_biome_path
from sim.world.limits import WorldSizeError, total_density
from sim.world.route import RouteSpec, Segment
from sim.world.terrain_spec import TerrainSpec
from sim.world.world_size import check_world_size
from tests.memory_cap import memory_cap

FOREST = yaml.safe_load(resolve_biome_path("forest").read_text())
JUNK = st.one_of(st.text(max_size=6), st.integers(-10**30, 10**30), st.floats(allow_nan=True, allow_infinity=True),
                 st.none(), st.booleans(), st.lists(st.floats(-3, 3), max_size=4), st.just("1e6"), st.just(1e9),
                 st.just([16, -6]), st.just([2.5, -1, 0.5]), st.dictionaries(st.text(max_size=3), st.integers(),
                                                                              max_size=2))
ONE_LINE = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def _paths(doc, prefix=()):
    """Every key path of a nested mapping, lists included (by index)."""
    items = doc.items() if isinstance(doc, dict) else enumerate(doc) if isinstance(doc, list) else ()
    for k, v in items:
        yield prefix + (k,)
        yield from _paths(v, prefix + (k,))


BIOME_PATHS = list(_paths(FOREST))


def _mutate(doc, path, value, drop: bool):
    for key in path[:-1]:
        doc = doc[key]
    if drop and isinstance(doc, dict):
        del doc[path[-1]]
    else:
        doc[path[-1]] = value


@ONE_LINE
@given(path=st.sampled_from(BIOME_PATHS), value=JUNK, drop=st.booleans())
def test_mutated_biome_files_load_or_fail_on_one_line(tmp_path, path, value, drop):
    doc = yaml.safe_load(yaml.safe_dump(FOREST))
    _mutate(doc, path, value, drop)
    file = tmp_path / "mutant.yaml"
    file.write_text(yaml.safe_dump(doc))
    with memory_cap():
        try:
            biome = load_biome(file)
        except BiomeError as exc:
            assert str(file) in str(exc) and "\n" not in str(exc)
            return
        density = total_density(biome)
        assert math.isfinite(density) and 0 <= density <= 4000
        route = RouteSpec(segments=(Segment(str(file), 300.0),))
        try:  # a valid biome's world is sized (and maybe refused) without building anything
            check_world_size(route, TerrainSpec(), 0, {str(file): biome})
        except WorldSizeError as exc:
            assert "objects" in str(exc) and "\n" not in str(exc)


@ONE_LINE
@given(cut=st.integers(0, 3000), junk=st.binary(max_size=64))
def test_truncated_and_binary_biome_files_fail_on_one_line(tmp_path, cut, junk):
    text = resolve_biome_path("forest").read_bytes()
    for body in (text[:cut], junk, text[:cut] + junk):
        file = tmp_path / "cut.yaml"
        file.write_bytes(body)
        with memory_cap():
            try:
                load_biome(file)
            except BiomeError as exc:
                assert str(file) in str(exc) and "\n" not in str(exc)


COMMANDS = {"run": ["SCENARIO"], "preview": ["--biome", "BIOME"], "labels": ["--biome", "BIOME"],
            "record": ["--biome", "BIOME"], "tables": [], "gate": [], "distances": ["LOG"],
            "bench": ["sim"]}
JSON_OUT = ("bench", "distances")  # the commands whose output is a --json file; the rest write to --out
FLAGS = ["--seconds", "--seed", "--width", "--height", "--hz", "--speed", "--window", "--step", "--every",
         "--seeds", "--workers", "--threads", "--sensor-seed", "--precision", "--cpu", "--inject", "--biome",
         "--out", "--json", "--overwrite", "--resume", "--quiet", "--profile", "--seeds-of", "--tables-only",
         "--ensemble", "--bogus"]
VALUES = st.one_of(st.sampled_from(["nan", "inf", "-inf", "-1", "0", "1e30", "1" * 40, "", "forest", "hill",
                                    "TRAP", "/proc/x", "..", "x" * 5000, "3", "0.5", "avx2", "all"]),
                   st.text(max_size=8), st.integers(-10**12, 10**12).map(str), st.floats().map(str))


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(sorted(COMMANDS)), flags=st.lists(st.tuples(st.sampled_from(FLAGS), VALUES),
                                                                 max_size=4), positional=VALUES)
def test_junk_command_lines_exit_2_on_one_line_without_work(tmp_path, command, flags, positional):
    """Every output points at a directory the user owns (named last, so no fuzzed flag before it can point it
    elsewhere), so a command line that parses is still refused before it can do any work; whatever the junk,
    one line and exit 2, and the user's file stays."""
    trap = tmp_path / "trap"
    trap.mkdir(exist_ok=True)
    (trap / "keep.txt").write_text("mine")
    fill = {"SCENARIO": positional, "BIOME": positional, "LOG": positional, "TRAP": str(trap)}
    argv = [command] + [fill.get(a, a) for a in COMMANDS[command]]
    for flag, value in flags:
        argv += [flag] if flag in ("--overwrite", "--resume", "--quiet") else [flag, fill.get(value, value)]
    argv += ["--json" if command in JSON_OUT else "--out", str(trap)]  # a --json directory is refused too
    err = io.StringIO()
    with memory_cap(), contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    assert code == 2, (argv, err.getvalue())
    assert err.getvalue().count("\n") == 1 and "Traceback" not in err.getvalue(), (argv, err.getvalue())
    assert [p.name for p in trap.iterdir()] == ["keep.txt"] and (trap / "keep.txt").read_text() == "mine"
