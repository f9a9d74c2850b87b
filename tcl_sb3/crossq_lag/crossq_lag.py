"""CrossQLag: the Lagrangian layer over CrossQ (Bhatt et al. 2024), from sb3-contrib's networks.

sb3-contrib's :class:`~sb3_contrib.CrossQ` writes its update as one ``train()`` loop. It
differs from SAC in three pieces, which :class:`CrossQBase` re-expresses through
:class:`~tcl_sb3.sac_lag.base.SACBase`'s overridable update:

* no target networks: a critic's bootstrap values come from the online critic, in one
  joint forward pass of ``(s, a)`` and ``(s', a')`` with its batch-renorm layers in
  training mode, so that their statistics are those of the mixture of both batches
  (:meth:`CrossQBase._critic_predictions`; the reward and the cost critics both go
  through it);
* the batch-renorm layers' modes: the actor's in training mode for ``a ~ pi(.|s)`` and in
  evaluation mode for ``a' ~ pi(.|s')`` (:meth:`CrossQBase._sample_policy_actions`), the
  critics' in evaluation mode for the actor's loss;
* delayed actor and temperature updates, every ``policy_delay`` critic updates
  (:meth:`CrossQBase._actor_update_due`).

The policy is sb3-contrib's CrossQ policy with batch-renorm cost critics
(:class:`~tcl_sb3.crossq_lag.policies.CrossQLagPolicy`), and :class:`CrossQLag` is
:class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin` over :class:`CrossQBase`.
"""

from __future__ import annotations

from typing import ClassVar

import torch as th
from sb3_contrib.crossq.policies import Actor, CrossQCritic
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, Schedule
from typing_extensions import Unpack

from tcl_sb3.common.checks import check_positive_ints
from tcl_sb3.crossq_lag.policies import CrossQLagPolicy, MlpPolicy
from tcl_sb3.sac_lag.arguments import CrossQKwargs
from tcl_sb3.sac_lag.base import QValues, SACBase
from tcl_sb3.sac_lag.buffers import CostReplayBufferSamples
from tcl_sb3.sac_lag.lagrangian import LagrangianKwargs, LagrangianMixin


class CrossQLagKwargs(LagrangianKwargs, CrossQKwargs, total=False):
    """The keyword arguments of :class:`CrossQLag`: CrossQ's, the constraint's and SAC's."""

    policy_delay: int
    learning_rate: float | Schedule


