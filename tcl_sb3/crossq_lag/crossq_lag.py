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

from typing import Any, ClassVar, TypeVar

import torch as th
from sb3_contrib.crossq.policies import Actor, CrossQCritic
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule

from tcl_sb3.common.checks import check_positive_ints
from tcl_sb3.common.lagrange import LagrangeMultiplier, LagrangeUpdate
from tcl_sb3.crossq_lag.policies import CrossQLagPolicy, MlpPolicy
from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag.base import SACBase
from tcl_sb3.sac_lag.buffers import CostReplayBuffer, CostReplayBufferSamples
from tcl_sb3.sac_lag.lagrangian import (
    CostCriticReduction,
    CostLimitType,
    LagrangianMixin,
    check_lagrangian_arguments,
)

SelfCrossQLag = TypeVar("SelfCrossQLag", bound="CrossQLag")


class CrossQBase(SACBase):
    """CrossQ's update as :class:`~tcl_sb3.sac_lag.base.SACBase` pieces (not used on its own).

    ``critic_target`` is the critic itself (CrossQ has no target networks) and the target
    update is a no-op. The arguments are :class:`~tcl_sb3.sac_lag.base.SACBase`'s plus:

    Args:
        policy_delay: Critic updates per actor (and temperature) update (CrossQ's 3).
        kwargs: :class:`~tcl_sb3.sac_lag.base.SACBase`'s arguments.

    Raises:
        ValueError: If ``policy_delay`` is not an integer >= 1.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    policy: CrossQLagPolicy  # type: ignore[assignment]
    actor: Actor  # type: ignore[assignment]
    critic: CrossQCritic  # type: ignore[assignment]
    critic_target: CrossQCritic  # type: ignore[assignment]

    def __init__(self, *args: Any, policy_delay: int = 3, **kwargs: Any) -> None:
        check_positive_ints(policy_delay=policy_delay)
        super().__init__(*args, **kwargs)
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
    ) -> tuple[tuple[th.Tensor, ...], tuple[th.Tensor, ...]]:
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

        Args:
            observations: States ``s``.
            actions_pi: ``a ~ pi(.|s)``, differentiable (reparameterised).

        Returns:
            Values, shape ``(batch, 1)``.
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
        policy_delay: Critic updates per actor and temperature update (CrossQ's 3).
        cost_limit: The threshold ``xi`` >= 0, in ``cost_limit_type``'s unit (0.0: no
            cost tolerated); ``None``: unconstrained.
        cost_limit_type: ``"per_step"`` (``E_pi[c(s, a)] <= cost_limit``) or
            ``"per_episode"`` (``E_pi[C(tau)] <= cost_limit``).
        lagrange_update: ``"gradient"`` or ``"pid"`` (Stooke et al. 2020).
        lagrange_lr: Step size of the ``"gradient"`` multiplier update.
        initial_lagrange_multiplier: ``lambda`` before the first update, >= 0.
        lambda_max: Optional cap on ``lambda``.
        pid_kp: Proportional gain of the ``"pid"`` update.
        pid_ki: Integral gain of the ``"pid"`` update.
        pid_kd: Derivative gain of the ``"pid"`` update.
        cost_gamma: Discount of the cost critics (``None``: ``gamma``).
        cost_critic_reduction: ``"max"`` or ``"mean"`` over the cost critics' heads.
        cost_window_steps: Transitions averaged by the ``"per_step"`` measured cost.
        cost_window_episodes: Episodes averaged by the ``"per_episode"`` measured cost.
        demonstrations: Optional prior transitions mixed into every minibatch.
        demonstration_ratio: Share of each minibatch drawn from them, in ``[0, 1)``.
        learning_rate: Adam learning rate (a constant or a schedule; CrossQ's 1e-3).
        buffer_size: Size of the replay buffer.
        learning_starts: Transitions collected before learning starts.
        batch_size: Minibatch size of each gradient step.
        gamma: Discount factor of the reward.
        train_freq: Update the model every ``train_freq`` steps (or ``(n, "episode")``).
        gradient_steps: Gradient steps after each rollout (-1: as many as env steps).
        action_noise: Optional action noise added for exploration.
        replay_buffer_class: A :class:`CostReplayBuffer` subclass (``None``: that class).
        replay_buffer_kwargs: Keyword arguments of the replay buffer.
        optimize_memory_usage: SB3's memory-efficient replay buffer variant.
        ent_coef: Entropy coefficient ``alpha``, or ``"auto"`` / ``"auto_<init>"``.
        target_entropy: Target entropy of the learned ``alpha`` (``"auto"``: ``-dim(A)``).
        use_sde: Use generalised State-Dependent Exploration.
        sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: per rollout).
        use_sde_at_warmup: Use gSDE instead of uniform sampling during warm-up.
        stats_window_size: Episodes averaged by the rollout logs.
        tensorboard_log: Tensorboard log directory (``None``: no tensorboard).
        policy_kwargs: Keyword arguments of the policy (``net_arch``, ``batch_norm_*``,
            ``n_cost_critics``, ...; see :class:`CrossQLagPolicy`).
        verbose: 0 silent, 1 info, 2 debug.
        seed: Seed of the random generators.
        device: PyTorch device (``"auto"``: GPU if available).
        _init_setup_model: Whether to build the networks at construction.

    Raises:
        ValueError: On an invalid hyperparameter, a Dict observation space, or a replay
            buffer class that does not store costs.
    """

    def __init__(
        self,
        policy: str | type[CrossQLagPolicy],
        env: GymEnv | str,
        *,
        policy_delay: int = 3,
        cost_limit: float | None = 0.0,
        cost_limit_type: CostLimitType = "per_step",
        lagrange_update: LagrangeUpdate = "gradient",
        lagrange_lr: float = 0.01,
        initial_lagrange_multiplier: float = 0.0,
        lambda_max: float | None = None,
        pid_kp: float = 1.0,
        pid_ki: float = 0.01,
        pid_kd: float = 0.0,
        cost_gamma: float | None = None,
        cost_critic_reduction: CostCriticReduction = "max",
        cost_window_steps: int = 1000,
        cost_window_episodes: int = 10,
        demonstrations: Demonstrations | None = None,
        demonstration_ratio: float = 0.5,
        learning_rate: float | Schedule = 1e-3,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 256,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        replay_buffer_class: type[CostReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        ent_coef: str | float = "auto",
        target_entropy: str | float = "auto",
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        use_sde_at_warmup: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        cost_limit, checked_cost_gamma = check_lagrangian_arguments(
            cost_limit=cost_limit,
            cost_limit_type=cost_limit_type,
            cost_critic_reduction=cost_critic_reduction,
            cost_gamma=cost_gamma,
            gamma=gamma,
            cost_window_steps=cost_window_steps,
            cost_window_episodes=cost_window_episodes,
        )
        lagrange = LagrangeMultiplier(
            initial_value=initial_lagrange_multiplier,
            update=lagrange_update,
            lr=lagrange_lr,
            kp=pid_kp,
            ki=pid_ki,
            kd=pid_kd,
            max_value=lambda_max,
        )
        super().__init__(
            policy,
            env,
            policy_delay=policy_delay,
            demonstrations=demonstrations,
            demonstration_ratio=demonstration_ratio,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=1.0,  # no target networks
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            action_noise=action_noise,
            replay_buffer_class=replay_buffer_class,
            replay_buffer_kwargs={
                "require_cost": cost_limit is not None,
                **(replay_buffer_kwargs or {}),
            },
            optimize_memory_usage=optimize_memory_usage,
            ent_coef=ent_coef,
            target_entropy=target_entropy,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            use_sde_at_warmup=use_sde_at_warmup,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self._init_lagrangian(
            cost_limit=cost_limit,
            cost_limit_type=cost_limit_type,
            lagrange=lagrange,
            cost_gamma=checked_cost_gamma,
            cost_critic_reduction=cost_critic_reduction,
            cost_window_steps=cost_window_steps,
            cost_window_episodes=cost_window_episodes,
        )
        if _init_setup_model:
            self._setup_model()

    def learn(
        self: SelfCrossQLag,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "CrossQLag",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfCrossQLag:
        """Train for ``total_timesteps`` env steps (SB3's ``learn``; see ``SACLag.learn``)."""
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )


__all__ = ["CrossQBase", "CrossQLag", "CrossQLagPolicy"]
