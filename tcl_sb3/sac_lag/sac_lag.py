"""SACLag: Lagrangian soft actor-critic, the constrained RL (CRL) step of the TCL paper.

The paper (Preliminaries, Eq. crl; Sec. "Generalization of Learned Constraints") solves a
constrained MDP through its Lagrangian dual

    min_{lambda >= 0} max_pi  E_pi[ r(s, a) - lambda * (c(s, a) - xi) ]          (Eq. crl)

with the per-step constraint ``E_pi[c(s, a)] <= xi`` used for transfer (the per-episode
form ``E_pi[C(tau)] <= xi_tau`` is the safe-RL convention; both are supported). The inner
``max`` is SAC on the Lagrangian reward ``r - lambda * c``, written with separate reward
and cost critics; the outer ``min`` is a projected (or PID) step on ``lambda`` from the
measured constraint value (:mod:`tcl_sb3.common.lagrange`).
"""

from __future__ import annotations

import io
import math
import pathlib
from collections import deque
from collections.abc import Iterable
from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy, ContinuousCritic
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import polyak_update, safe_mean
from stable_baselines3.sac import SAC
from torch.nn import functional as F

from tcl_sb3.common.checks import check_fraction, check_positive_ints, is_finite_number
from tcl_sb3.common.costs import costs_from_infos
from tcl_sb3.common.io import write_sb3_atomic
from tcl_sb3.common.lagrange import LagrangeMultiplier, LagrangeUpdate
from tcl_sb3.demonstrations import Demonstrations, TransitionsLike, as_transitions
from tcl_sb3.sac_lag.buffers import CostReplayBuffer, CostReplayBufferSamples
from tcl_sb3.sac_lag.policies import CnnPolicy, MlpPolicy, SACLagPolicy

SelfSACLag = TypeVar("SelfSACLag", bound="SACLag")

CostLimitType = Literal["per_step", "per_episode"]
COST_LIMIT_TYPES: tuple[CostLimitType, ...] = ("per_step", "per_episode")
CostCriticReduction = Literal["max", "mean"]
COST_CRITIC_REDUCTIONS: tuple[CostCriticReduction, ...] = ("max", "mean")


def twin_critic_loss(
    critic: ContinuousCritic, observations: th.Tensor, actions: th.Tensor, target: th.Tensor
) -> th.Tensor:
    """SAC's critic loss ``0.5 * sum_i MSE(Q_i(s, a), target)`` over the critic's heads.

    Args:
        critic: The (reward, cost or other) critic.
        observations: Observations ``s``, shape ``(batch, *obs_shape)``.
        actions: Actions ``a`` (scaled to [-1, 1]), shape ``(batch, action_dim)``.
        target: The Bellman target, shape ``(batch, 1)``, without gradient.

    Returns:
        The scalar loss.
    """
    current_q_values = critic(observations, actions)
    loss = 0.5 * sum(F.mse_loss(current_q, target) for current_q in current_q_values)
    assert isinstance(loss, th.Tensor)
    return loss


