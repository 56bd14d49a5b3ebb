"""AlterSim/OffroadDrive-v0 refuses every bad input (action, ``reset`` seed and options, constructor argument)
with a one-line ValueError that names it, before any expensive work and without changing the environment;
a script that never calls ``close()`` exits without a traceback. One small environment serves the module:
invalid options fail before building, and the valid ones keep its route, so its world is built once."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

import sim  # noqa: F401  (registers the environment)
from sim.envs.offroad_drive import OffroadDriveEnv
from sim.faults.fault import FAULTS
from sim.world.limits import WorldSizeError
from tests.memory_cap import memory_cap

ENV_ID = "AlterSim/OffroadDrive-v0"
SMALL = {"route_m": 150.0, "width": 32, "height": 24, "corridor_m": 50.0, "world_seed": 5}
ROOT = Path(__file__).resolve().parents[1]
MUD = {"type": "mud", "start_s": 1.0, "end_s": 2.0}
DROPOUT = {"type": "camera_dropout", "start_s": 0.0, "end_s": 1000.0}


@pytest.fixture(scope="module")
def env():
    """A reset environment with a camera dropout for the whole episode (built once, ~1 s)."""
    e = OffroadDriveEnv(**SMALL)
    e.reset(seed=1, options={"faults": [DROPOUT]})
    yield e
    e.close()


def _one_line_error(call, match: str, kind: type[Exception] = ValueError) -> str:
    """The message of the ``kind`` that ``call()`` raises, checked to be one line matching ``match``."""
    with memory_cap(), pytest.raises(kind, match=match) as info:
        call()
    assert "\n" not in str(info.value)
    return str(info.value)


# -- actions ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize(("action", "match"), [
    (np.array([np.nan, 0.0]), r"^action must be finite, got \[nan  0\.\]$"),
    ([0.0, np.inf], r"^action must be finite, got \[ 0\. inf\]$"),
    (None, r"^action must be an array of 2 numbers \[steer, throttle\], got NoneType None$"),
    ("ab", r"got str 'ab'$"),
    ({"steer": 0}, r"got dict \{'steer': 0\}$"),
    ([0.0, [1.0, 2.0]], r"got list \[0\.0, \[1\.0, 2\.0\]\]$"),
    ([True, False], r"got list \[True, False\]$"),
    (np.zeros(3), r"^action must have shape \(2,\) \[steer, throttle\], got shape \(3,\)$"),
    (np.zeros((1, 2)), r"got shape \(1, 2\)$"),
    (0.5, r"got shape \(\)$"),
])
def test_bad_actions_say_what_is_wrong(env, action, match):
    t = env.drive.sim.time
    _one_line_error(lambda: env.step(action), match)
    assert env.drive.sim.time == t, "a refused action does not step"


# -- reset options ---------------------------------------------------------------------------------------

FAULT_CASES = [
    ({**MUD, "colour": 3},
     r"^reset options: faults\[0\]: unknown field 'colour' \(known: type, start_s, end_s, severity, delay_s\)$"),
    ({"type": "mud", "start_s": 1.0}, r"^reset options: faults\[0\]: missing field 'end_s'"),
    ("mud", r"^reset options: faults\[0\]: must be a dict with type, start_s, end_s, severity, delay_s, got 'mud'$"),
    ({**MUD, "type": "lens_flare"}, r"^reset options: faults\[0\]\.type: unknown fault type 'lens_flare' \(known: "),
    ({**MUD, "start_s": float("nan")}, r"^reset options: faults\[0\]\.start_s: must be a finite number >= 0 \(s\)"),
    ({**MUD, "end_s": float("inf")}, r"^reset options: faults\[0\]\.end_s: must be a finite number"),
    ({**MUD, "end_s": 1.0}, r"^reset options: faults\[0\]\.end_s: must be after start_s \(1 s\), got 1$"),
    ({**MUD, "end_s": "2"}, r"^reset options: faults\[0\]\.end_s: must be a number \(s\), got str '2'$"),
    ({**MUD, "severity": 1.5}, r"^reset options: faults\[0\]\.severity: must be a finite number in \[0, 1\], "
                               r"got 1\.5$"),
    ({**MUD, "severity": True}, r"severity: must be a number, got bool True$"),
    ({**MUD, "delay_s": 1.0}, r"delay_s: applies to scan_delay only, not mud$"),
    ({"type": "scan_delay", "start_s": 1, "end_s": 2, "delay_s": 60}, r"delay_s: must be a finite number in \[0, 10\]"),
]


@pytest.mark.parametrize(("fault", "match"), FAULT_CASES)
def test_bad_faults_are_named(env, fault, match):
    _one_line_error(lambda: env.reset(options={"faults": [fault]}), match)


@pytest.mark.parametrize(("options", "match"), [
    (["faults"], r"^reset options: must be a dict with keys biome, route, faults, got list$"),
    ({"weather": "rain", 3: 4}, r"^reset options: unknown key 'weather', 3 \(known: biome, route, faults\)$"),
    ({"faults": "mud"}, r"^reset options: faults: must be a list of fault dicts, got str 'mud'$"),
    ({"faults": [MUD, {**MUD, "type": "glare", "end_s": 3.0}]}, r"^reset options: faults: camera faults Mud and "
                                                                r"Glare overlap \(1\.0-2\.0 s, 1\.0-3\.0 s\)$"),
    ({"faults": [MUD] * 300}, r"^reset options: faults: at most 256 faults, got 300$"),
    ({"biome": "moon"}, r"^reset options: biome: biome 'moon': neither a bundled biome"),
    ({"biome": None}, r"^reset options: biome: must be a biome name \(desert, forest, hill, snow, wetland\) or "
                      r"a YAML file path, "
                      r"got NoneType None$"),
    ({"biome": "forest", "route": []}, r"^reset options: give 'biome' or 'route', not both$"),
])
def test_bad_options_are_named(env, options, match):
    _one_line_error(lambda: env.reset(options=options), match)


@pytest.mark.parametrize(("route", "match"), [
    ([{"biome": "hill", "length_m": True}], r"^reset options: route\[0\]\.length_m: must be a number \(m\), got bool"),
    ([{"biome": "hill", "length_m": "100"}], r"route\[0\]\.length_m: must be a number \(m\), got str '100'$"),
    ([{"biome": "hill", "length_m": float("nan")}], r"route\[0\]\.length_m: must be a finite number > 0 \(m\), "
                                                    r"got nan$"),
    ([{"biome": "hill", "length_m": -5}], r"route\[0\]\.length_m: must be a finite number > 0 \(m\), got -5$"),
    ([{"biome": "hill", "length_m": 10**400}], r"route\[0\]\.length_m: must be a finite number > 0"),
    ([{"biome": "hill", "length_m": 100, "width_m": 3}], r"route\[0\]: unknown field 'width_m'"),
    ([{"biome": "hill"}], r"route\[0\]: missing field 'length_m'"),
    ([{"biome": 7, "length_m": 100}], r"route\[0\]\.biome: must be a biome name"),
    (["hill"], r"route\[0\]: must be \{'biome': NAME, 'length_m': METRES\}, got 'hill'$"),
    ([], r"^reset options: route: must be a list of 1 to 64 segments, got \[\]$"),
    ({"biome": "hill"}, r"^reset options: route: must be a list of 1 to 64 segments"),
])
def test_bad_route_segments_are_named(env, route, match):
    _one_line_error(lambda: env.reset(options={"route": route}), match)


@pytest.mark.parametrize("route, match", [
    ([{"biome": "hill", "length_m": 1e8}], r"^reset options: route: \d+ m of route, more than the limit of 10000 m$"),
    ([{"biome": "forest", "length_m": 4000}] * 3, r"^reset options: route: 12000 m of route, more than the limit"),
    ([{"biome": "forest", "length_m": 3000}] * 3, r"^reset options: route: .*terrain (tiles|grid)"),
])
def test_a_route_over_the_limits_fails_without_allocating(env, route, match):
    with memory_cap():
        _one_line_error(lambda: env.reset(options={"route": route}), match, WorldSizeError)


def test_the_registered_id_refuses_the_same_way():
    e = gym.make(ENV_ID, **SMALL)
    _one_line_error(lambda: e.reset(options={"route": [{"biome": "hill", "length_m": 1e8}]}), "limit of 10000 m")
    _one_line_error(lambda: e.reset(seed=-1), r"^reset seed: must be an integer >= 0, got int -1$")
    e.close()


def test_a_failed_reset_leaves_the_episode_untouched(env):
    """Nothing changes before every option is checked: same world, faults and random state; the episode goes
    on, still under the old dropout (a new route's world is not built for faults that then fail)."""
    env.reset(seed=1, options={"faults": [DROPOUT]})
    before = env.step(np.array([0.0, 0.5], np.float32))[4]["t"]
    world, faults, rng = env.world, env.faults, env.np_random.bit_generator.state
    bad = {"route": [{"biome": "hill", "length_m": 120.0}], "faults": [{**MUD, "end_s": 0.5}]}
    _one_line_error(lambda: env.reset(seed=9, options=bad), r"^reset options: faults\[0\]\.end_s: must be after")
    assert env.world is world and env.faults is faults and env.np_random.bit_generator.state == rng
    obs, _, _, _, info = env.step(np.array([0.0, 0.5], np.float32))
    assert info["t"] > before and obs["image"].max() == 0, "the old episode and its dropout go on"


# -- constructor arguments -------------------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "match", "kind"), [
    ({"width": 4096}, r"^width: must be an integer in \[16, 2048\] \(pixels\), got int 4096$", ValueError),
    ({"height": 8}, r"^height: must be an integer in \[16, 2048\] \(pixels\), got int 8$", ValueError),
    ({"width": 32.0}, r"^width: must be an integer .*, got float 32\.0$", ValueError),
    ({"height": True}, r"^height: .*got bool True$", ValueError),
    ({"control_hz": 0}, r"^control_hz: must be a finite number in \[0\.1, 200\] \(Hz\), got 0$", ValueError),
    ({"control_hz": 1e4}, r"^control_hz: .*got 10000\.0$", ValueError),
    ({"control_hz": float("nan")}, r"^control_hz: .*got nan$", ValueError),
    ({"time_limit_s": float("inf")}, r"^time_limit_s: must be a finite number in \(0, 3600\] \(s\), got inf$",
     ValueError),
    ({"time_limit_s": 0}, r"^time_limit_s: .*got 0$", ValueError),
    ({"route_m": 1e8}, r"^route_m: 100000000 m of route, more than the limit of 10000 m$", WorldSizeError),
    ({"route_m": "150"}, r"^route_m: must be a number \(m\), got str '150'$", ValueError),
    ({"route_m": -1.0}, r"^route_m: must be a finite number > 0 \(m\), got -1\.0$", ValueError),
    ({"corridor_m": 1e6}, r"^corridor_m: must be a finite number in \[25, 200\] \(m\), got 1000000\.0$", ValueError),
    ({"cost_weight": float("nan")}, r"^cost_weight: must be a finite number, got nan$", ValueError),
    ({"crash_penalty": None}, r"^crash_penalty: must be a number, got NoneType None$", ValueError),
    ({"world_seed": -1}, r"^world_seed: must be an integer in \[0, 4294967295\], got int -1$", ValueError),
    ({"world_seed": 2**32}, r"^world_seed: .*got int 4294967296$", ValueError),
    ({"world_seed": 1.5}, r"^world_seed: .*got float 1\.5$", ValueError),
    ({"biome": "moon"}, r"^biome: biome 'moon': neither a bundled biome \(desert, forest, hill, snow, wetland\) "
                        r"nor a file; a relative",
     ValueError),
    ({"biome": 3}, r"^biome: must be a biome name \(desert, forest, hill, snow, wetland\) or a YAML file path, "
                     r"got int 3$", ValueError),
    ({"camera": "yes"}, r"^camera: must be True or False, got str 'yes'$", ValueError),
    ({"render_mode": "human"}, r"^render_mode: must be one of \['rgb_array'\] or None, got 'human'$", ValueError),
])
def test_bad_constructor_arguments_are_named(kwargs, match, kind):
    _one_line_error(lambda: OffroadDriveEnv(**{**SMALL, **kwargs}), match, kind)


