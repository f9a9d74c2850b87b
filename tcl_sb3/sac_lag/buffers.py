"""A replay buffer that stores the per-step constraint cost beside the reward."""

from __future__ import annotations

from typing import Any, NamedTuple, cast

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

from tcl_sb3.common.costs import COST_DTYPE, check_finite_as, costs_from_infos


class CostReplayBufferSamples(NamedTuple):
    """:class:`stable_baselines3.common.type_aliases.ReplayBufferSamples` plus ``costs``.

    The fields and their meaning are those of SB3's samples (same names, so code written
    for them reads these), with the per-step cost ``c(s, a)`` added, shape ``(batch, 1)``.
    """

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    costs: th.Tensor
    # For n-step replay buffers (not used by CostReplayBuffer, kept for SB3 code reading it)
    discounts: th.Tensor | None = None


class CostReplayBuffer(ReplayBuffer):
    """SB3's :class:`~stable_baselines3.common.buffers.ReplayBuffer` that also stores costs.

    ``add`` reads the per-step cost from ``infos[i]["cost"]`` (the observations, rewards and
    the rest are stored exactly as SB3 does), and ``sample`` returns
    :class:`CostReplayBufferSamples`. Costs are never normalised by ``VecNormalize``.

    ``add`` is the door every cost and reward passes to reach a learner: a cost must be a
    real number and both must be finite once cast to the buffer's ``float32``
    (:func:`tcl_sb3.common.costs.costs_from_infos`); otherwise it raises ``ValueError``
    naming the env index and the value, and stores nothing of the step.

    Args:
        buffer_size: Maximum number of transitions stored (over all envs).
        observation_space: The observation space.
        action_space: The action space.
        device: PyTorch device of the sampled tensors.
        n_envs: Number of parallel environments.
        optimize_memory_usage: SB3's memory-efficient variant (observations stored once).
        handle_timeout_termination: Treat time-limit truncations as non-terminal (SB3's
            default, see SB3 issue #284).
        require_cost: Whether a step without ``info["cost"]`` raises ``ValueError``. When
            ``False`` a missing cost is stored as NaN.
    """

    costs: np.ndarray

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
        require_cost: bool = True,
    ) -> None:
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.require_cost = require_cost
        self.costs = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """Store one vectorised transition; the cost is read from ``infos[i]["cost"]``.

        Args:
            obs: Observations, shape ``(n_envs, *obs_shape)``.
            next_obs: Next observations (terminal observations at episode ends).
            action: Actions (scaled to [-1, 1]), shape ``(n_envs, action_dim)``.
            reward: Rewards, shape ``(n_envs,)``.
            done: Episode-end flags, shape ``(n_envs,)``.
            infos: The step's infos, one dict per env, each with a ``"cost"`` entry.

        Raises:
            ValueError: If a cost is missing (with ``require_cost``) or not a real number, or
                a cost or reward is not finite in ``float32``; the buffer is left unchanged.
        """
        # Check the cost and the reward first so that a bad step leaves the buffer untouched
        costs = costs_from_infos(infos, required=self.require_cost)
        rewards = np.asarray(reward, dtype=np.float64).reshape(-1)
        with np.errstate(over="ignore"):
            finite = np.isfinite(rewards.astype(COST_DTYPE))
        for i in np.flatnonzero(~finite):
            check_finite_as(float(rewards[i]), what=f"The reward of env {i}")
        self.costs[self.pos] = costs
        super().add(obs, next_obs, action, reward, done, infos)

    def sample(  # type: ignore[override]
        self, batch_size: int, env: VecNormalize | None = None
    ) -> CostReplayBufferSamples:
        """Sample a batch of transitions uniformly.

        Args:
            batch_size: Number of transitions.
            env: A ``VecNormalize`` env to normalise observations and rewards with.

        Returns:
            The batch, with ``costs``.
        """
        return super().sample(batch_size, env=env)  # type: ignore[return-value]

    def _get_samples(  # type: ignore[override]
        self, batch_inds: np.ndarray, env: VecNormalize | None = None
    ) -> CostReplayBufferSamples:
        # SB3's ReplayBuffer._get_samples, with the costs of the same (index, env) pairs.
        # The global numpy RNG, as SB3's buffers: `set_random_seed` seeds it.
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))  # noqa: NPY002

        if self.optimize_memory_usage:
            next_obs = self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :]
        else:
            next_obs = self.next_observations[batch_inds, env_indices, :]

        obs = self.observations[batch_inds, env_indices, :]
        data = (
            # A Box-observation buffer: _normalize_obs returns an array, never a dict.
            cast(np.ndarray, self._normalize_obs(obs, env)),
            self.actions[batch_inds, env_indices, :],
            cast(np.ndarray, self._normalize_obs(next_obs, env)),
            # Only use dones that are not due to timeouts
            (
                self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])
            ).reshape(-1, 1),
            self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env),
            self.costs[batch_inds, env_indices].reshape(-1, 1),
        )
        # Each array is a fresh copy (fancy indexing, arithmetic): no second copy is needed
        return CostReplayBufferSamples(*(self.to_torch(array, copy=False) for array in data))
