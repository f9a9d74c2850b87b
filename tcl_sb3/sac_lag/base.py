"""SACBase: soft actor-critic with its loss pieces exposed, the base of SACLag and TCL.

What the constrained learner (:class:`~tcl_sb3.sac_lag.SACLag`) and the constraint learner
(:class:`~tcl_sb3.tcl.TCL`) share, and nothing of the Lagrangian:

* a :class:`~tcl_sb3.sac_lag.buffers.CostReplayBuffer` (the per-step ``info["cost"]``
  stored beside the reward, checked at the buffer's door) and the episode-cost statistics
  ``rollout/ep_cost_mean``;
* prior transitions mixed into every minibatch (RLPD's symmetric sampling, Ball et al.
  2023), relabelled by :meth:`SACBase.label_demonstrations`;
* SAC's update (Haarnoja et al. 2018) written as one loop over small overridable pieces:
  :meth:`SACBase._rewards` (the reward the critics learn), :meth:`SACBase.critic_loss`,
  :meth:`SACBase.actor_loss`, :meth:`SACBase.entropy_coef_loss`, and the hooks a layer over
  it fills (:meth:`SACBase._before_gradient_steps`, :meth:`SACBase._auxiliary_critic_losses`,
  :meth:`SACBase._critic_optimizers`, :meth:`SACBase._record_costs`);
* atomic ``save`` / ``save_replay_buffer`` and the checks of ``load_replay_buffer``
  (:class:`~tcl_sb3.sac_lag.persistence.AtomicSaveMixin`).

With nothing overridden and SB3's own modules in the policy (``actor_class=Actor``,
``critic_class=ContinuousCritic``, ``optimizer_class=torch.optim.Adam``), one gradient step
is SB3's SAC step, bit for bit under the same seed (``tests/test_sac_lag_run.py``); the
default modules (:class:`~tcl_sb3.sac_lag.actor.SquashedGaussianActor`,
:class:`~tcl_sb3.sac_lag.critics.EnsembleCritic`,
:class:`~tcl_sb3.sac_lag.optim.FusedAdam`) compute the same functions with fewer ops
(``tests/test_fast_modules.py``).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any, ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import polyak_update, safe_mean
from stable_baselines3.sac import SAC

from tcl_sb3.common.checks import check_fraction
from tcl_sb3.common.costs import costs_from_infos
from tcl_sb3.demonstrations import Demonstrations, TransitionsLike
from tcl_sb3.sac_lag.actor import samples_jointly
from tcl_sb3.sac_lag.buffers import CostReplayBuffer, CostReplayBufferSamples
from tcl_sb3.sac_lag.critics import (
    CriticPair,
    EnsembleCritic,
    QValues,
    fused_q_values,
    min_over_heads,
    parameter_pairs,
    polyak_update_pairs,
    stacked_q_values,
    twin_critic_loss,
    twin_td_loss,
)
from tcl_sb3.sac_lag.optim import FusedAdam, apply_gradients
from tcl_sb3.sac_lag.persistence import AtomicSaveMixin
from tcl_sb3.sac_lag.policies import CnnPolicy, MlpPolicy, SACLagPolicy
from tcl_sb3.sac_lag.prior_data import (
    check_prior_transitions,
    concatenate_batches,
    env_labels,
    sample_prior_batch,
)


class SACBase(AtomicSaveMixin, SAC):
    """SAC with a cost replay buffer, prior-data mixing and its update as overridable pieces.

    Not used on its own: :class:`~tcl_sb3.sac_lag.SACLag` adds the Lagrangian layer
    (:class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`), :class:`~tcl_sb3.tcl.TCL` the
    reward learning. The arguments are SB3's SAC's (same meaning and defaults) plus
    ``demonstrations`` and ``demonstration_ratio``; the learners on this class take them
    as ``**kwargs`` (typed by :mod:`tcl_sb3.sac_lag.arguments`) and are documented here.

    Args:
        policy: The policy model: ``"MlpPolicy"``, ``"CnnPolicy"`` (image observations) or a
            :class:`SACLagPolicy` subclass. Dict observations (SB3's ``"MultiInputPolicy"``)
            are not supported: flatten them.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``), non-Dict
            observations.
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
        replay_buffer_kwargs: Keyword arguments of the replay buffer; ``require_cost``
            defaults to ``False`` (a step without ``info["cost"]`` stores NaN).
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
        _init_setup_model: Whether to build the networks at construction (here never: the
            subclass builds them after its own attributes).

    Raises:
        ValueError: On a ``demonstration_ratio`` outside ``[0, 1)``, a Dict observation
            space, an unknown policy alias or a replay buffer class without costs.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "CnnPolicy": CnnPolicy,
    }
    policy: SACLagPolicy
    replay_buffer: CostReplayBuffer

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        *,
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
        demonstration_ratio = check_fraction("demonstration_ratio", demonstration_ratio)
        if replay_buffer_class is None:
            replay_buffer_class = CostReplayBuffer
        elif not issubclass(replay_buffer_class, CostReplayBuffer):
            raise ValueError(
                f"`replay_buffer_class` must store costs (a subclass of CostReplayBuffer), "
                f"got {replay_buffer_class.__name__}."
            )
        super().__init__(
            policy,
            env,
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
            replay_buffer_kwargs={"require_cost": False, **(replay_buffer_kwargs or {})},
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
        if self.env is not None and isinstance(self.observation_space, spaces.Dict):
            raise ValueError(
                f"{type(self).__name__} supports Box (and other non-Dict) observation spaces "
                "only; flatten the Dict observation, e.g. with "
                "gymnasium.wrappers.FlattenObservation."
            )
        # Rollout cost statistics (filled by _update_info_buffer)
        self.ep_cost_buffer: deque[float] | None = None
        self._running_episode_costs = np.zeros(0, dtype=np.float64)  # sized by _setup_learn
        # Mean of the losses of the last train() call, read at log time (no per-step sync)
        self._last_train_stats: dict[str, th.Tensor] | None = None
        # Fused evaluations (not saved): "predictions", a partner critic's values until its
        # own call in the same gradient step; a layer's cached checks
        self._fusion: dict[str, Any] = {}
        # Prior transitions as arrays (saved with the model): observations before and after
        # each step, actions normalised to [-1, 1] as SB3 stores the agent's, dones, and
        # the rewards and costs of label_demonstrations
        self.demonstrations = demonstrations
        self.demonstration_ratio = demonstration_ratio
        self._demo_obs: np.ndarray | None = None
        self._demo_next_obs: np.ndarray | None = None
        self._demo_actions: np.ndarray | None = None
        self._demo_dones: np.ndarray | None = None
        self._demo_rewards: np.ndarray | None = None
        self._demo_costs: np.ndarray | None = None
        self._demo_tensors: tuple[th.Tensor, ...] | None = None
        # The first call to self._setup_model() is the subclass's, after its own attributes

    # ------------------------------------------------------------------ setup
    def _get_policy_from_name(self, policy_name: str) -> type[BasePolicy]:
        """The policy class of an alias, or a ``ValueError`` that lists the aliases."""
        if policy_name in self.policy_aliases:
            return self.policy_aliases[policy_name]
        hint = (
            " Dict observations are not supported: flatten them with "
            "gymnasium.wrappers.FlattenObservation and pass 'MlpPolicy'."
            if policy_name == "MultiInputPolicy"
            else ""
        )
        raise ValueError(
            f"{type(self).__name__} has no policy {policy_name!r}; pass one of "
            f"{sorted(self.policy_aliases)} or a SACLagPolicy subclass.{hint}"
        )

    @property
    def constrained(self) -> bool:
        """Whether the env's cost is constrained (a Lagrangian layer says so; here never)."""
        return False

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.ent_coef_optimizer is not None and self.policy.optimizer_class is FusedAdam:
            # SAC's temperature optimiser (Adam), with the networks' lean fused step
            self.ent_coef_optimizer = FusedAdam([self.log_ent_coef], lr=self.lr_schedule(1))
        self._setup_demonstrations()

    def _create_aliases(self) -> None:
        super()._create_aliases()
        # Parameter lists of the per-step updates, gathered once (as SAC's batch_norm_stats);
        # loading parameters copies into these same tensors
        self._critic_target_pairs = parameter_pairs(self.critic, self.critic_target)
        self._fusion.clear()

    def _setup_demonstrations(self) -> None:
        """Store :attr:`demonstrations` as labelled arrays and tensors (after a load too)."""
        if self.demonstrations is not None:
            self._set_demonstrations(self.demonstrations)
        if self._demo_obs is None:
            self._demo_tensors = None
            return
        arrays = (
            self._demo_obs,
            self._demo_actions,
            self._demo_next_obs,
            self._demo_dones,
            self._demo_rewards,
            self._demo_costs,
        )
        self._demo_tensors = tuple(
            th.as_tensor(np.array(array, dtype=np.float32), device=self.device).reshape(
                len(self._demo_obs), -1
            )
            for array in arrays
        )

    def _set_demonstrations(self, demonstrations: Demonstrations) -> None:
        """Check prior transitions against the spaces, then keep them as labelled arrays.

        Args:
            demonstrations: Anything :func:`tcl_sb3.demonstrations.as_transitions` reads.

        Raises:
            ValueError: If their shapes do not match the env's spaces, or
                :meth:`label_demonstrations` cannot label them.
        """
        prior = check_prior_transitions(demonstrations, self.observation_space, self.action_space)
        rewards, costs = self.label_demonstrations(prior.next_obs, prior.acts, prior.transitions)
        self._demo_obs = prior.obs
        self._demo_next_obs = prior.next_obs
        self._demo_actions = self.policy.scale_action(prior.acts).astype(np.float32)
        self._demo_dones = prior.dones
        self._demo_rewards = np.asarray(rewards, dtype=np.float32).reshape(-1)
        self._demo_costs = np.asarray(costs, dtype=np.float32).reshape(-1)
        # Kept as arrays only (the model file then needs no demonstration objects)
        self.demonstrations = None

    def label_demonstrations(
        self, next_obs: np.ndarray, actions: np.ndarray, transitions: TransitionsLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """The reward and cost of each prior transition, as the current task defines them.

        Reads the env's batched ``transition_reward_and_cost(next_obs, actions)``
        (:func:`~tcl_sb3.sac_lag.prior_data.env_labels`: the first env of the ``VecEnv``,
        the outermost wrapper that has it, so a
        :class:`~tcl_sb3.transfer.RewardDecompositionWrapper` labels with the new task
        reward and the learned cost). Override it for other envs.

        Args:
            next_obs: Observations after each step, ``(n, *obs_shape)``.
            actions: The env actions (clipped to the box), ``(n, action_dim)``.
            transitions: The transitions (for overrides that read their ``infos``).

        Returns:
            Rewards and costs, each of shape ``(n,)``.

        Raises:
            ValueError: If the env has no ``transition_reward_and_cost``, or a label is
                not finite in ``float32`` (the dtype the labels are stored in).
        """
        return env_labels(self.env, next_obs, actions, type(self).__name__)

    # ------------------------------------------------------------------ rollouts
    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        env_reset = reset_num_timesteps or self._last_obs is None
        if self.ep_cost_buffer is None or reset_num_timesteps:
            self.ep_cost_buffer = deque(maxlen=self._stats_window_size)
            self._reset_cost_measurements()
        assert self.env is not None, "You must set the environment before calling learn()"
        if env_reset or self._running_episode_costs.shape != (self.env.num_envs,):
            self._running_episode_costs = np.zeros(self.env.num_envs, dtype=np.float64)
        return super()._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )

    def _reset_cost_measurements(self) -> None:
        """Hook: forget the cost measurements of earlier rollouts (a new ``learn``)."""

    def _record_costs(self, step_costs: list[float], episode_costs: list[float]) -> None:
        """Hook: the finite costs of one vectorised step and of the episodes it finished.

        Args:
            step_costs: ``c(s, a)`` of each env's transition (NaN ones left out).
            episode_costs: The undiscounted cost ``C(tau)`` of each episode that ended.
        """

    def _update_info_buffer(
        self, infos: list[dict[str, Any]], dones: np.ndarray | None = None
    ) -> None:
        """SB3's episode statistics plus the cost statistics of the step.

        Args:
            infos: The step's infos, one dict per env.
            dones: The step's episode-end flags.

        Raises:
            ValueError: If the cost is constrained and an info has no ``"cost"``.
        """
        super()._update_info_buffer(infos, dones)
        assert self.ep_cost_buffer is not None, "_setup_learn() was not called"
        costs = costs_from_infos(infos, required=self.constrained).astype(np.float64)
        # NaN: an env without a cost
        step_costs = costs[np.isfinite(costs)].tolist()
        self._running_episode_costs += costs
        episode_costs: list[float] = []
        if dones is not None:
            for idx in np.flatnonzero(dones):
                episode_cost = float(self._running_episode_costs[idx])
                self._running_episode_costs[idx] = 0.0
                if math.isfinite(episode_cost):
                    self.ep_cost_buffer.append(episode_cost)
                    episode_costs.append(episode_cost)
        self._record_costs(step_costs, episode_costs)

    def dump_logs(self) -> None:
        """Record the cost statistics and the last losses, then write SB3's logs."""
        if self.ep_cost_buffer:
            self.logger.record("rollout/ep_cost_mean", safe_mean(list(self.ep_cost_buffer)))
        if self._last_train_stats:
            names = list(self._last_train_stats)
            values = th.stack(list(self._last_train_stats.values())).tolist()
            for name, value in zip(names, values, strict=True):
                self.logger.record(f"train/{name}", value)
        super().dump_logs()

    # ------------------------------------------------------------------ training
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """Run ``gradient_steps`` updates of the critics, actor and temperature (SAC's).

        Args:
            gradient_steps: Number of gradient steps.
            batch_size: Minibatch size.
        """
        self.policy.set_training_mode(True)
        self._update_learning_rate(self._optimizers())
        self._before_gradient_steps()

        stats: dict[str, list[th.Tensor]] = {}
        for gradient_step in range(gradient_steps):
            replay_data = self._sample_batch(batch_size)
            if self.use_sde:
                self.actor.reset_noise()
            update_actor = self._actor_update_due(self._n_updates + gradient_step + 1)

            # pi's actions at s (actor, temperature; on actor updates) and at s' (targets)
            actions_pi, log_prob, next_actions, next_log_prob = self._sample_policy_actions(
                replay_data, update_actor
            )
            ent_coef, ent_coef_loss = self.entropy_coef_loss(log_prob)

            # Reward critics (soft Bellman) and any critic a layer adds: one backward
            # through the summed losses, one optimiser step each
            rewards = self._rewards(replay_data)
            critic_loss = self.critic_loss(
                replay_data, rewards, next_actions, next_log_prob, ent_coef
            )
            auxiliary = self._auxiliary_critic_losses(replay_data, next_actions)
            self._optimize_critics([critic_loss, *auxiliary.values()])
            self._fusion.pop("predictions", None)  # a partner's values its loss did not read
            losses = {"critic_loss": critic_loss, "ent_coef": ent_coef, **auxiliary}

            # Actor, with the critics just updated (every step, or delayed: CrossQ)
            if actions_pi is not None and log_prob is not None:
                actor_loss = self.actor_loss(
                    replay_data.observations, actions_pi, log_prob, ent_coef
                )
                self._optimize_actor(actor_loss, ent_coef_loss)
                losses["actor_loss"] = actor_loss
                if ent_coef_loss is not None:
                    losses["ent_coef_loss"] = ent_coef_loss

            if gradient_step % self.target_update_interval == 0:
                self._update_target_networks()

            for name, loss in losses.items():
                stats.setdefault(name, []).append(loss.detach().reshape(()))

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        # Logged by dump_logs (no host-device sync per gradient step); a loss this call did
        # not compute (a delayed actor update) keeps its last value
        self._last_train_stats = {
            **(self._last_train_stats or {}),
            **{name: th.stack(values).mean() for name, values in stats.items()},
        }

    def _actor_update_due(self, update: int) -> bool:
        """Hook: whether gradient step number ``update`` (from 1) updates the actor (always).

        Args:
            update: The number of the gradient step over the whole training, from 1.

        Returns:
            ``True`` to update the actor and temperature after the critics.
        """
        return True

    def _sample_policy_actions(
        self, replay_data: CostReplayBufferSamples, update_actor: bool
    ) -> tuple[th.Tensor | None, th.Tensor | None, th.Tensor, th.Tensor]:
        """The policy's actions: at ``s`` (reparameterised) and at ``s'`` (without gradient).

        Args:
            replay_data: The minibatch.
            update_actor: Whether the actor is updated at this step (SAC: always).

        Returns:
            ``(actions_pi, log_prob, next_actions, next_log_prob)``, the log-probabilities
            of shape ``(batch, 1)``; the first two are ``None`` without an actor update.
        """
        observations = replay_data.observations
        if update_actor and isinstance(observations, th.Tensor) and samples_jointly(self.actor):
            # One forward over s and s' (SquashedGaussianActor.joint_action_log_prob)
            return self.actor.joint_action_log_prob(observations, replay_data.next_observations)
        actions_pi = log_prob = None
        if update_actor:
            actions_pi, log_prob = self.actor.action_log_prob(observations)
            log_prob = log_prob.reshape(-1, 1)
        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(replay_data.next_observations)
        return actions_pi, log_prob, next_actions, next_log_prob.reshape(-1, 1)

    def _before_gradient_steps(self) -> None:
        """Hook: runs once per :meth:`train` call, before its gradient steps."""

    def _optimizers(self) -> list[th.optim.Optimizer]:
        """The optimisers whose learning rate follows ``learning_rate``."""
        optimizers = [self.actor.optimizer, *self._critic_optimizers()]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        return optimizers

    def _critic_optimizers(self) -> list[th.optim.Optimizer]:
        """The optimisers of the critics of :meth:`_optimize_critics`, one per loss."""
        return [self.critic.optimizer]

    def _auxiliary_critic_losses(
        self, replay_data: CostReplayBufferSamples, next_actions: th.Tensor
    ) -> dict[str, th.Tensor]:
        """Hook: the losses of critics beside the reward critics, by log name (none here).

        Each loss gets its own optimiser, in the order of :meth:`_critic_optimizers`.

        Args:
            replay_data: The minibatch.
            next_actions: ``a' ~ pi(.|s')``, without gradient (the reward target's).

        Returns:
            Log name (``train/<name>``) -> scalar loss.
        """
        return {}

    def _sample_batch(self, batch_size: int) -> CostReplayBufferSamples:
        """Sample a minibatch: the replay buffer, and a share of the demonstrations.

        With demonstrations, ``round(demonstration_ratio * batch_size)`` transitions come
        from them (RLPD's symmetric sampling) and the rest from the replay buffer.

        Args:
            batch_size: Number of transitions.

        Returns:
            The batch (observations normalised by ``VecNormalize`` if used).
        """
        n_demo = 0 if self._demo_tensors is None else round(self.demonstration_ratio * batch_size)
        agent = self.replay_buffer.sample(batch_size - n_demo, env=self._vec_normalize_env)
        if n_demo == 0:
            return agent
        return concatenate_batches(agent, self._demonstration_batch(n_demo))

    def _demonstration_batch(self, batch_size: int) -> CostReplayBufferSamples:
        """A uniform minibatch of the demonstrations, as replay samples.

        Args:
            batch_size: Number of transitions.

        Returns:
            The batch (rewards and costs from :meth:`label_demonstrations`).
        """
        assert self._demo_tensors is not None, "no demonstrations"
        return sample_prior_batch(self._demo_tensors, batch_size)

    def _rewards(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
        """The reward the critics learn (hook): the env's reward by default.

        TCL overrides it to return a learned reward ``r_theta(s, a)``.

        Args:
            replay_data: The minibatch.

        Returns:
            Rewards, shape ``(batch, 1)``.
        """
        return replay_data.rewards

    def entropy_coef_loss(self, log_prob: th.Tensor | None) -> tuple[th.Tensor, th.Tensor | None]:
        """The temperature ``alpha`` and, when it is learned, its loss (SAC's).

        Args:
            log_prob: ``log pi(a|s)`` of the actor's actions, shape ``(batch, 1)``, or
                ``None`` at a step without an actor update (no loss then).

        Returns:
            ``(alpha, loss)``: ``alpha`` detached (shape ``(1,)`` or ``()``), and the loss
            ``-log_alpha * (log_prob + target_entropy)`` or ``None`` if ``alpha`` is fixed.
        """
        if self.ent_coef_optimizer is None or self.log_ent_coef is None:
            return self.ent_coef_tensor, None
        # Detach alpha so that only the temperature loss changes it (softlearning #60)
        ent_coef = th.exp(self.log_ent_coef.detach())
        if log_prob is None:
            return ent_coef, None
        assert isinstance(self.target_entropy, float)
        loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
        return ent_coef, loss

    def critic_loss(
        self,
        replay_data: CostReplayBufferSamples,
        rewards: th.Tensor,
        next_actions: th.Tensor,
        next_log_prob: th.Tensor,
        ent_coef: th.Tensor,
    ) -> th.Tensor:
        """Soft Bellman loss of the reward critics (SAC's, clipped double Q).

        ``Q_r(s, a) <- r + gamma * (1 - d) * (min_i Q_r,i^target(s', a') - alpha log pi(a'|s'))``
        with ``a' ~ pi(.|s')``.

        Args:
            replay_data: The minibatch (observations, actions, next observations, dones).
            rewards: The rewards to learn, shape ``(batch, 1)`` (from :meth:`_rewards`).
            next_actions: ``a' ~ pi(.|s')``, without gradient.
            next_log_prob: ``log pi(a'|s')``, shape ``(batch, 1)``.
            ent_coef: The temperature ``alpha``.

        Returns:
            The scalar loss.
        """
        current_q_values, next_q_values = self._critic_predictions(
            self.critic, self.critic_target, replay_data, next_actions
        )
        with th.no_grad():
            next_q = min_over_heads(next_q_values) - ent_coef * next_log_prob
            target_q_values = rewards + (1 - replay_data.dones) * self.gamma * next_q
        return twin_td_loss(current_q_values, target_q_values)

    def _critic_predictions(
        self,
        critic: th.nn.Module,
        critic_target: th.nn.Module | None,
        replay_data: CostReplayBufferSamples,
        next_actions: th.Tensor,
    ) -> tuple[QValues, QValues]:
        """A twin critic's heads at ``(s, a)`` and its bootstrap heads at ``(s', a')``.

        SAC's: ``Q_i(s, a)`` from ``critic`` (with gradient) and ``Q_i^target(s', a')``
        from ``critic_target`` (without). The reward critics and a layer's cost critics
        both go through here, so a learner that bootstraps differently (CrossQ: one joint
        forward of both batches through the online critic) overrides this one piece. Where
        :meth:`_fused_partner` names a partner critic and target, both pairs run in the same
        batched forwards, and the partner's values are kept for its own call with the same
        batch and next actions, the next one in the gradient step.

        Args:
            critic: The critic (``forward(obs, actions)`` -> one ``(batch, 1)`` per head).
            critic_target: Its target copy (``None`` where the learner has none).
            replay_data: The minibatch.
            next_actions: ``a' ~ pi(.|s')``, without gradient.

        Returns:
            ``(current, next)``: each ``(n_heads, batch, 1)`` (or a tuple of ``(batch, 1)``
            heads, where an override returns those).
        """
        stashed = self._fusion.pop("predictions", None)
        key = (critic, critic_target, replay_data, next_actions)
        if stashed is not None and all(a is b for a, b in zip(stashed[:4], key, strict=True)):
            return stashed[4]
        assert critic_target is not None, f"{type(self).__name__} bootstraps from targets"
        partner = self._fused_partner(critic, critic_target)
        if partner is None:
            with th.no_grad():
                next_q_values = stacked_q_values(
                    critic_target, replay_data.next_observations, next_actions
                )
            current = stacked_q_values(critic, replay_data.observations, replay_data.actions)
            return current, next_q_values
        assert isinstance(critic, EnsembleCritic) and isinstance(critic_target, EnsembleCritic)
        with th.no_grad():
            next_q_values, partner_next = fused_q_values(
                [critic_target, partner[1]], replay_data.next_observations, next_actions
            )
        current, partner_current = fused_q_values(
            [critic, partner[0]], replay_data.observations, replay_data.actions
        )
        self._fusion["predictions"] = (
            *partner,
            replay_data,
            next_actions,
            (partner_current, partner_next),
        )
        return current, next_q_values

    def _fused_partner(self, critic: th.nn.Module, target: th.nn.Module) -> CriticPair | None:
        """Hook: a critic and its target to evaluate with ``critic`` and ``target`` (none).

        See :meth:`_critic_predictions`; the pairs must fuse
        (:func:`~tcl_sb3.sac_lag.critics.can_fuse`).

        Args:
            critic: The critic of a :meth:`_critic_predictions` call.
            target: Its target.

        Returns:
            The partner ``(critic, target)``, or ``None`` to evaluate ``critic`` alone.
        """
        return None

    def actor_q_value(self, observations: th.Tensor, actions_pi: th.Tensor) -> th.Tensor:
        """The reward value the actor maximises: ``min_i Q_r,i(s, a)`` (SAC's).

        Args:
            observations: States ``s``.
            actions_pi: ``a ~ pi(.|s)``, differentiable (reparameterised).

        Returns:
            Values, shape ``(batch, 1)``.
        """
        return stacked_q_values(self.critic, observations, actions_pi).amin(dim=0)

    def actor_loss(
        self,
        observations: th.Tensor,
        actions_pi: th.Tensor,
        log_prob: th.Tensor,
        ent_coef: th.Tensor,
    ) -> th.Tensor:
        """SAC's actor loss ``E[alpha log pi(a|s) - min_i Q_r,i(s, a)]``, ``a ~ pi(.|s)``.

        Args:
            observations: States ``s``.
            actions_pi: ``a ~ pi(.|s)``, differentiable (reparameterised).
            log_prob: ``log pi(a|s)``, shape ``(batch, 1)``.
            ent_coef: The temperature ``alpha``.

        Returns:
            The scalar loss.
        """
        return (ent_coef * log_prob - self.actor_q_value(observations, actions_pi)).mean()

    def _optimize_critics(self, losses: list[th.Tensor]) -> None:
        """One gradient of the summed critic losses, one optimiser step per critic.

        Args:
            losses: One loss per optimiser of :meth:`_critic_optimizers`, in its order.
        """
        optimizers = self._critic_optimizers()
        assert len(losses) == len(optimizers), "one critic loss per critic optimiser"
        # The critics share no parameter: the sum's gradients are each loss's own
        total = losses[0]
        for loss in losses[1:]:
            total = total + loss
        apply_gradients(optimizers, total)

    def _optimize_actor(self, actor_loss: th.Tensor, ent_coef_loss: th.Tensor | None) -> None:
        """One gradient for the actor and temperature losses, restricted to their parameters.

        ``alpha`` is detached in the actor loss and ``log_prob`` in the temperature loss, so
        the summed gradient gives each its own (SAC's two backward passes, in one), and the
        critics' weight gradients, which SAC computes and discards, are not computed.
        """
        optimizers = [self.actor.optimizer]
        loss = actor_loss
        if ent_coef_loss is not None:
            assert self.ent_coef_optimizer is not None
            optimizers.append(self.ent_coef_optimizer)
            loss = actor_loss + ent_coef_loss
        apply_gradients(optimizers, loss)

    def _update_target_networks(self) -> None:
        """Polyak update of the reward critics' targets (and their batch-norm statistics)."""
        polyak_update_pairs(self._critic_target_pairs, self.tau)
        # Copy running stats (batch norm), see SB3 issue #996
        polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

    # ------------------------------------------------------------------ persistence
    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "_critic_target_pairs",
            "_fusion",
            "_last_train_stats",
            "demonstrations",
            "_demo_tensors",
        ]


__all__ = [
    "QValues",
    "SACBase",
    "min_over_heads",
    "twin_critic_loss",
    "twin_td_loss",
]