class CrossQBase(SACBase):
    """CrossQ's update as :class:`~tcl_sb3.sac_lag.base.SACBase` pieces (not used on its own).

    ``critic_target`` is the critic itself (CrossQ has no target networks) and the target
    update is a no-op. The arguments are :class:`~tcl_sb3.sac_lag.base.SACBase`'s but for
    ``tau`` and ``target_update_interval`` (no target networks), plus:

    Args:
        policy: ``"MlpPolicy"`` or a :class:`CrossQLagPolicy` subclass.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``).
        policy_delay: Critic updates per actor (and temperature) update (CrossQ's 3).
        learning_rate: Adam learning rate (a constant or a schedule; CrossQ's 1e-3).
        kwargs: :class:`~tcl_sb3.sac_lag.base.SACBase`'s other arguments.

    Raises:
        ValueError: If ``policy_delay`` is not an integer >= 1.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    policy: CrossQLagPolicy  # type: ignore[assignment]
    actor: Actor  # type: ignore[assignment]
    critic: CrossQCritic  # type: ignore[assignment]
    critic_target: CrossQCritic  # type: ignore[assignment]

    def __init__(
        self,
        policy: str | type[CrossQLagPolicy],
        env: GymEnv | str,
        *,
        policy_delay: int = 3,
        learning_rate: float | Schedule = 1e-3,
        **kwargs: Unpack[CrossQKwargs],
    ) -> None:
        check_positive_ints(policy_delay=policy_delay)
        # CrossQ's policy is no SACPolicy (SACBase reads only its actor and critics);
        # tau=1.0: no target networks to average
        super().__init__(
            policy,  # type: ignore[arg-type]
            env,
            learning_rate=learning_rate,
            tau=1.0,
            **kwargs,
        )
        self.policy_delay = int(policy_delay)

    def _create_aliases(self) -> None:
        self.actor = self.policy.actor
        self.critic = self.policy.critic
        # No target networks: the online critic bootstraps itself (without gradient)
        self.critic_target = self.critic
        self._critic_target_pairs = ([], [])

    def _actor_update_due(self, update: int) -> bool:
        return update % self.policy_delay == 0

    def _sample_policy_actions(
        self, replay_data: CostReplayBufferSamples, update_actor: bool
    ) -> tuple[th.Tensor | None, th.Tensor | None, th.Tensor, th.Tensor]:
        actions_pi = log_prob = None
        if update_actor:  # the actor's batch statistics are those of s
            self.actor.set_bn_training_mode(True)
            actions_pi, log_prob = self.actor.action_log_prob(replay_data.observations)
            log_prob = log_prob.reshape(-1, 1)
        self.actor.set_bn_training_mode(False)
        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(replay_data.next_observations)
        return actions_pi, log_prob, next_actions, next_log_prob.reshape(-1, 1)

    def _critic_predictions(
        self,
        critic: th.nn.Module,
        critic_target: th.nn.Module | None,
        replay_data: CostReplayBufferSamples,
        next_actions: th.Tensor,
    ) -> tuple[QValues, QValues]:
        """CrossQ's joint forward of ``(s, a)`` and ``(s', a')`` through the online critic.

        The batch-renorm layers run in training mode over both batches at once (their
        statistics then describe the mixture, CrossQ Sec. 3), then are left in
        evaluation mode for the actor's loss. ``critic_target`` is not used.

        Args:
            critic: A :class:`~sb3_contrib.crossq.policies.CrossQCritic` (reward or cost).
            critic_target: Ignored (no target networks).
            replay_data: The minibatch.
            next_actions: ``a' ~ pi(.|s')``, without gradient.

        Returns:
            ``(current, next)``: one ``(batch, 1)`` tensor per head each, ``next``
            detached.
        """
        batch_size = len(next_actions)
        all_obs = th.cat([replay_data.observations, replay_data.next_observations], dim=0)
        all_actions = th.cat([replay_data.actions, next_actions], dim=0)
        assert isinstance(critic, CrossQCritic), "CrossQ's critics have batch-renorm layers"
        critic.set_bn_training_mode(True)
        all_q_values = critic(all_obs, all_actions)
        critic.set_bn_training_mode(False)
        current = tuple(q[:batch_size] for q in all_q_values)
        return current, tuple(q[batch_size:].detach() for q in all_q_values)

    def actor_q_value(self, observations: th.Tensor, actions_pi: th.Tensor) -> th.Tensor:
        """SAC's ``min_i Q_r,i(s, a)`` with the critics' batch-renorm layers in evaluation mode.

        Arguments and shape as :meth:`~tcl_sb3.sac_lag.base.SACBase.actor_q_value`.
        """
        self.critic.set_bn_training_mode(False)
        return super().actor_q_value(observations, actions_pi)

    def _update_target_networks(self) -> None:
        """No target networks: nothing to average."""


class CrossQLag(LagrangianMixin, CrossQBase):
    """Lagrangian CrossQ: CrossQ's batch-renorm critics with a constraint ``J_c <= cost_limit``.

    :class:`~tcl_sb3.sac_lag.SACLag`'s constrained layer (cost critics, multiplier,
    per-step or per-episode limits, Lagrangian actor loss) over CrossQ's update; the cost
    critics are batch-renorm critics without targets, bootstrapped by the same joint
    forward pass as the reward critics. The defaults not about the constraint are
    sb3-contrib CrossQ's (``learning_rate=1e-3``, ``policy_delay=3``, the policy's wide
    critics and Adam ``betas=(0.5, 0.999)``). ``cost_limit=None`` trains CrossQ itself
    (with a cost replay buffer).

    Args:
        policy: ``"MlpPolicy"`` or a :class:`CrossQLagPolicy` subclass.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``), with the per-step
            cost in ``info["cost"]`` (not needed with ``cost_limit=None``).
        kwargs: ``policy_delay`` and ``learning_rate`` (see :class:`CrossQBase`), the
            constraint's arguments (see :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`)
            and SAC's but ``tau`` and ``target_update_interval`` (see
            :class:`~tcl_sb3.sac_lag.base.SACBase`); ``policy_kwargs`` are those of
            :class:`CrossQLagPolicy` (``net_arch``, ``batch_norm_*``, ``n_cost_critics``,
            ...).

    Raises:
        ValueError: On an invalid hyperparameter, a Dict observation space, or a replay
            buffer class that does not store costs.
    """

    default_tb_log_name: ClassVar[str] = "CrossQLag"

    def __init__(
        self,
        policy: str | type[CrossQLagPolicy],
        env: GymEnv | str,
        **kwargs: Unpack[CrossQLagKwargs],
    ) -> None:
        super().__init__(policy, env, **kwargs)


__all__ = ["CrossQBase", "CrossQLag", "CrossQLagPolicy"]