def test_numpy_scalars_are_accepted_and_normalised():
    e = OffroadDriveEnv(**{**SMALL, "width": np.int64(32), "control_hz": np.float32(10), "world_seed": np.uint32(5)})
    assert type(e.world_seed) is int and e.observation_space["image"].shape == (24, 32, 3)
    e.close()


# -- exit without close ----------------------------------------------------------------------------------

def test_a_script_that_never_closes_exits_cleanly():
    script = textwrap.dedent(f"""
        import gymnasium as gym
        import numpy as np
        import sim
        env = gym.make("{ENV_ID}", render_mode="rgb_array", **{SMALL!r})
        env.reset(seed=0)
        env.step(np.zeros(2, np.float32))
        env.render()
    """)
    run = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True, text=True, timeout=120,
                         env={**os.environ, "MUJOCO_GL": "osmesa"})
    assert run.returncode == 0, run.stderr
    assert "Traceback" not in run.stderr and "Exception ignored" not in run.stderr, run.stderr


# -- property: random options either reset or fail cleanly -----------------------------------------------

JUNK = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30), st.floats(allow_nan=True),
                 st.text(max_size=6), st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=3),
                                                                                          st.integers(), max_size=2))
NUMBER = st.one_of(st.floats(0, 20), JUNK)
GOOD_SEGMENT = {"biome": "forest", "length_m": 150.0}
"""The only valid route the strategies make: the environment's own, so its world is reused, never rebuilt."""
BAD_SEGMENT = st.one_of(JUNK, st.fixed_dictionaries({"biome": st.one_of(st.sampled_from(["moon", ""]), JUNK),
                                                     "length_m": NUMBER}),
                        st.fixed_dictionaries({"biome": st.just("forest"),
                                               "length_m": st.sampled_from([0, -1, 1e8, np.nan, np.inf, "150"])}))
