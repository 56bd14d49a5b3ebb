"""A random agent on AlterSim/OffroadDrive-v0, sensors off for speed, until the episode ends.
Run: python examples/random_agent.py"""

import gymnasium as gym

import sim  # noqa: F401  (registers the environments)


def run(seconds: float = 20.0, seed: int = 0) -> tuple[float, dict]:
    """Act at random for up to ``seconds``; returns the total reward and the last info."""
    env = gym.make("AlterSim/OffroadDrive-v0", camera=False, lidar=False, time_limit_s=seconds)
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        total, done = total + reward, terminated or truncated
    env.close()
    return total, info


if __name__ == "__main__":
    total, info = run()
    print(f"random agent: reward {total:.1f} after {info['t']:.1f} s ({info['termination'] or 'time limit'})")
