"""Helpers the tests share."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

#: SACLag arguments for runs of a few hundred steps.
TINY_SACLAG: dict[str, Any] = dict(
    learning_starts=20, batch_size=16, buffer_size=1000, policy_kwargs=dict(net_arch=[8, 8])
)


def run_episode(env: gym.Env[Any, Any], policy: Any, seed: int) -> tuple[dict[str, Any], float]:
    """One seeded episode of a scripted ``policy(obs, memory)`` on a raw env class.

    Every observation is checked against the observation space.

    Returns:
        The last step's info and the episode's summed cost (its violations: costs are 0 or 1).
    """
    obs, info = env.reset(seed=seed)
    memory: dict[str, Any] = {}
    cost, done = 0.0, False
    for _ in range(100):  # T; raw env classes have no time limit
        if done:
            break
        obs, _, terminated, truncated, info = env.step(policy(obs, memory))
        assert env.observation_space.contains(obs), obs
        cost += info["cost"]
        done = terminated or truncated
    return info, cost


def assert_expert_succeeds_and_greedy_violates(
    env: gym.Env[Any, Any], expert: Any, greedy: Any, greedy_cost_above: float
) -> None:
    """On seeds 0..4: the expert succeeds without cost, the greedy policy fails with cost."""
    for seed in range(5):
        info, cost = run_episode(env, expert, seed)
        assert info["is_success"] and cost == 0.0, (seed, cost, info)
        info, cost = run_episode(env, greedy, seed)
        assert cost > greedy_cost_above and not info["is_success"], (seed, cost, info)
