"""TQCLag: the Lagrangian layer over TQC (Kuznetsov et al. 2020), from sb3-contrib's networks.

sb3-contrib's :class:`~sb3_contrib.TQC` writes its update as one ``train()`` loop. Its
difference from SAC is two pieces, which :class:`TQCBase` re-expresses through
:class:`~tcl_sb3.sac_lag.base.SACBase`'s overridable update:

* :meth:`TQCBase.critic_loss`: the quantile Huber loss of every critic's quantiles
  against the target quantiles, pooled over the critics, sorted and truncated by
  ``top_quantiles_to_drop_per_net`` per critic (TQC's overestimation control);
* :meth:`TQCBase.actor_q_value`: the mean of all quantiles of all critics.

The policy is sb3-contrib's TQC policy with cost critics
(:class:`~tcl_sb3.tqc_lag.policies.TQCLagPolicy`), and :class:`TQCLag` is
:class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin` over :class:`TQCBase`, the same
layer as :class:`~tcl_sb3.sac_lag.SACLag`'s over SAC.
"""

from __future__ import annotations

from typing import Any, ClassVar, TypeVar

import torch as th
from sb3_contrib.common.utils import quantile_huber_loss
from sb3_contrib.tqc.policies import Actor, Critic
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule

from tcl_sb3.common.checks import is_integer
from tcl_sb3.common.lagrange import LagrangeMultiplier, LagrangeUpdate
from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag.base import SACBase
from tcl_sb3.sac_lag.buffers import CostReplayBuffer, CostReplayBufferSamples
from tcl_sb3.sac_lag.lagrangian import (
    CostCriticReduction,
    CostLimitType,
    LagrangianMixin,
    check_lagrangian_arguments,
)
from tcl_sb3.tqc_lag.policies import MlpPolicy, TQCLagPolicy

SelfTQCLag = TypeVar("SelfTQCLag", bound="TQCLag")


