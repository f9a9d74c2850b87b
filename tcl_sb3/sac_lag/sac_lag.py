"""SACLag: Lagrangian soft actor-critic, the constrained RL (CRL) step of the TCL paper.

The paper (Preliminaries, Eq. crl; Sec. "Generalization of Learned Constraints") solves a
constrained MDP through its Lagrangian dual

    min_{lambda >= 0} max_pi  E_pi[ r(s, a) - lambda * (c(s, a) - xi) ]          (Eq. crl)

with the per-step constraint ``E_pi[c(s, a)] <= xi`` used for transfer (the per-episode
form ``E_pi[C(tau)] <= xi_tau`` is the safe-RL convention; both are supported). The inner
``max`` is SAC on the Lagrangian reward ``r - lambda * c``, written with separate reward
and cost critics; the outer ``min`` is a projected (or PID) step on ``lambda`` from the
measured constraint value (:mod:`tcl_sb3.common.lagrange`).

:class:`SACLag` is the Lagrangian layer (:class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`)
over SAC's pieces (:class:`~tcl_sb3.sac_lag.base.SACBase`); this module holds its
constructor and documentation.
"""

from __future__ import annotations

from typing import Any, TypeVar

import torch as th
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule

from tcl_sb3.common.lagrange import LagrangeMultiplier, LagrangeUpdate
from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag.base import SACBase, twin_critic_loss
from tcl_sb3.sac_lag.buffers import CostReplayBuffer
from tcl_sb3.sac_lag.lagrangian import (
    CostCriticReduction,
    CostLimitType,
    LagrangianMixin,
    check_lagrangian_arguments,
)
from tcl_sb3.sac_lag.policies import SACLagPolicy

SelfSACLag = TypeVar("SelfSACLag", bound="SACLag")