ROUTE = st.one_of(st.just([GOOD_SEGMENT]), JUNK, st.lists(BAD_SEGMENT, min_size=1, max_size=3).flatmap(
    lambda bad: st.permutations([*bad, GOOD_SEGMENT])))
GOOD_FAULT = st.builds(lambda kind, t0, length, sev: {"type": kind, "start_s": t0, "end_s": t0 + length,
                                                      "severity": sev},
                       st.sampled_from(sorted(FAULTS)), st.floats(0, 10), st.floats(0.1, 5), st.floats(0, 1))
FAULT = st.one_of(
    GOOD_FAULT,
    st.fixed_dictionaries({"type": st.one_of(st.sampled_from(sorted(FAULTS) + ["lens"]), JUNK),
                           "start_s": NUMBER, "end_s": NUMBER},
                          optional={"severity": NUMBER, "delay_s": NUMBER, "colour": JUNK}),
    JUNK)
OPTIONS = st.one_of(
    st.fixed_dictionaries({}, optional={"route": st.just([GOOD_SEGMENT]), "faults": st.lists(GOOD_FAULT, max_size=2)}),
    st.fixed_dictionaries({}, optional={"biome": st.one_of(st.just("forest"), st.just("moon"), JUNK), "route": ROUTE,
                                        "faults": st.one_of(st.lists(FAULT, max_size=3), JUNK),
                                        "weather": JUNK}),
    JUNK)


@settings(max_examples=40, deadline=None)
@given(options=OPTIONS)
def test_random_options_reset_or_fail_in_one_line(env, options):
    world = env.world
    try:
        with memory_cap():
            obs, _ = env.reset(options=options)
    except ValueError as exc:
        assert str(exc).startswith("reset options: ") and "\n" not in str(exc), str(exc)
        event("refused")
    else:
        assert env.observation_space.contains(obs)
        event("reset")
    assert env.world is world, "every valid option keeps the environment's route"
