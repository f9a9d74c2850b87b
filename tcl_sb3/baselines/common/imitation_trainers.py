"""imitation's GAIL and AIRL trainers as the GC and AC baselines need them.

This module imports ``imitation`` (an optional dependency,
``pip install --no-deps imitation==1.0.1``): the baselines import it only after
:func:`tcl_sb3.baselines.common.adversarial.require_imitation`. What it adds to
imitation's trainers:

* :class:`ProjectRewardNetAdapter`: a project :class:`~tcl_sb3.common.reward_nets.RewardNet`
  seen as an imitation ``RewardNet``, so that the learned weights are the project net's and
  the constraint saves in the project's safe format. It reads ``(s', a)`` (the ``tcl_gym``
  convention) with the action normalised to ``[-1, 1]``.
* :class:`TaskRewardPlusLearnedVecEnvWrapper`: the generator's reward is the env's reward
  (the ground-truth task reward GC and AC are given) *plus* the learned term, where
  imitation's ``RewardVecEnvWrapper`` replaces it.
* :class:`GAILConstraintTrainer`: GAIL whose generator reward is ``r + log D`` (Malik et
  al. 2021's GAIL-Constraint), and :class:`AIRLConstraintTrainer`: AIRL whose generator
  reward is ``r + f_theta``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from imitation.algorithms.adversarial.airl import AIRL
from imitation.algorithms.adversarial.gail import GAIL
from imitation.rewards import reward_nets as imitation_reward_nets
from imitation.rewards.reward_wrapper import RewardVecEnvWrapper
from torch.nn import functional as F

from tcl_sb3.common.reward_nets import RewardNet


class ProjectRewardNetAdapter(imitation_reward_nets.RewardNet):
    """A project reward net as an imitation ``RewardNet``: ``net(s', normalise(a))``.

    Args:
        net: The project net (its parameters are this module's).
        observation_space: The env's observation space.
        action_space: The env's action space (a ``Box``; actions are clipped to it, then
            normalised to ``[-1, 1]``).
    """

    _low: th.Tensor
    _high: th.Tensor

    def __init__(
        self, net: RewardNet, observation_space: spaces.Space, action_space: spaces.Box
    ) -> None:
        super().__init__(observation_space, action_space, normalize_images=False)
        self.net = net
        self.register_buffer("_low", th.as_tensor(action_space.low, dtype=th.float32))
        self.register_buffer("_high", th.as_tensor(action_space.high, dtype=th.float32))

    def forward(
        self, state: th.Tensor, action: th.Tensor, next_state: th.Tensor, done: th.Tensor
    ) -> th.Tensor:
        """The project net on the step's result ``s'`` and the normalised action."""
        del state, done  # the tcl_gym convention: r(s', a)
        low, high = self._low, self._high
        act = th.minimum(th.maximum(action.float(), low), high)
        normalised = 2.0 * (act - low) / (high - low) - 1.0
        return self.net(next_state.float(), normalised)


class LogSigmoidRewardNet(imitation_reward_nets.ForwardWrapper):
    """``log D = log sigmoid(L)`` of a discriminator's logits ``L`` (GAIL-Constraint's term)."""

    def forward(
        self, state: th.Tensor, action: th.Tensor, next_state: th.Tensor, done: th.Tensor
    ) -> th.Tensor:
        """``log sigmoid(base(...))``."""
        return F.logsigmoid(self.base(state, action, next_state, done))


class TaskRewardPlusLearnedVecEnvWrapper(RewardVecEnvWrapper):
    """imitation's reward wrapper, but *adding* the learned reward to the env's.

    GC and AC are given the ground-truth task reward ``r`` (the env's reward); the
    generator maximises ``r + learned``. The env's reward stays in
    ``info["original_env_rew"]`` as imitation puts it.
    """

    def step_wait(self) -> Any:
        """The wrapped step with reward ``env reward + reward_fn(s, a, s', done)``."""
        obs, learned, dones, infos = super().step_wait()
        task = np.asarray([info["original_env_rew"] for info in infos], dtype=np.float64)
        return obs, np.asarray(learned, dtype=np.float64) + task, dones, infos


def _add_task_reward(trainer: Any) -> None:
    """Make the generator's reward ``r + reward_train`` (imitation's wrapper replaces ``r``)."""
    if trainer.debug_use_ground_truth:  # imitation's debugging flag: the env's reward only
        return
    wrapped = TaskRewardPlusLearnedVecEnvWrapper(
        trainer.venv_buffering, reward_fn=trainer.reward_train.predict_processed
    )
    trainer.venv_wrapped = wrapped
    trainer.gen_callback = wrapped.make_log_callback()
    trainer.venv_train = wrapped
    trainer.gen_algo.set_env(wrapped)


class GAILConstraintTrainer(GAIL):
    """GAIL with the generator reward ``r(s, a) + log D(s', a)`` (GAIL-Constraint).

    Malik et al. 2021, Sec. "Experiments": ``r_bar := r + log zeta`` with ``zeta`` GAIL's
    discriminator (the probability that a sample is the expert's); constrained pairs get
    ``r_bar -> -inf``. The discriminator is trained as GAIL's.

    Args:
        **kwargs: imitation's ``GAIL`` arguments (``reward_net`` gives the logits).
    """

    def __init__(self, **kwargs: Any) -> None:
        # reward_train is read by AdversarialTrainer.__init__: build it first
        self._log_discriminator = LogSigmoidRewardNet(kwargs["reward_net"])
        super().__init__(**kwargs)
        _add_task_reward(self)

    @property
    def reward_train(self) -> imitation_reward_nets.RewardNet:
        """``log D``, added to the task reward for the generator."""
        return self._log_discriminator

    @property
    def reward_test(self) -> imitation_reward_nets.RewardNet:
        """``log D``."""
        return self._log_discriminator


class AIRLConstraintTrainer(AIRL):
    """AIRL with the generator reward ``r(s, a) + f_theta(s, a, s')`` (AIRL-Constraint).

    The discriminator is AIRL's, ``D = exp(f) / (exp(f) + pi(a|s))``; the generator is
    given the task reward besides AIRL's learned (shaped) reward ``f``.

    Args:
        **kwargs: imitation's ``AIRL`` arguments.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _add_task_reward(self)


def training_mode(net: th.nn.Module) -> Any:
    """Imitation's context manager that puts ``net`` in training mode."""
    from imitation.util import networks

    return networks.training(net)


def hierarchical_logger(folder: str, verbose: int) -> Any:
    """Imitation's logger in ``folder``, writing to stdout only when ``verbose``."""
    from imitation.util import logger

    return logger.configure(folder, ["stdout"] if verbose > 0 else [])


def basic_potential(observation_space: spaces.Space, hidden_sizes: list[int]) -> th.nn.Module:
    """Imitation's MLP potential ``h(s)`` of AIRL's shaping term."""
    return imitation_reward_nets.BasicPotentialMLP(observation_space, hidden_sizes)


def shaped_reward_net(
    base: imitation_reward_nets.RewardNet, potential: th.nn.Module, discount_factor: float
) -> imitation_reward_nets.RewardNet:
    """AIRL's ``f = g(s, a, s') + gamma h(s') - h(s)`` around ``base`` (imitation's)."""
    return imitation_reward_nets.ShapedRewardNet(base, potential, discount_factor)


def imitation_transitions(
    obs: np.ndarray, acts: np.ndarray, next_obs: np.ndarray, dones: np.ndarray
) -> Any:
    """Imitation's ``Transitions`` from arrays (empty infos)."""
    from imitation.data.types import Transitions

    return Transitions(
        obs=obs,
        acts=acts,
        infos=np.array([{}] * len(obs), dtype=object),
        next_obs=next_obs,
        dones=np.asarray(dones, dtype=bool),
    )


__all__ = [
    "AIRLConstraintTrainer",
    "GAILConstraintTrainer",
    "LogSigmoidRewardNet",
    "ProjectRewardNetAdapter",
    "TaskRewardPlusLearnedVecEnvWrapper",
]