class SACLag(SAC):
    """Lagrangian Soft Actor-Critic: SAC with a constraint ``J_c <= cost_limit``.

    Reads the per-step cost ``c(s, a)`` from ``info["cost"]`` (a
    :class:`~tcl_sb3.sac_lag.buffers.CostReplayBuffer` stores it beside the reward), learns
    twin cost critics ``Q_c`` with targets beside SAC's reward critics, and optimises the
    actor on the Lagrangian of Eq. (crl) with a multiplier ``lambda >= 0`` updated from the
    measured constraint value. ``cost_limit=None`` disables the cost part: the same code
    path is then SB3's SAC (bit for bit under the same seed), for subclasses and baselines.

    Subclasses reuse the loss pieces rather than ``train()``: override
    :meth:`_rewards` / :meth:`_costs` to train on a learned reward or cost, and
    :meth:`critic_loss`, :meth:`cost_critic_loss`, :meth:`actor_loss`,
    :meth:`entropy_coef_loss`, :meth:`measured_cost` or :meth:`update_lagrange_multiplier`
    to change one piece.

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

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MlpPolicy,
        "CnnPolicy": CnnPolicy,
    }
    policy: SACLagPolicy
    replay_buffer: CostReplayBuffer
    cost_critic: ContinuousCritic
    cost_critic_target: ContinuousCritic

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
        if cost_limit is not None:
            if not (is_finite_number(cost_limit) and cost_limit >= 0.0):
                raise ValueError(
                    f"`cost_limit` must be a finite number >= 0, got {cost_limit}; "
                    "pass `cost_limit=None` to train without a constraint."
                )
            cost_limit = float(cost_limit)
        if cost_limit_type not in COST_LIMIT_TYPES:
            raise ValueError(
                f"Unknown `cost_limit_type` {cost_limit_type!r}; valid ones are {COST_LIMIT_TYPES}."
            )
        if cost_critic_reduction not in COST_CRITIC_REDUCTIONS:
            raise ValueError(
                f"Unknown `cost_critic_reduction` {cost_critic_reduction!r}; "
                f"valid ones are {COST_CRITIC_REDUCTIONS}."
            )
        cost_gamma = check_fraction(
            "cost_gamma", gamma if cost_gamma is None else cost_gamma, include_one=True
        )
        check_positive_ints(
            cost_window_steps=cost_window_steps, cost_window_episodes=cost_window_episodes
        )
        demonstration_ratio = check_fraction("demonstration_ratio", demonstration_ratio)
        if replay_buffer_class is None:
            replay_buffer_class = CostReplayBuffer
        elif not issubclass(replay_buffer_class, CostReplayBuffer):
            raise ValueError(
                f"`replay_buffer_class` must store costs (a subclass of CostReplayBuffer), "
                f"got {replay_buffer_class.__name__}."
            )
        # Unconstrained runs accept envs without info["cost"] (their costs are NaN)
        replay_buffer_kwargs = {
            "require_cost": cost_limit is not None,
            **(replay_buffer_kwargs or {}),
        }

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
            replay_buffer_kwargs=replay_buffer_kwargs,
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
                "SACLag supports Box (and other non-Dict) observation spaces only; "
                "flatten the Dict observation, e.g. with gymnasium.wrappers.FlattenObservation."
            )

        self.cost_limit = cost_limit
        self.cost_limit_type: CostLimitType = cost_limit_type
        self.cost_gamma = cost_gamma
        self.cost_critic_reduction: CostCriticReduction = cost_critic_reduction
        self.cost_window_steps = cost_window_steps
        self.cost_window_episodes = cost_window_episodes
        # The multiplier holds its hyperparameters and state (saved with the model)
        self.lagrange = LagrangeMultiplier(
            initial_value=initial_lagrange_multiplier,
            update=lagrange_update,
            lr=lagrange_lr,
            kp=pid_kp,
            ki=pid_ki,
            kd=pid_kd,
            max_value=lambda_max,
        )
        # Rollout cost statistics (filled by _update_info_buffer)
        self.ep_cost_buffer: deque[float] | None = None
        self._step_cost_window: deque[float] = deque(maxlen=cost_window_steps)
        self._episode_cost_window: deque[float] = deque(maxlen=cost_window_episodes)
        self._running_episode_costs = np.zeros(0, dtype=np.float64)  # sized by _setup_learn
        # Measurements (transitions or episodes) not yet used by a multiplier update
        self._new_cost_measurements = 0
        # Mean of the losses of the last train() call, read at log time (no per-step sync)
        self._last_train_stats: tuple[tuple[str, ...], th.Tensor] | None = None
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

        if _init_setup_model:
            self._setup_model()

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
        """Whether the cost part is on (``cost_limit`` is not ``None``)."""
        return self.cost_limit is not None

    @property
    def lagrange_multiplier(self) -> float:
        """The current multiplier ``lambda`` (0.0 when unconstrained)."""
        return self.lagrange.value if self.constrained else 0.0

    def _setup_model(self) -> None:
        super()._setup_model()
        self._setup_demonstrations()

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
        transitions = as_transitions(demonstrations)
        obs = np.asarray(transitions.obs, dtype=np.float32)
        next_obs = np.asarray(transitions.next_obs, dtype=np.float32)
        acts = np.asarray(transitions.acts, dtype=np.float32)
        if not isinstance(self.action_space, spaces.Box):
            raise ValueError("Demonstrations need a Box action space.")
        if next_obs.shape[1:] != self.observation_space.shape or obs.shape != next_obs.shape:
            raise ValueError(
                f"Demonstration observations have shape {next_obs.shape[1:]}, the env's "
                f"{self.observation_space.shape}."
            )
        if acts.shape[1:] != self.action_space.shape:
            raise ValueError(
                f"Demonstration actions have shape {acts.shape[1:]}, the env's "
                f"{self.action_space.shape}."
            )
        # The env clips out-of-box actions: the action the expert applied
        acts = np.clip(acts, self.action_space.low, self.action_space.high)
        dones = np.asarray(transitions.dones, dtype=np.float32).reshape(-1)
        rewards, costs = self.label_demonstrations(next_obs, acts, transitions)
        self._demo_obs = obs
        self._demo_next_obs = next_obs
        self._demo_actions = self.policy.scale_action(acts).astype(np.float32)
        self._demo_dones = dones
        self._demo_rewards = np.asarray(rewards, dtype=np.float32).reshape(-1)
        self._demo_costs = np.asarray(costs, dtype=np.float32).reshape(-1)
        # Kept as arrays only (the model file then needs no demonstration objects)
        self.demonstrations = None

    def label_demonstrations(
        self, next_obs: np.ndarray, actions: np.ndarray, transitions: TransitionsLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """The reward and cost of each prior transition, as the current task defines them.

        Reads the env's batched ``transition_reward_and_cost(next_obs, actions)`` (the
        first env of the ``VecEnv``; the outermost wrapper that has it wins, so a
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
        name = "transition_reward_and_cost"
        if self.env is None or not self.env.has_attr(name):
            raise ValueError(
                "SACLag relabels demonstrations with the env's batched "
                f"`{name}(next_obs, actions) -> (rewards, costs)`, which this env does not "
                "have (every tcl_gym env and RewardDecompositionWrapper do): add it to the "
                "env or override `label_demonstrations`."
            )
        rewards, costs = self.env.env_method(name, next_obs, actions, indices=[0])[0]
        rewards = np.asarray(rewards, dtype=np.float64).reshape(-1)
        costs = np.asarray(costs, dtype=np.float64).reshape(-1)
        if rewards.shape != (len(next_obs),) or costs.shape != (len(next_obs),):
            raise ValueError(
                f"`{name}` must return one reward and one cost per transition "
                f"({len(next_obs)}), got shapes {rewards.shape} and {costs.shape}."
            )
        for what, values in (("rewards", rewards), ("costs", costs)):
            # Stored as float32: 1e39 is finite here and inf there
            with np.errstate(over="ignore"):
                bad = np.flatnonzero(~np.isfinite(values.astype(np.float32)))
            if bad.size:
                raise ValueError(
                    f"`{name}` returned {what} that are not finite in float32 (the dtype they "
                    f"are stored in): transition {int(bad[0])} has {float(values[bad[0]])!r}; "
                    "return finite values of magnitude below 3.4e38."
                )
        return rewards, costs

    def _create_aliases(self) -> None:
        super()._create_aliases()
        self.cost_critic = self.policy.cost_critic
        self.cost_critic_target = self.policy.cost_critic_target
        # Parameter lists of the per-step updates, gathered once (as SAC's batch_norm_stats);
        # loading parameters copies into these same tensors
        self._actor_parameters: list[th.Tensor] = list(self.actor.parameters())
        self._target_pairs: dict[bool, tuple[list[th.Tensor], list[th.Tensor]]] = {}
        for constrained in (False, True):
            critics = [(self.critic, self.critic_target)]
            if constrained:
                critics.append((self.cost_critic, self.cost_critic_target))
            sources: list[th.Tensor] = [p for critic, _ in critics for p in critic.parameters()]
            targets: list[th.Tensor] = [p for _, target in critics for p in target.parameters()]
            assert len(sources) == len(targets), "critics and their targets do not match"
            self._target_pairs[constrained] = (sources, targets)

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
            self._step_cost_window = deque(maxlen=self.cost_window_steps)
            self._episode_cost_window = deque(maxlen=self.cost_window_episodes)
            self._new_cost_measurements = 0
        assert self.env is not None, "You must set the environment before calling learn()"
        if env_reset or self._running_episode_costs.shape != (self.env.num_envs,):
            self._running_episode_costs = np.zeros(self.env.num_envs, dtype=np.float64)
        return super()._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )

    def _update_info_buffer(
        self, infos: list[dict[str, Any]], dones: np.ndarray | None = None
    ) -> None:
        """SB3's episode statistics plus the cost statistics of the step.

        Args:
            infos: The step's infos, one dict per env.
            dones: The step's episode-end flags.

        Raises:
            ValueError: If the cost part is on and an info has no ``"cost"``.
        """
        super()._update_info_buffer(infos, dones)
        assert self.ep_cost_buffer is not None, "_setup_learn() was not called"
        costs = costs_from_infos(infos, required=self.constrained).astype(np.float64)
        # The sample of E_pi[c(s, a)] of Eq. (crl), per-step form (NaN: env without a cost)
        finite_costs = costs[np.isfinite(costs)].tolist()
        self._step_cost_window.extend(finite_costs)
        if self.cost_limit_type == "per_step":
            self._new_cost_measurements += len(finite_costs)
        self._running_episode_costs += costs
        if dones is not None:
            for idx in np.flatnonzero(dones):
                episode_cost = float(self._running_episode_costs[idx])
                self._running_episode_costs[idx] = 0.0
                if math.isfinite(episode_cost):
                    self.ep_cost_buffer.append(episode_cost)
                    self._episode_cost_window.append(episode_cost)
                    if self.cost_limit_type == "per_episode":
                        self._new_cost_measurements += 1

    def dump_logs(self) -> None:
        """Record the cost statistics and the last losses, then write SB3's logs."""
        if self.ep_cost_buffer:
            self.logger.record("rollout/ep_cost_mean", safe_mean(list(self.ep_cost_buffer)))
        if self._last_train_stats is not None:
            names, values = self._last_train_stats
            for name, value in zip(names, values.tolist(), strict=True):
                self.logger.record(f"train/{name}", value)
        if self.constrained:
            self.logger.record("train/lagrange_multiplier", self.lagrange.value)
            measured = self.measured_cost()
            if measured is not None:
                self.logger.record("train/cost_value", measured)
        super().dump_logs()

    # ------------------------------------------------------------------ training
    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """Run ``gradient_steps`` updates of the critics, cost critics, actor and temperature.

        Args:
            gradient_steps: Number of gradient steps.
            batch_size: Minibatch size.
        """
        self.policy.set_training_mode(True)
        self._update_learning_rate(self._optimizers())

        # Outer min over lambda of Eq. (crl): one step per call that has new measurements
        # (every call for "per_step", after each finished episode for "per_episode")
        lagrange_multiplier = 0.0
        if self.constrained:
            measured = self.measured_cost()
            if measured is not None and self._new_cost_measurements > 0:
                self.update_lagrange_multiplier(measured)
                self._new_cost_measurements = 0
            lagrange_multiplier = self.lagrange.value

        stats: list[th.Tensor] = []
        for gradient_step in range(gradient_steps):
            replay_data = self._sample_batch(batch_size)
            if self.use_sde:
                self.actor.reset_noise()

            # pi's actions at s (actor, temperature) and at s' (targets of both critics)
            actions_pi, log_prob = self.actor.action_log_prob(replay_data.observations)
            log_prob = log_prob.reshape(-1, 1)
            ent_coef, ent_coef_loss = self.entropy_coef_loss(log_prob)
            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(
                    replay_data.next_observations
                )
            next_log_prob = next_log_prob.reshape(-1, 1)

            # Reward critics (soft Bellman) and cost critics (Bellman on the cost): one
            # backward through the summed losses, one optimiser step each
            rewards = self._rewards(replay_data)
            critic_loss = self.critic_loss(
                replay_data, rewards, next_actions, next_log_prob, ent_coef
            )
            cost_critic_loss = None
            if self.constrained:
                costs = self._costs(replay_data)
                cost_critic_loss = self.cost_critic_loss(replay_data, costs, next_actions)
            self._optimize_critics(critic_loss, cost_critic_loss)

            # Actor: inner max over pi of Eq. (crl), with the critics just updated
            actor_loss = self.actor_loss(
                replay_data.observations, actions_pi, log_prob, ent_coef, lagrange_multiplier
            )
            self._optimize_actor(actor_loss, ent_coef_loss)

            if gradient_step % self.target_update_interval == 0:
                self._update_target_networks()

            losses = {"critic_loss": critic_loss, "actor_loss": actor_loss, "ent_coef": ent_coef}
            if ent_coef_loss is not None:
                losses["ent_coef_loss"] = ent_coef_loss
            if cost_critic_loss is not None:
                losses["cost_critic_loss"] = cost_critic_loss
            stats.append(th.stack([loss.detach().reshape(()) for loss in losses.values()]))

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if stats:  # logged by dump_logs: no host-device sync per gradient step
            self._last_train_stats = (tuple(losses), th.stack(stats).mean(dim=0))

    def _optimizers(self) -> list[th.optim.Optimizer]:
        """The optimisers whose learning rate follows ``learning_rate``."""
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.constrained:
            optimizers.append(self.cost_critic.optimizer)
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        return optimizers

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
        demo = self._demonstration_batch(n_demo)
        return CostReplayBufferSamples(
            *(th.cat([a, d]) for a, d in zip(agent[:6], demo[:6], strict=True))
        )

    def _demonstration_batch(self, batch_size: int) -> CostReplayBufferSamples:
        """A uniform minibatch of the demonstrations, as replay samples.

        Args:
            batch_size: Number of transitions.

        Returns:
            The batch (rewards and costs from :meth:`label_demonstrations`).
        """
        assert self._demo_tensors is not None, "no demonstrations"
        obs, actions, next_obs, dones, rewards, costs = self._demo_tensors
        # The global numpy RNG, as SB3's buffers (seeded by set_random_seed)
        index = th.as_tensor(
            np.random.randint(0, len(obs), size=batch_size),  # noqa: NPY002
            device=obs.device,
        )
        return CostReplayBufferSamples(
            obs[index], actions[index], next_obs[index], dones[index], rewards[index], costs[index]
        )

    def _rewards(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
        """The reward the critics learn (hook): the env's reward by default.

        TCL overrides it to return a learned reward ``r_theta(s, a)``.

        Args:
            replay_data: The minibatch.

        Returns:
            Rewards, shape ``(batch, 1)``.
        """
        return replay_data.rewards

    def _costs(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
        """The cost the cost critics learn (hook): the env's ``info["cost"]`` by default.

        Args:
            replay_data: The minibatch.

        Returns:
            Costs, shape ``(batch, 1)``.
        """
        return replay_data.costs

    def entropy_coef_loss(self, log_prob: th.Tensor) -> tuple[th.Tensor, th.Tensor | None]:
        """The temperature ``alpha`` and, when it is learned, its loss (SAC's).

        Args:
            log_prob: ``log pi(a|s)`` of the actor's actions, shape ``(batch, 1)``.

        Returns:
            ``(alpha, loss)``: ``alpha`` detached (shape ``(1,)`` or ``()``), and the loss
            ``-log_alpha * (log_prob + target_entropy)`` or ``None`` if ``alpha`` is fixed.
        """
        if self.ent_coef_optimizer is None or self.log_ent_coef is None:
            return self.ent_coef_tensor, None
        # Detach alpha so that only the temperature loss changes it (softlearning #60)
        ent_coef = th.exp(self.log_ent_coef.detach())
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
        with th.no_grad():
            next_q_values = th.cat(
                self.critic_target(replay_data.next_observations, next_actions), dim=1
            )
            next_q_values, _ = th.min(next_q_values, dim=1, keepdim=True)
            next_q_values = next_q_values - ent_coef * next_log_prob
            target_q_values = rewards + (1 - replay_data.dones) * self.gamma * next_q_values
        return twin_critic_loss(
            self.critic, replay_data.observations, replay_data.actions, target_q_values
        )

    def _reduce_cost_q(self, cost_q_values: tuple[th.Tensor, ...]) -> th.Tensor:
        """Combine the cost critics' heads (``cost_critic_reduction``): max or mean."""
        if self.cost_critic_reduction == "max":
            if len(cost_q_values) == 2:  # the twin case in one op
                return th.maximum(*cost_q_values)
            return th.max(th.cat(cost_q_values, dim=1), dim=1, keepdim=True)[0]
        return th.mean(th.cat(cost_q_values, dim=1), dim=1, keepdim=True)

    def cost_critic_loss(
        self, replay_data: CostReplayBufferSamples, costs: th.Tensor, next_actions: th.Tensor
    ) -> th.Tensor:
        """Bellman loss of the cost critics (no entropy term: the cost is not soft).

        ``Q_c(s, a) <- c + cost_gamma * (1 - d) * reduce_j Q_c,j^target(s', a')`` with the
        same ``a' ~ pi(.|s')`` as the reward target; ``reduce`` is the max over the twin
        targets by default, the pessimistic choice for a cost (it overestimates).

        Args:
            replay_data: The minibatch.
            costs: The costs to learn, shape ``(batch, 1)`` (from :meth:`_costs`).
            next_actions: ``a' ~ pi(.|s')``, without gradient.

        Returns:
            The scalar loss.
        """
        with th.no_grad():
            next_cost_q = self._reduce_cost_q(
                self.cost_critic_target(replay_data.next_observations, next_actions)
            )
            target = costs + (1 - replay_data.dones) * self.cost_gamma * next_cost_q
        return twin_critic_loss(
            self.cost_critic, replay_data.observations, replay_data.actions, target
        )

    def actor_loss(
        self,
        observations: th.Tensor,
        actions_pi: th.Tensor,
        log_prob: th.Tensor,
        ent_coef: th.Tensor,
        lagrange_multiplier: float,
    ) -> th.Tensor:
        """The actor loss, the inner ``max_pi`` of Eq. (crl) in SAC's form.

        ``E[alpha log pi(a|s) - (min_i Q_r,i(s, a) - lambda * Q_c(s, a))] / (1 + lambda)``
        with ``a ~ pi(.|s)``: SAC's loss on the Lagrangian reward ``r - lambda * c``
        (the constant ``lambda * xi`` of Eq. (crl) does not depend on ``pi``). Dividing
        by ``1 + lambda`` keeps the gradient's scale bounded as ``lambda`` grows. With
        ``lambda == 0`` (slack constraint or unconstrained) the cost critics are skipped
        and the loss is SAC's.

        Args:
            observations: States ``s``.
            actions_pi: ``a ~ pi(.|s)``, differentiable (reparameterised).
            log_prob: ``log pi(a|s)``, shape ``(batch, 1)``.
            ent_coef: The temperature ``alpha``.
            lagrange_multiplier: ``lambda >= 0``.

        Returns:
            The scalar loss.
        """
        q_values_pi = th.cat(self.critic(observations, actions_pi), dim=1)
        min_qf_pi, _ = th.min(q_values_pi, dim=1, keepdim=True)
        if lagrange_multiplier == 0.0:
            return (ent_coef * log_prob - min_qf_pi).mean()
        cost_q_pi = self._reduce_cost_q(self.cost_critic(observations, actions_pi))
        lagrangian = min_qf_pi - lagrange_multiplier * cost_q_pi
        return (ent_coef * log_prob - lagrangian).mean() / (1.0 + lagrange_multiplier)

    def measured_cost(self) -> float | None:
        """The measured constraint value ``J_c`` the multiplier is updated from.

        The observed cost of the agent's own recent rollouts: the mean per-step cost of
        the last ``cost_window_steps`` transitions (``"per_step"``, a sample mean of
        ``E_pi[c(s, a)]``, the left-hand side of the paper's per-step constraint), or the
        mean cost of the last ``cost_window_episodes`` finished episodes
        (``"per_episode"``, of ``E_pi[C(tau)]`` in Eq. (crl)). It is preferred to the cost
        critic's estimate because it is unbiased for the policy that collected the data
        (the critic is a bootstrapped, overestimated-by-design discounted sum whose scale
        would have to be converted to the limit's unit) and costs no forward pass.

        Returns:
            ``J_c``, or ``None`` before there is any measurement.
        """
        window = (
            self._step_cost_window
            if self.cost_limit_type == "per_step"
            else self._episode_cost_window
        )
        if not window:
            return None
        return float(sum(window) / len(window))

    def update_lagrange_multiplier(self, measured_cost: float) -> float:
        """One step of the outer ``min_{lambda >= 0}`` of Eq. (crl).

        The gradient of the Lagrangian in ``lambda`` is ``-(J_c - xi)``, so ``lambda`` grows
        while the constraint is violated and shrinks (to exactly 0) while it is slack; see
        :class:`~tcl_sb3.common.lagrange.LagrangeMultiplier` for the two rules.

        Args:
            measured_cost: The measured constraint value ``J_c`` (see :meth:`measured_cost`).

        Returns:
            The updated ``lambda``.
        """
        assert self.cost_limit is not None, "update_lagrange_multiplier() needs a cost_limit"
        return self.lagrange.update(measured_cost - self.cost_limit)

    def _optimize_critics(self, critic_loss: th.Tensor, cost_critic_loss: th.Tensor | None) -> None:
        """One backward through the summed critic losses, one optimiser step per critic."""
        self.critic.optimizer.zero_grad()
        if cost_critic_loss is None:
            critic_loss.backward()
        else:
            self.cost_critic.optimizer.zero_grad()
            # The two critics share no parameter: the sum's gradients are each loss's own
            (critic_loss + cost_critic_loss).backward()
            self.cost_critic.optimizer.step()
        self.critic.optimizer.step()

    def _optimize_actor(self, actor_loss: th.Tensor, ent_coef_loss: th.Tensor | None) -> None:
        """One backward for the actor and temperature losses, restricted to their parameters.

        ``alpha`` is detached in the actor loss and ``log_prob`` in the temperature loss, so
        the summed backward gives each its own gradient (SAC's two backward passes, in
        one), and ``inputs=`` skips the critics' weight gradients, which SAC computes and
        discards.
        """
        self.actor.optimizer.zero_grad()
        loss = actor_loss
        inputs = self._actor_parameters
        if ent_coef_loss is not None:
            assert self.ent_coef_optimizer is not None and self.log_ent_coef is not None
            self.ent_coef_optimizer.zero_grad()
            loss = actor_loss + ent_coef_loss
            inputs = [*inputs, self.log_ent_coef]
        loss.backward(inputs=inputs)
        if ent_coef_loss is not None:
            assert self.ent_coef_optimizer is not None
            self.ent_coef_optimizer.step()
        self.actor.optimizer.step()

    def _update_target_networks(self) -> None:
        """Polyak update of the reward and (if constrained) cost critic targets."""
        sources, targets = self._target_pairs[self.constrained]
        # SB3's polyak_update (same arithmetic) as two multi-tensor ops
        with th.no_grad():
            th._foreach_mul_(targets, 1.0 - self.tau)
            th._foreach_add_(targets, sources, alpha=self.tau)
        # Copy running stats (batch norm), see SB3 issue #996
        polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

    # ------------------------------------------------------------------ persistence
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

    def save(
        self,
        path: str | pathlib.Path | io.BufferedIOBase,
        exclude: Iterable[str] | None = None,
        include: Iterable[str] | None = None,
    ) -> None:
        """Save the model as SB3's ``save`` does, atomically.

        The ``.zip`` is written to a temporary file beside the destination and renamed over
        it when complete, so an interrupted save keeps the previous file. The format is
        SB3's: its ``data`` entry holds cloudpickled objects, so load models only from
        sources you trust (the learned constraint's ``.npz`` never executes code).

        Args:
            path: File path (``.zip`` is appended to a name without a suffix) or an open
                binary file.
            exclude: Attributes not to save (SB3's ``exclude``).
            include: Attributes to save that are excluded by default.
        """
        save = super().save
        if isinstance(path, io.BufferedIOBase):
            save(path, exclude, include)
            return
        write_sb3_atomic(path, "zip", lambda file: save(file, exclude, include))

    def save_replay_buffer(self, path: str | pathlib.Path | io.BufferedIOBase) -> None:
        """Save the replay buffer (a pickle, as SB3 writes it), atomically like :meth:`save`.

        Args:
            path: File path (``.pkl`` is appended to a name without a suffix) or an open
                binary file.
        """
        save = super().save_replay_buffer
        if isinstance(path, io.BufferedIOBase):
            save(path)
            return
        write_sb3_atomic(path, "pkl", save)

    def load_replay_buffer(self, path: Any, truncate_last_traj: bool = True) -> None:
        """Load a replay buffer saved by ``save_replay_buffer``; it must store costs.

        Args:
            path: File (or file object) written by ``save_replay_buffer``.
            truncate_last_traj: See SB3's ``load_replay_buffer`` (``HerReplayBuffer`` only).

        Raises:
            ValueError: If the file holds a replay buffer without costs (e.g. from SAC).
        """
        super().load_replay_buffer(path, truncate_last_traj)
        buffer: ReplayBuffer = self.replay_buffer
        if not isinstance(buffer, CostReplayBuffer):
            raise ValueError(
                f"The replay buffer in {path!r} is a {type(buffer).__name__} without costs; "
                "SACLag needs a CostReplayBuffer (saved by SACLag.save_replay_buffer)."
            )

    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "cost_critic",
            "cost_critic_target",
            "_actor_parameters",
            "_target_pairs",
            "_last_train_stats",
            "demonstrations",
            "_demo_tensors",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, saved_pytorch_variables = super()._get_torch_save_params()
        return [*state_dicts, "cost_critic.optimizer"], saved_pytorch_variables


__all__ = ["SACLag", "SACLagPolicy", "twin_critic_loss"]
