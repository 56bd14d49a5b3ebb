"""A scripted driver on AlterSim/OffroadDrive-v0: pure pursuit on the trail centreline, steering from the
vehicle's pose. Run: python examples/scripted_driver.py"""

import gymnasium as gym

import sim  # noqa: F401  (registers the environments)
from sim.vehicle.driver import PurePursuitDriver


def run(seconds: float = 10.0, seed: int = 0, **env_kwargs) -> tuple[float, dict]:
    """Drive ``seconds`` of simulated time; returns the total reward and the last info."""
    env = gym.make("AlterSim/OffroadDrive-v0", **env_kwargs)
    obs, info = env.reset(seed=seed)
    base, total = env.unwrapped, 0.0
    driver, dt = PurePursuitDriver(base.world.trail), 1.0 / base.metadata["render_fps"]
    for _ in range(round(seconds / dt)):
        action = base.action_for(*driver.act(info["pose"], info["speed_mps"], dt))
        obs, reward, terminated, truncated, info = env.step(action)
        total += reward
        if terminated or truncated:
            break
    env.close()
    return total, info


if __name__ == "__main__":
    total, info = run()
    print(f"scripted driver: {info['route_m']:.0f} m down the trail in {info['t']:.1f} s, reward {total:.1f}")
