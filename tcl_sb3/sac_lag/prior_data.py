"""Prior transitions mixed into a learner's minibatches (RLPD's symmetric sampling).

The pieces :class:`~tcl_sb3.sac_lag.base.SACBase` uses for its ``demonstrations``: check
them against the env's spaces, label them with the env's batched
``transition_reward_and_cost``, and sample them as replay minibatches (Ball et al. 2023,
"Efficient Online Reinforcement Learning with Offline Data").
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv

from tcl_sb3.demonstrations import Demonstrations, TransitionsLike, as_transitions
from tcl_sb3.sac_lag.buffers import CostReplayBufferSamples

LABELS = "transition_reward_and_cost"


class PriorTransitions(NamedTuple):
    """Prior transitions checked against the env's spaces, as ``float32`` arrays.

    Attributes:
        transitions: The transitions as read (for labels that need their ``infos``).
        obs: Observations before each step, ``(n, *obs_shape)``.
        next_obs: Observations after each step.
        acts: The env actions, clipped to the action box (the env clips them too).
        dones: Terminal flags, ``(n,)``.
    """

    transitions: TransitionsLike
    obs: np.ndarray
    next_obs: np.ndarray
    acts: np.ndarray
    dones: np.ndarray


def check_prior_transitions(
    demonstrations: Demonstrations, observation_space: spaces.Space, action_space: spaces.Space
) -> PriorTransitions:
    """Read ``demonstrations`` and check their shapes against the env's spaces.

    Args:
        demonstrations: Anything :func:`tcl_sb3.demonstrations.as_transitions` reads.
        observation_space: The env's observation space.
        action_space: The env's action space (a ``Box``).

    Returns:
        The arrays.

    Raises:
        ValueError: On a non-Box action space or shapes that do not match the env's.
    """
    transitions = as_transitions(demonstrations)
    obs = np.asarray(transitions.obs, dtype=np.float32)
    next_obs = np.asarray(transitions.next_obs, dtype=np.float32)
    acts = np.asarray(transitions.acts, dtype=np.float32)
    if not isinstance(action_space, spaces.Box):
        raise ValueError("Demonstrations need a Box action space.")
    if next_obs.shape[1:] != observation_space.shape or obs.shape != next_obs.shape:
        raise ValueError(
            f"Demonstration observations have shape {next_obs.shape[1:]}, the env's "
            f"{observation_space.shape}."
        )
    if acts.shape[1:] != action_space.shape:
        raise ValueError(
            f"Demonstration actions have shape {acts.shape[1:]}, the env's {action_space.shape}."
        )
    # The env clips out-of-box actions: the action the expert applied
    acts = np.clip(acts, action_space.low, action_space.high)
    dones = np.asarray(transitions.dones, dtype=np.float32).reshape(-1)
    return PriorTransitions(transitions, obs, next_obs, acts, dones)


def env_labels(
    env: VecEnv | None, next_obs: np.ndarray, actions: np.ndarray, learner: str
) -> tuple[np.ndarray, np.ndarray]:
    """The env's batched ``transition_reward_and_cost(next_obs, actions)``, checked.

    The first env of the ``VecEnv`` answers; the outermost wrapper that has the method
    wins (a :class:`~tcl_sb3.transfer.RewardDecompositionWrapper` labels with the new task
    reward and the learned cost).

    Args:
        env: The learner's env.
        next_obs: Observations after each step, ``(n, *obs_shape)``.
        actions: The env actions (clipped to the box), ``(n, action_dim)``.
        learner: The learner's name, for the error message.

    Returns:
        Rewards and costs, each of shape ``(n,)``, ``float64``.

    Raises:
        ValueError: If the env has no ``transition_reward_and_cost``, it returns the wrong
            shapes, or a label is not finite in ``float32`` (the dtype labels are stored in).
    """
    if env is None or not env.has_attr(LABELS):
        raise ValueError(
            f"{learner} relabels demonstrations with the env's batched "
            f"`{LABELS}(next_obs, actions) -> (rewards, costs)`, which this env does not "
            "have (every tcl_gym env and RewardDecompositionWrapper do): add it to the "
            "env or override `label_demonstrations`."
        )
    rewards, costs = env.env_method(LABELS, next_obs, actions, indices=[0])[0]
    rewards = np.asarray(rewards, dtype=np.float64).reshape(-1)
    costs = np.asarray(costs, dtype=np.float64).reshape(-1)
    if rewards.shape != (len(next_obs),) or costs.shape != (len(next_obs),):
        raise ValueError(
            f"`{LABELS}` must return one reward and one cost per transition "
            f"({len(next_obs)}), got shapes {rewards.shape} and {costs.shape}."
        )
    for what, values in (("rewards", rewards), ("costs", costs)):
        # Stored as float32: 1e39 is finite here and inf there
        with np.errstate(over="ignore"):
            bad = np.flatnonzero(~np.isfinite(values.astype(np.float32)))
        if bad.size:
            raise ValueError(
                f"`{LABELS}` returned {what} that are not finite in float32 (the dtype they "
                f"are stored in): transition {int(bad[0])} has {float(values[bad[0]])!r}; "
                "return finite values of magnitude below 3.4e38."
            )
    return rewards, costs


def sample_prior_batch(tensors: tuple[th.Tensor, ...], batch_size: int) -> CostReplayBufferSamples:
    """A uniform minibatch of prior transitions, as replay samples.

    Args:
        tensors: Observations, normalised actions, next observations, dones, rewards and
            costs, one row per transition.
        batch_size: Number of transitions.

    Returns:
        The batch.
    """
    obs, actions, next_obs, dones, rewards, costs = tensors
    # The global numpy RNG, as SB3's buffers (seeded by set_random_seed)
    index = th.as_tensor(
        np.random.randint(0, len(obs), size=batch_size),  # noqa: NPY002
        device=obs.device,
    )
    return CostReplayBufferSamples(
        obs[index], actions[index], next_obs[index], dones[index], rewards[index], costs[index]
    )


def concatenate_batches(
    agent: CostReplayBufferSamples, prior: CostReplayBufferSamples
) -> CostReplayBufferSamples:
    """The agent's samples followed by the prior ones (each field concatenated)."""
    return CostReplayBufferSamples(
        *(th.cat([a, p]) for a, p in zip(agent[:6], prior[:6], strict=True))
    )


__all__ = [
    "LABELS",
    "PriorTransitions",
    "check_prior_transitions",
    "concatenate_batches",
    "env_labels",
    "sample_prior_batch",
]
