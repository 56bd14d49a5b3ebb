"""AlterSim/OffroadDrive-v0 follows Gymnasium's conventions: it passes check_env, vectorises (sync and
async), repeats an episode from its seed, applies reset-time faults to what it observes, and ends an
episode on a crash; the examples run on it."""

from __future__ import annotations

import runpy
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import sim  # noqa: F401
from sim.envs.offroad_drive import NO_COST, STATE_FIELDS, OffroadDriveEnv
from sim.vehicle.contact import obstacle_cost
from sim.world.classes import Surface

ENV_ID = "AlterSim/OffroadDrive-v0"
SMALL = {"route_m": 150.0, "width": 64, "height": 48, "corridor_m": 50.0}
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_check_env_passes():
    env = gym.make(ENV_ID, **SMALL, render_mode="rgb_array").unwrapped
    assert isinstance(env, OffroadDriveEnv)
    check_env(env)
    env.close()


def test_observations_info_and_reset_options():
    env = gym.make(ENV_ID, **SMALL, render_mode="rgb_array")
    obs, info = env.reset(seed=3, options={"biome": "hill", "faults": [{"type": "camera_dropout", "start_s": 0.0,
                                                                        "end_s": 1.0}]})
    assert obs["image"].shape == (48, 64, 3) and obs["state"].shape == (len(STATE_FIELDS),)
    assert env.unwrapped.world.biomes[0].name == "hill"
    for _ in range(5):
        obs, reward, terminated, truncated, info = env.step(np.array([0.0, 0.8], np.float32))
    assert obs["image"].max() == 0 and env.render().max() > 0, "the dropout blanks what is observed, not the view"
    assert (obs["lidar"] > 0).mean() > 0.3 and obs["lidar"].max() <= 200.0
    assert info["speed_mps"] > 2.0 and info["reward_progress"] > 0 and reward == pytest.approx(
        info["reward_progress"] + info["reward_cost"] + info["reward_crash"])
    assert 0 <= info["wheel_cost"].min() and info["wheel_cost"].max() < 2.5, "on the trail: low cost under wheels"
    truth = info["truth"]
    assert truth["cost"].shape == (48, 64) and (truth["cost"] == NO_COST).any() and truth["cost"].max() <= 10
    assert np.allclose(info["pose"][:2, 3], obs["state"][:2], atol=1e-3), "no odometry fault: state is the truth"
    with pytest.raises(ValueError, match="unknown key"):
        env.reset(options={"weather": "rain"})
    with pytest.raises(ValueError, match="route\\[0\\]"):
        env.reset(options={"route": [{"biome": "hill"}]})
    env.close()


def test_sensors_can_be_switched_off():
    env = gym.make(ENV_ID, **SMALL, camera=False, lidar=False)
    obs, info = env.reset(seed=0)
    assert set(obs) == {"state"} and "truth" not in info
    obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    env.close()


def _episode(seed: int, steps: int) -> list:
    env = gym.make(ENV_ID, **SMALL)
    env.action_space.seed(seed)
    out = [env.reset(seed=seed)[0]]
    out += [env.step(env.action_space.sample())[:2] for _ in range(steps)]
    env.close()
    return out


def test_same_seed_same_episode():
    a, b = _episode(7, 6), _episode(7, 6)
    assert all(np.array_equal(a[0][k], b[0][k]) for k in a[0])
    for (oa, ra), (ob, rb) in zip(a[1:], b[1:], strict=True):
        assert ra == rb and all(np.array_equal(oa[k], ob[k]) for k in oa)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_vector_env_of_two(mode):
    kwargs = {"context": "spawn"} if mode == "async" else {}
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode=mode, vector_kwargs=kwargs, **SMALL, lidar=False)
    obs, info = envs.reset(seed=[1, 2])
    assert obs["image"].shape == (2, 48, 64, 3) and obs["state"].shape == (2, len(STATE_FIELDS))
    for _ in range(3):
        obs, reward, terminated, truncated, info = envs.step(np.tile([0.0, 0.7], (2, 1)).astype(np.float32))
    assert reward.shape == (2,) and np.all(reward > 0) and not np.any(terminated)
    assert not np.array_equal(obs["image"][0], obs["image"][1]), "two seeds, two worlds"
    envs.close()


def test_running_into_a_tree_is_a_crash(small_world):
    tree = next(p for p in small_world.parts if p.surface == Surface.TREE)
    base = tree.vertices[0].mean(0)
    T = np.eye(4)
    T[:3, 3] = base + [0.0, 0.0, 0.6]
    assert obstacle_cost(small_world, T, np.array([1.45, 0.8, 0.55])) == 10.0
    T[2, 3] += 40.0
    assert obstacle_cost(small_world, T, np.array([1.45, 0.8, 0.55])) == 0.0


def test_examples_run():
    scripted = runpy.run_path(str(EXAMPLES / "scripted_driver.py"))
    total, info = scripted["run"](seconds=3.0, **SMALL)
    assert total > 10 and info["route_m"] > 10 and abs(info["cross_track_m"]) < 1.5
    random_agent = runpy.run_path(str(EXAMPLES / "random_agent.py"))
    total, info = random_agent["run"](seconds=2.0)
    assert info["t"] > 0 and np.isfinite(total)


def test_bench_gym_prints_its_figures(tmp_path, capsys):
    import json

    from scenarios.cli import main

    assert main(["bench", "gym", "--quick", "--json", str(tmp_path / "gym.json")]) == 0
    figures = json.loads((tmp_path / "gym.json").read_text())
    assert figures["with_sensors"]["steps_per_s"] > 0 and figures["without_sensors"]["steps_per_s"] > 0
    assert figures.pop("written_by") == "alter-sim"
    assert json.loads(capsys.readouterr().out) == figures