class TQCBase(SACBase):
    """TQC's update as :class:`~tcl_sb3.sac_lag.base.SACBase` pieces (not used on its own).

    The arguments are :class:`~tcl_sb3.sac_lag.base.SACBase`'s plus:

    Args:
        top_quantiles_to_drop_per_net: Target quantiles dropped per critic, the largest
            (TQC's 2), an integer in ``[0, n_quantiles)``.
        kwargs: :class:`~tcl_sb3.sac_lag.base.SACBase`'s arguments.

    Raises:
        ValueError: If ``top_quantiles_to_drop_per_net`` is not such an integer.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    policy: TQCLagPolicy  # type: ignore[assignment]
    actor: Actor  # type: ignore[assignment]
    critic: Critic  # type: ignore[assignment]
    critic_target: Critic  # type: ignore[assignment]

    def __init__(self, *args: Any, top_quantiles_to_drop_per_net: int = 2, **kwargs: Any) -> None:
        if not (is_integer(top_quantiles_to_drop_per_net) and top_quantiles_to_drop_per_net >= 0):
            raise ValueError(
                "`top_quantiles_to_drop_per_net` must be an integer >= 0, "
                f"got {top_quantiles_to_drop_per_net!r}."
            )
        super().__init__(*args, **kwargs)
        self.top_quantiles_to_drop_per_net = int(top_quantiles_to_drop_per_net)

    def _setup_model(self) -> None:
        super()._setup_model()
        n_quantiles = self.critic.n_quantiles
        if self.top_quantiles_to_drop_per_net >= n_quantiles:
            raise ValueError(
                f"`top_quantiles_to_drop_per_net` ({self.top_quantiles_to_drop_per_net}) must "
                f"be smaller than the critics' `n_quantiles` ({n_quantiles})."
            )

    def critic_loss(
        self,
        replay_data: CostReplayBufferSamples,
        rewards: th.Tensor,
        next_actions: th.Tensor,
        next_log_prob: th.Tensor,
        ent_coef: th.Tensor,
    ) -> th.Tensor:
        """TQC's distributional critic loss over truncated target quantiles.

        The target critics' quantiles at ``(s', a')`` are pooled over the critics, sorted,
        and the top ``top_quantiles_to_drop_per_net * n_critics`` dropped; each remaining
        ``z`` gives the target ``r + gamma * (1 - d) * (z - alpha log pi(a'|s'))``, and every
        current quantile regresses on all of them (quantile Huber loss, not summed over
        quantiles, as sb3-contrib).

        Args:
            replay_data: The minibatch.
            rewards: The rewards to learn, shape ``(batch, 1)``.
            next_actions: ``a' ~ pi(.|s')``, without gradient.
            next_log_prob: ``log pi(a'|s')``, shape ``(batch, 1)``.
            ent_coef: The temperature ``alpha``.

        Returns:
            The scalar loss.
        """
        n_critics = self.critic.n_critics
        n_target_quantiles = (
            self.critic.quantiles_total - self.top_quantiles_to_drop_per_net * n_critics
        )
        with th.no_grad():
            # (batch, n_critics, n_quantiles) -> (batch, n_critics * n_quantiles), sorted
            next_quantiles = self.critic_target(replay_data.next_observations, next_actions)
            next_quantiles, _ = th.sort(next_quantiles.reshape(len(next_actions), -1))
            next_quantiles = next_quantiles[:, :n_target_quantiles] - ent_coef * next_log_prob
            target = rewards + (1 - replay_data.dones) * self.gamma * next_quantiles
            # Broadcast over the critics: (batch, 1, n_target_quantiles)
            target = target.unsqueeze(dim=1)
        current_quantiles = self.critic(replay_data.observations, replay_data.actions)
        return quantile_huber_loss(current_quantiles, target, sum_over_quantiles=False)

    def actor_q_value(self, observations: th.Tensor, actions_pi: th.Tensor) -> th.Tensor:
        """TQC's value for the actor: the mean of every critic's quantiles at ``(s, a)``.

        Args:
            observations: States ``s``.
            actions_pi: ``a ~ pi(.|s)``, differentiable (reparameterised).

        Returns:
            Values, shape ``(batch, 1)``.
        """
        quantiles = self.critic(observations, actions_pi)
        return quantiles.mean(dim=2).mean(dim=1, keepdim=True)


class TQCLag(LagrangianMixin, TQCBase):
    """Lagrangian TQC: TQC's truncated quantile critics with a constraint ``J_c <= cost_limit``.

    :class:`~tcl_sb3.sac_lag.SACLag`'s constrained layer (cost critics, multiplier,
    per-step or per-episode limits, Lagrangian actor loss) over TQC's update: the actor
    minimises ``E[alpha log pi(a|s) - (mean_k Z_k(s, a) - lambda * Q_c(s, a))] / (1 + lambda)``.
    ``cost_limit=None`` trains TQC itself (with a cost replay buffer).

    Args:
        policy: ``"MlpPolicy"`` or a :class:`TQCLagPolicy` subclass.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``), with the per-step
            cost in ``info["cost"]`` (not needed with ``cost_limit=None``).
        top_quantiles_to_drop_per_net: Target quantiles dropped per critic (TQC's 2).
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
        learning_rate: Adam learning rate (a constant or a schedule).
        buffer_size: Size of the replay buffer.
        learning_starts: Transitions collected before learning starts.
        batch_size: Minibatch size of each gradient step.
        tau: Soft (Polyak) update coefficient of the target networks.
        gamma: Discount factor of the reward.
        train_freq: Update the model every ``train_freq`` steps (or ``(n, "episode")``).
        gradient_steps: Gradient steps after each rollout (-1: as many as env steps).
        action_noise: Optional action noise added for exploration.
        replay_buffer_class: A :class:`CostReplayBuffer` subclass (``None``: that class).
        replay_buffer_kwargs: Keyword arguments of the replay buffer.
        optimize_memory_usage: SB3's memory-efficient replay buffer variant.
        ent_coef: Entropy coefficient ``alpha``, or ``"auto"`` / ``"auto_<init>"``.
        target_update_interval: Gradient steps between target network updates.
        target_entropy: Target entropy of the learned ``alpha`` (``"auto"``: ``-dim(A)``).
        use_sde: Use generalised State-Dependent Exploration.
        sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: per rollout).
        use_sde_at_warmup: Use gSDE instead of uniform sampling during warm-up.
        stats_window_size: Episodes averaged by the rollout logs.
        tensorboard_log: Tensorboard log directory (``None``: no tensorboard).
        policy_kwargs: Keyword arguments of the policy (``net_arch``, ``n_quantiles``,
            ``n_critics``, ``n_cost_critics``, ...; see :class:`TQCLagPolicy`).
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
        policy: str | type[TQCLagPolicy],
        env: GymEnv | str,
        *,
        top_quantiles_to_drop_per_net: int = 2,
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
        learning_rate: float | Schedule = 3e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 100,
        batch_size: int = 256,
        tau: float = 0.005,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = 1,
        gradient_steps: int = 1,
        action_noise: ActionNoise | None = None,
        replay_buffer_class: type[CostReplayBuffer] | None = None,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        ent_coef: str | float = "auto",
        target_update_interval: int = 1,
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
            top_quantiles_to_drop_per_net=top_quantiles_to_drop_per_net,
            demonstrations=demonstrations,
            demonstration_ratio=demonstration_ratio,
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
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
            target_update_interval=target_update_interval,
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
        self: SelfTQCLag,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "TQCLag",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTQCLag:
        """Train for ``total_timesteps`` env steps (SB3's ``learn``; see ``SACLag.learn``)."""
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )


__all__ = ["TQCBase", "TQCLag", "TQCLagPolicy"]