class SACLag(LagrangianMixin, SACBase):
    """Lagrangian Soft Actor-Critic: SAC with a constraint ``J_c <= cost_limit``.

    Reads the per-step cost ``c(s, a)`` from ``info["cost"]`` (a
    :class:`~tcl_sb3.sac_lag.buffers.CostReplayBuffer` stores it beside the reward), learns
    twin cost critics ``Q_c`` with targets beside SAC's reward critics, and optimises the
    actor on the Lagrangian of Eq. (crl) with a multiplier ``lambda >= 0`` updated from the
    measured constraint value. ``cost_limit=None`` disables the cost part: the same code
    path is then SB3's SAC (bit for bit under the same seed), for subclasses and baselines.

    Subclasses reuse the loss pieces rather than ``train()``: override
    :meth:`_rewards` / :meth:`_costs` to train on a learned reward or cost, and
    :meth:`critic_loss`, :meth:`cost_critic_loss`, :meth:`actor_q_value`,
    :meth:`actor_loss`, :meth:`entropy_coef_loss`, :meth:`measured_cost` or
    :meth:`update_lagrange_multiplier` to change one piece.

    Args:
        policy: The policy model: ``"MlpPolicy"``, ``"CnnPolicy"`` (image observations) or a
            :class:`SACLagPolicy` subclass. Dict observations (SB3's ``"MultiInputPolicy"``)
            are not supported: flatten them.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``). Its ``step`` must put
            the per-step cost in ``info["cost"]`` (not needed with ``cost_limit=None``).
        cost_limit: The threshold ``xi`` of the constraint, >= 0. Its unit follows
            ``cost_limit_type``. The default 0.0 tolerates no cost at all (the paper's
            "always in a valid state" for 0/1 costs). ``None``: unconstrained (plain SAC).
        cost_limit_type: ``"per_step"``: ``E_pi[c(s, a)] <= cost_limit``, the paper's
            per-step constraint used for transfer, measured as the mean cost of the last
            ``cost_window_steps`` transitions. ``"per_episode"``: ``E_pi[C(tau)] <=
            cost_limit`` with ``C`` the undiscounted episode cost (the safe-RL
            convention), measured as the mean cost of the last ``cost_window_episodes``
            finished episodes.
        lagrange_update: ``"gradient"`` (projected gradient step with ``lagrange_lr``) or
            ``"pid"`` (PID Lagrangian of Stooke et al. 2020 with ``pid_kp/ki/kd``).
        lagrange_lr: Step size of the ``"gradient"`` multiplier update, independent of the
            networks' ``learning_rate``. One step is made per :meth:`train` call that has
            new measurements (every call for ``"per_step"``; after each finished episode
            for ``"per_episode"``); the error ``J_c - cost_limit`` it multiplies is in the
            constraint's unit, so scale it with the limit.
        initial_lagrange_multiplier: ``lambda`` before the first update, >= 0.
        lambda_max: Optional cap on ``lambda`` (``None``: no cap).
        pid_kp: Proportional gain of the ``"pid"`` update.
        pid_ki: Integral gain of the ``"pid"`` update (the ``lagrange_lr`` of its integral).
        pid_kd: Derivative gain of the ``"pid"`` update (on increases of the measured cost).
        cost_gamma: Discount of the cost critics; ``None`` uses ``gamma``, so that the actor
            maximises the discounted Lagrangian ``r - lambda * c`` of one discount.
        cost_critic_reduction: How the twin cost critics are combined, in their Bellman
            target and in the actor loss: ``"max"`` (pessimistic for a cost, the mirror of
            SAC's min over reward critics) or ``"mean"``.
        cost_window_steps: Transitions (over all envs) averaged by the ``"per_step"``
            measured cost.
        cost_window_episodes: Finished episodes averaged by the ``"per_episode"`` measured
            cost.
        demonstrations: Optional prior transitions (a directory in imitation's format,
            imitation ``Trajectory`` objects or ``Transitions``) mixed into every minibatch
            (RLPD's symmetric sampling, Ball et al. 2023). Their rewards and costs are
            *recomputed* by :meth:`label_demonstrations` with the env's batched
            ``transition_reward_and_cost`` (every ``tcl_gym`` env and
            :class:`~tcl_sb3.transfer.RewardDecompositionWrapper` have it), so they follow
            the task and constraint being trained, not those they were recorded with. They
            show the critics reward-rich states that exploration under a 0/1 cost rarely
            reaches (measured on WallFollow: see ``docs/algorithms/sac_lag.md``).
            ``None``: the agent's own rollouts only.
        demonstration_ratio: Share of each minibatch drawn from ``demonstrations``, in
            ``[0, 1)`` (ignored without them).
        learning_rate: Adam learning rate of the actor, critics, cost critics and
            temperature (a constant or a schedule of the remaining progress).
        buffer_size: Size of the replay buffer.
        learning_starts: Number of transitions collected before learning starts.
        batch_size: Minibatch size of each gradient step.
        tau: Soft (Polyak) update coefficient of the target networks.
        gamma: Discount factor of the reward.
        train_freq: Update the model every ``train_freq`` steps, or a tuple like
            ``(5, "step")`` / ``(2, "episode")``.
        gradient_steps: Gradient steps after each rollout (-1: as many as env steps).
        action_noise: Optional action noise added for exploration.
        replay_buffer_class: Replay buffer class, a :class:`CostReplayBuffer` subclass
            (``None``: :class:`CostReplayBuffer`).
        replay_buffer_kwargs: Keyword arguments of the replay buffer.
        optimize_memory_usage: SB3's memory-efficient replay buffer variant.
        ent_coef: Entropy coefficient ``alpha``, or ``"auto"`` / ``"auto_<init>"`` to learn it.
        target_update_interval: Gradient steps between target network updates.
        target_entropy: Target entropy of the learned ``alpha`` (``"auto"``: ``-dim(A)``).
        use_sde: Use generalised State-Dependent Exploration.
        sde_sample_freq: Sample a new gSDE noise matrix every n steps (-1: per rollout).
        use_sde_at_warmup: Use gSDE instead of uniform sampling during warm-up.
        stats_window_size: Episodes averaged by the rollout logs (``ep_rew_mean``,
            ``ep_cost_mean``, success rate).
        tensorboard_log: Tensorboard log directory (``None``: no tensorboard).
        policy_kwargs: Keyword arguments of the policy (e.g. ``net_arch``,
            ``n_cost_critics``; its ``optimizer_kwargs`` default to fused Adam, see
            :class:`SACLagPolicy`).
        verbose: 0 silent, 1 info, 2 debug.
        seed: Seed of the random generators.
        device: PyTorch device (``"auto"``: GPU if available).
        _init_setup_model: Whether to build the networks at construction.

    Raises:
        ValueError: On an invalid hyperparameter (a negative or NaN ``cost_limit``, an
            unknown mode, ...), a Dict observation space, or a replay buffer class that
            does not store costs.
    """

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        *,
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
        # The multiplier checks its own arguments before any network is built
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
            # Unconstrained runs accept envs without info["cost"] (their costs are NaN)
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
        self: SelfSACLag,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "SACLag",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfSACLag:
        """Train for ``total_timesteps`` env steps (SB3's ``learn``).

        Args:
            total_timesteps: Number of env steps (over all envs).
            callback: Callback(s) called at every step.
            log_interval: Episodes between two log dumps.
            tb_log_name: Name of the tensorboard run.
            reset_num_timesteps: Whether to reset the timestep counter (and the rollout
                statistics).
            progress_bar: Display a progress bar (tqdm and rich).

        Returns:
            The trained model.
        """
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )


__all__ = ["SACLag", "SACLagPolicy", "twin_critic_loss"]
