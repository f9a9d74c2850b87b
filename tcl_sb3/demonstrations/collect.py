"""Recording demonstrations from a policy, with the per-step ``info`` (cost included)."""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from tcl_sb3.common.costs import true_cost
from tcl_sb3.common.policy import Policy
from tcl_sb3.demonstrations.types import TrajectoryLike, make_trajectory

logger = logging.getLogger(__name__)


def _plain(value: Any) -> Any:
    """Info values as plain Python (JSON-serialisable) values."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


@dataclass
class CollectionRecord:
    """How a set of demonstrations was made (stored beside shipped demonstrations).

    Attributes:
        env_id: The environment id.
        env_kwargs: Its constructor arguments.
        expert: A description of the policy.
        seeds: The reset seed of each kept episode.
        episodes_run: Episodes rolled out in all, kept or not.
        discarded_violating: Episodes dropped because they violated the constraint.
        success_rate: Share of kept episodes whose last ``info["is_success"]`` is true.
        violation_rate: Violating steps / steps over all episodes run (before filtering).
        extra: Free-form details (training budget, seed of the expert...).
    """

    env_id: str
    env_kwargs: dict[str, Any]
    expert: str
    seeds: list[int] = field(default_factory=list)
    episodes_run: int = 0
    discarded_violating: int = 0
    success_rate: float = 0.0
    violation_rate: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)


def collect_demonstrations(
    policy: Policy,
    env_id: str | Callable[[], gym.Env[Any, Any]],
    *,
    n: int = 32,
    seed: int = 0,
    env_kwargs: Mapping[str, Any] | None = None,
    drop_violating: bool = True,
    max_episodes: int | None = None,
    deterministic: bool = True,
    expert_name: str = "policy",
) -> tuple[list[TrajectoryLike], CollectionRecord]:
    """Roll out ``policy`` for ``n`` kept episodes and record them as trajectories.

    Episode ``k`` is reset with seed ``seed + k``. With ``drop_violating`` (the default,
    since inverse constraint learning assumes demonstrations satisfy the constraint),
    episodes with any violating step are discarded and more are run.

    Args:
        policy: Anything with SB3's ``predict``.
        env_id: An env id, or a zero-argument factory.
        n: Demonstrations to keep.
        seed: First episode seed.
        env_kwargs: Constructor arguments for an env id.
        drop_violating: Discard episodes that violate the ground-truth constraint.
        max_episodes: Stop after this many episodes (default ``10 * n``).
        deterministic: Passed to ``predict``. With ``False`` an SB3 model's random
            generators are seeded with ``seed`` first, so sampled rollouts repeat.
        expert_name: Recorded in the returned record.

    Returns:
        The trajectories (with rewards and infos) and a record of how they were made.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}.")
    kwargs = dict(env_kwargs or {})
    if isinstance(env_id, str):
        env = gym.make(env_id, **kwargs)
        name = env_id
    else:
        env = env_id()
        name = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
    limit = max_episodes if max_episodes is not None else 10 * n
    record = CollectionRecord(env_id=name, env_kwargs=kwargs, expert=expert_name)
    trajectories: list[TrajectoryLike] = []
    violating_steps = total_steps = successes = 0
    k = 0
    seed_policy = getattr(policy, "set_random_seed", None)
    if not deterministic and callable(seed_policy):
        seed_policy(seed)  # sampled actions (SB3 models): the same seed, the same episodes
    while len(trajectories) < n and k < limit:
        obs, _ = env.reset(seed=seed + k)
        observations, actions, rewards, infos = [obs], [], [], []
        state: Any = None
        start = np.array([True])
        violated = False
        while True:
            act, state = policy.predict(
                obs, state, episode_start=start, deterministic=deterministic
            )
            start = np.array([False])
            obs, reward, terminated, truncated, info = env.step(act)
            observations.append(obs)
            actions.append(np.asarray(act, dtype=np.float32))
            rewards.append(float(reward))
            infos.append(_plain(info))
            cost = true_cost(info)
            violated = violated or cost > 0.0
            violating_steps += int(cost > 0.0)
            total_steps += 1
            if terminated or truncated:
                break
        if not (drop_violating and violated):
            trajectories.append(
                make_trajectory(
                    np.stack(observations), np.stack(actions), infos, bool(terminated), rewards
                )
            )
            record.seeds.append(seed + k)
            successes += int(bool(infos[-1].get("is_success", False)))
        else:
            record.discarded_violating += 1
        k += 1
    env.close()
    if len(trajectories) < n:
        raise ValueError(
            f"Only {len(trajectories)} of {n} episodes of {name} satisfied the constraint in "
            f"{limit} tries; the policy is not a constraint-respecting expert (pass "
            "drop_violating=False to keep violating episodes)."
        )
    record.episodes_run = k
    record.success_rate = successes / len(trajectories)
    record.violation_rate = violating_steps / max(total_steps, 1)
    logger.info(
        "collected %d demonstrations of %s in %d episodes (%d discarded)",
        n,
        name,
        k,
        record.discarded_violating,
    )
    return trajectories, record
