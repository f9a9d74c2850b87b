"""TCL: transferable constraint learning (Jang, Song and Park), on SACLag's pieces.

TCL learns, from demonstrations ``D_E`` and a task-reward space ``R_p``, a total reward
``r`` by maximum-causal-entropy IRL and decomposes it additively, ``r = r_p + r_c``, with
``r_p in R_p`` chosen so that the task policy is as close as possible to the total policy
(the reward decomposition ``J_RD``); ``c = -r_c`` is the transferable constraint (paper
Eq. problem). The continuous-action, off-policy reading implemented here; one iteration
(one :meth:`TCL.train` call) is:

1. Policy step, the inner ``min_pi`` of Eq. (j_irl): SAC updates of ``pi`` and ``Q`` on the
   learned total reward ``r_theta`` (SACLag with its cost part off; :meth:`TCL._rewards`),
   on minibatches of the agent's replay buffer mixed with demonstration transitions
   (``policy_demo_ratio``).
2. Reward step, the outer ``max_r`` of Eq. (j_irl): gradient ascent on
   ``E_{D_E}[r_theta] - E_pi[r_theta]`` with an L2 penalty on reward values and a
   gradient penalty (:meth:`TCL.irl_loss`).
3. and 4. Reward decomposition, Sec. "Approximation of TCL": the task reward ``r_p`` on
   the task features and the task critic ``Q_p`` minimise
   ``J_RD = KL(exp(Q_p(s,.)/alpha)/Z_p || exp(Q(s,.)/alpha)/Z)
   + alpha_rd * ||Q_p(s,a) - (r_p + gamma V_p(s'))||^2`` with ``Q`` held fixed
   (:meth:`TCL.decomposition_loss`).
5. ``r_c = r_theta - r_p``; the constraint is ``c = -r_c = r_p - r_theta``
   (:attr:`TCL.constraint`), with the paper's threshold ``xi = max_{D_E} c``.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any, ClassVar, Literal, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy, ContinuousCritic
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback, Schedule
from stable_baselines3.common.utils import polyak_update
from stable_baselines3.common.vec_env import VecEnv

import tcl_gym  # noqa: F401  (registers the TCL/ env ids, so TCL("MlpPolicy", "TCL/...") works)
from tcl_sb3.common.checks import (
    check_fraction,
    check_int_sequence,
    check_non_negative,
    check_optional_positive,
    check_optional_positive_ints,
    check_positive,
    check_positive_ints,
    is_integer,
)
from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
from tcl_sb3.common.reward_nets import (
    ACTIVATIONS,
    FEATURE_TRANSFORMS,
    FeatureTransform,
    GroundTruthRewardNet,
    MlpRewardNet,
    RewardNet,
    SumRewardNet,
)
from tcl_sb3.demonstrations import (
    Demonstrations,
    TransitionsLike,
    load_demonstrations,
    mirror_demonstrations,
    shipped_env_ids,
)
from tcl_sb3.sac_lag import CostReplayBuffer, CostReplayBufferSamples, MlpPolicy, SACLagPolicy
from tcl_sb3.sac_lag.sac_lag import SACLag

SelfTCL = TypeVar("SelfTCL", bound="TCL")

RewardInputs = Literal["state", "state_action"]
REWARD_INPUTS: tuple[RewardInputs, ...] = ("state", "state_action")

RewardStructure = Literal["additive", "residual"]
REWARD_STRUCTURES: tuple[RewardStructure, ...] = ("additive", "residual")


class TCL(SACLag):
    """Transferable constraint learning: IRL with reward decomposition, on SACLag's pieces.

    The policy step is SAC on the learned total reward (SACLag with ``cost_limit=None``:
    the env's reward and cost are never read for training; they are only logged, as
    ``rollout/ep_rew_mean`` and ``rollout/ep_cost_mean``). See the module docstring for
    the iteration and ``docs/algorithms/tcl.md`` for the equations.

    Rewards follow the ``tcl_gym`` convention: they read the observation *after* the step
    and the action that led to it, ``r(s', a)`` for a transition ``(s, a, s')``, the
    arguments of the envs' batched ``task_reward`` and ``cost``; the critics score
    ``(s, a)``. The learned cost :attr:`constraint` takes the same arguments.

    Args:
        policy: The policy model (``"MlpPolicy"`` or a :class:`SACLagPolicy` subclass).
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``), with a flat Box
            observation space.
        demonstrations: ``D_E``: a directory in imitation's format, a list of imitation
            ``Trajectory`` objects, or ``Transitions``. ``None``: the demonstrations
            shipped for the env's id (``tcl_sb3.demonstrations.load_demonstrations``).
        mirror_demonstrations: Add the mirror image of every demonstration to ``D_E``
            under the env's mirror symmetry
            (:func:`tcl_sb3.demonstrations.mirror_demonstrations`; TrayCarry's left-right
            mirror). Demonstrations of one direction teach a constraint only about that
            direction (on TrayCarry the learned cost flagged 31% of the mirrored
            demonstration steps); their images are demonstrations of the mirrored tasks,
            so the constraint sees both. ``False``: ``D_E`` as given.
        task_feature_indices: The observation indices of the task features that span
            ``R_p``; ``None``: the env's ``task_feature_indices``.
        task_feature_transform: ``"none"``: ``r_p`` reads the task features as they are;
            ``"norm"``: their Euclidean norm only (the paper's distance ``d`` to the goal
            when the features are the displacement from it: its ``R_p`` of WallFollow and
            Wipe). ``None``: the env's ``task_feature_transform`` if it declares one, else
            ``"none"``.
        task_reward_net_arch: Hidden layers of the ``r_p`` MLP; ``()`` makes ``r_p``
            linear in the features (the linear family of ``R_p``).
        reward_structure: How ``r_theta`` is built. ``"additive"``: ``r_theta = r_p + r_c``
            with ``r_c`` its own MLP on ``constraint_obs_indices`` (the decomposition's
            constraint ``r = r_p + r_c`` of Eq. problem built into the model; the IRL step
            trains both terms, the decomposition step ``r_p``), so the constraint
            ``c = -r_c`` reads only task-agnostic inputs. ``"residual"``: ``r_theta`` is
            one MLP on ``reward_obs_indices`` and ``r_c = r_theta - r_p`` (the paper's
            literal construction; ``c`` then reads every input of ``r_theta``).
        constraint_obs_indices: The observation indices ``r_c`` reads in the additive
            structure; ``None``: the env's ``constraint_feature_indices`` if it declares
            them, else every index that is not a task feature.
        reward_inputs: Inputs of ``r_c`` (additive) or ``r_theta`` (residual):
            ``"state_action"`` (``r(s', a)``) or ``"state"`` (``r(s')``).
        reward_obs_indices: The observation indices ``r_theta`` reads in the residual
            structure (``None``: all).
        reward_net_arch: Hidden layers of the ``r_c`` (additive) or ``r_theta`` (residual)
            MLP.
        reward_activation: Activation of both reward MLPs (a name of
            :data:`tcl_sb3.common.reward_nets.ACTIVATIONS`).
        reward_lr: Adam learning rate of the reward step.
        reward_update_freq: Run the reward step every this many :meth:`train` calls
            (every env step with ``train_freq=1``).
        reward_gradient_steps: Gradient steps of one reward step.
        reward_batch_size: Demonstration and agent transitions per reward gradient step
            (each).
        reward_l2_coef: ``c_2`` of the L2 penalty ``c_2 (E_D[r^2] + E_pi[r^2])`` that keeps
            the reward step well posed (bounds ``r`` to ``[-1/(2 c_2), 1/(2 c_2)]``).
        reward_grad_penalty_coef: Coefficient of the zero-centred gradient penalty
            ``E[||grad_x r(x)||^2]`` on interpolates of demonstration and agent inputs
            (0: off).
        reward_agent_window: Agent transitions of the reward and decomposition steps are
            drawn from the last this many steps (per env) of the replay buffer; ``None``:
            the whole buffer.
        policy_demo_ratio: Share of each SAC minibatch of the policy step drawn from
            ``D_E`` instead of the replay buffer (0: the agent's own rollouts only). The
            soft Bellman equation of ``Q`` on ``r_theta`` holds on any transition, so
            demonstration transitions are valid off-policy data; they show the critic
            the high-reward states early (as RLPD's symmetric sampling).
        task_critic_net_arch: Hidden layers of ``Q_p`` (``None``: the critics').
        rd_lr: Adam learning rate of the decomposition step (``r_p`` and ``Q_p``).
        rd_update_freq: Run the decomposition step every this many :meth:`train` calls.
        rd_gradient_steps: Gradient steps of one decomposition step.
        rd_batch_size: States per decomposition gradient step.
        rd_uniform_samples: Actions per state drawn uniformly over the action box to
            estimate the two normalisers ``Z_p`` and ``Z`` of the KL term.
        rd_policy_samples: Extra actions per state drawn from ``pi`` (importance-weighted
            against the mixture proposal), which put samples where ``Q`` peaks.
        kl_coef: Weight of the KL term of ``J_RD`` (1 in the paper; 0 is an ablation).
        alpha_rd: Weight ``alpha`` of the Bellman term of ``J_RD`` (1 in the paper).
        rd_temperature: Temperature of the energy-based policies ``exp(Q/T)`` of the KL
            term. ``None``: SAC's current ``alpha``, so that ``exp(Q/alpha)`` is the
            policy SAC optimises; a number fixes it (1.0 is the paper's literal
            ``exp(Q)``). A small temperature makes both policies nearly greedy and the KL
            informative near their modes only.
        soft_task_critic: ``V_p(s') = E_pi[Q_p(s', a') - alpha log pi(a'|s')]`` (soft, as
            SAC's ``Q``, so that ``r_p = r`` gives ``Q_p = Q`` and a zero KL) instead of
            ``E_pi[Q_p(s', a')]``.
        rd_max_grad_norm: Gradient-norm clip of the decomposition step (``None``: off).
        debug_ground_truth_task_reward: Debugging: regress ``r_p`` on the env's true
            ``task_reward(obs, action)`` instead of learning it by ``J_RD``, to check the
            rest of the pipeline (needs a ``DummyVecEnv`` of ``tcl_gym`` envs).
        learning_rate: Adam learning rate of the actor, critics and temperature.
        buffer_size: Size of the replay buffer.
        learning_starts: Transitions collected before learning starts.
        batch_size: Minibatch size of each SAC gradient step.
        tau: Polyak coefficient of the target networks (critics and ``Q_p``).
        gamma: Discount factor (also of ``Q_p``).
        train_freq: Update the model every ``train_freq`` steps (or ``(n, "episode")``).
        gradient_steps: SAC gradient steps per :meth:`train` call (-1: as many as steps).
        action_noise: Optional action noise for exploration.
        replay_buffer_class: A :class:`CostReplayBuffer` subclass (``None``: that class).
        replay_buffer_kwargs: Keyword arguments of the replay buffer.
        optimize_memory_usage: SB3's memory-efficient replay buffer variant.
        ent_coef: SAC's entropy coefficient ``alpha`` (``"auto_<init>"`` to learn it). The
            default starts at 0.1 rather than SAC's 1.0: the regularised learned reward is
            bounded (about ``[-1/(2 c_2), 1/(2 c_2)]``, much less with the gradient
            penalty), so an initial 1.0 would drown it in the entropy bonus for thousands
            of steps. It is also the default temperature of the KL term.
        target_update_interval: SAC gradient steps between target updates.
        target_entropy: Target entropy of the learned ``alpha``.
        use_sde: Use generalised State-Dependent Exploration.
        sde_sample_freq: Sample a new gSDE noise matrix every n steps.
        use_sde_at_warmup: Use gSDE instead of uniform sampling during warm-up.
        stats_window_size: Episodes averaged by the rollout logs.
        tensorboard_log: Tensorboard log directory.
        policy_kwargs: Keyword arguments of the policy.
        verbose: 0 silent, 1 info, 2 debug.
        seed: Seed of the random generators.
        device: PyTorch device.
        _init_setup_model: Whether to build the networks at construction.

    Raises:
        ValueError: With no demonstrations and none shipped for the env, no task
            features, or an invalid hyperparameter.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    reward_net: RewardNet
    task_reward_net: RewardNet
    task_critic: ContinuousCritic
    task_critic_target: ContinuousCritic
    reward_optimizer: th.optim.Optimizer
    rd_optimizer: th.optim.Optimizer

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        demonstrations: Demonstrations | None = None,
        *,
        mirror_demonstrations: bool = False,
        task_feature_indices: Sequence[int] | None = None,
        task_feature_transform: FeatureTransform | None = None,
        task_reward_net_arch: Sequence[int] = (64, 64),
        reward_structure: RewardStructure = "additive",
        constraint_obs_indices: Sequence[int] | None = None,
        reward_inputs: RewardInputs = "state",
        reward_obs_indices: Sequence[int] | None = None,
        reward_net_arch: Sequence[int] = (64, 64),
        reward_activation: str = "relu",
        reward_lr: float = 3e-4,
        reward_update_freq: int = 1,
        reward_gradient_steps: int = 1,
        reward_batch_size: int = 256,
        reward_l2_coef: float = 0.5,
        reward_grad_penalty_coef: float = 1.0,
        reward_agent_window: int | None = None,
        policy_demo_ratio: float = 0.5,
        task_critic_net_arch: Sequence[int] | None = None,
        rd_lr: float = 3e-4,
        rd_update_freq: int = 1,
        rd_gradient_steps: int = 1,
        rd_batch_size: int = 64,
        rd_uniform_samples: int = 16,
        rd_policy_samples: int = 16,
        kl_coef: float = 1.0,
        alpha_rd: float = 1.0,
        rd_temperature: float | None = None,
        soft_task_critic: bool = True,
        rd_max_grad_norm: float | None = 10.0,
        debug_ground_truth_task_reward: bool = False,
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
        ent_coef: str | float = "auto_0.1",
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
        _check_hyperparameters(
            task_feature_transform="none"
            if task_feature_transform is None
            else task_feature_transform,
            reward_inputs=reward_inputs,
            reward_structure=reward_structure,
            reward_activation=reward_activation,
            positive_ints={
                "reward_update_freq": reward_update_freq,
                "reward_gradient_steps": reward_gradient_steps,
                "reward_batch_size": reward_batch_size,
                "rd_update_freq": rd_update_freq,
                "rd_gradient_steps": rd_gradient_steps,
                "rd_batch_size": rd_batch_size,
            },
            non_negative={
                "reward_l2_coef": reward_l2_coef,
                "reward_grad_penalty_coef": reward_grad_penalty_coef,
                "kl_coef": kl_coef,
                "alpha_rd": alpha_rd,
                "rd_uniform_samples": rd_uniform_samples,
                "rd_policy_samples": rd_policy_samples,
            },
            positive={"reward_lr": reward_lr, "rd_lr": rd_lr},
        )
        if reward_structure == "additive" and reward_obs_indices is not None:
            raise ValueError(
                "`reward_obs_indices` selects the inputs of the one-net total reward of "
                "reward_structure='residual'; with 'additive' pass `constraint_obs_indices` "
                "(the inputs of r_c) instead."
            )
        if reward_structure == "residual" and constraint_obs_indices is not None:
            raise ValueError(
                "`constraint_obs_indices` are the inputs of r_c in reward_structure="
                "'additive'; with 'residual' pass `reward_obs_indices` instead."
            )
        check_optional_positive_ints(reward_agent_window=reward_agent_window)
        check_fraction("policy_demo_ratio", policy_demo_ratio)
        check_optional_positive(rd_temperature=rd_temperature, rd_max_grad_norm=rd_max_grad_norm)
        if not is_integer(rd_uniform_samples) or not is_integer(rd_policy_samples):
            raise ValueError(
                "`rd_uniform_samples` and `rd_policy_samples` must be integers >= 0, got "
                f"{rd_uniform_samples!r} and {rd_policy_samples!r}."
            )
        sequences = {
            name: None if value is None else check_int_sequence(name, value, minimum=minimum)
            for name, value, minimum in (
                ("task_feature_indices", task_feature_indices, 0),
                ("constraint_obs_indices", constraint_obs_indices, 0),
                ("reward_obs_indices", reward_obs_indices, 0),
                ("task_reward_net_arch", task_reward_net_arch, 1),
                ("reward_net_arch", reward_net_arch, 1),
                ("task_critic_net_arch", task_critic_net_arch, 1),
            )
        }
        if kl_coef > 0.0 and rd_uniform_samples + rd_policy_samples < 2:
            raise ValueError(
                "The KL term needs at least 2 sampled actions per state: raise "
                f"`rd_uniform_samples` ({rd_uniform_samples}) or `rd_policy_samples` "
                f"({rd_policy_samples})."
            )
        # The id of the demonstrations shipped for the env, read before SB3 makes the env
        self._env_id: str | None = env if isinstance(env, str) else _env_id(env)

        super().__init__(
            policy,
            env,
            cost_limit=None,  # the cost part is off: the policy step is SAC on r_theta
            demonstration_ratio=policy_demo_ratio,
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
        self.demonstrations = demonstrations
        self.mirror_demonstrations = bool(mirror_demonstrations)
        self.task_feature_indices = sequences["task_feature_indices"]
        self.task_feature_transform: FeatureTransform | None = task_feature_transform
        self.task_reward_net_arch: list[int] = sequences["task_reward_net_arch"] or []
        self.reward_structure: RewardStructure = reward_structure
        self.constraint_obs_indices = sequences["constraint_obs_indices"]
        self.reward_inputs: RewardInputs = reward_inputs
        self.reward_obs_indices = sequences["reward_obs_indices"]
        self.reward_net_arch: list[int] = sequences["reward_net_arch"] or []
        self.reward_activation = reward_activation
        self.reward_lr = float(reward_lr)
        self.reward_update_freq = reward_update_freq
        self.reward_gradient_steps = reward_gradient_steps
        self.reward_batch_size = reward_batch_size
        self.reward_l2_coef = float(reward_l2_coef)
        self.reward_grad_penalty_coef = float(reward_grad_penalty_coef)
        self.reward_agent_window = reward_agent_window
        self.task_critic_net_arch = sequences["task_critic_net_arch"]
        self.rd_lr = float(rd_lr)
        self.rd_update_freq = rd_update_freq
        self.rd_gradient_steps = rd_gradient_steps
        self.rd_batch_size = rd_batch_size
        self.rd_uniform_samples = int(rd_uniform_samples)
        self.rd_policy_samples = int(rd_policy_samples)
        self.kl_coef = float(kl_coef)
        self.alpha_rd = float(alpha_rd)
        self.rd_temperature = None if rd_temperature is None else float(rd_temperature)
        self.soft_task_critic = soft_task_critic
        self.rd_max_grad_norm = None if rd_max_grad_norm is None else float(rd_max_grad_norm)
        self.debug_ground_truth_task_reward = debug_ground_truth_task_reward
        self._tcl_train_calls = 0
        self._last_tcl_stats: tuple[tuple[str, ...], th.Tensor] | None = None

        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup
    def _setup_model(self) -> None:
        super()._setup_model()
        if (
            not isinstance(self.observation_space, spaces.Box)
            or len(self.observation_space.shape) != 1
        ):
            raise ValueError(
                f"TCL needs a flat Box observation space, got {self.observation_space}; "
                "flatten it, e.g. with gymnasium.wrappers.FlattenObservation."
            )
        assert isinstance(self.action_space, spaces.Box), "SAC needs a Box action space"
        obs_dim = int(self.observation_space.shape[0])
        act_dim = int(self.action_space.shape[0])
        if self.task_feature_indices is None:
            self.task_feature_indices = self._env_task_feature_indices()
        if self.task_feature_transform is None:
            self.task_feature_transform = self._env_task_feature_transform()
        # r_p in R_p: a function of the task features only (Sec. problem formulation)
        self.task_reward_net = MlpRewardNet(
            obs_dim,
            act_dim,
            obs_indices=self.task_feature_indices,
            use_action=False,
            feature_transform=self.task_feature_transform,
            hidden_sizes=self.task_reward_net_arch,
            activation=self.reward_activation,
        ).to(self.device)
        additive = self.reward_structure == "additive"
        if additive and self.constraint_obs_indices is None:
            self.constraint_obs_indices = self._env_constraint_feature_indices(obs_dim)
        # additive: r_c on task-agnostic inputs; residual: r_theta itself, one net
        learned = MlpRewardNet(
            obs_dim,
            act_dim,
            obs_indices=self.constraint_obs_indices if additive else self.reward_obs_indices,
            use_action=self.reward_inputs == "state_action",
            hidden_sizes=self.reward_net_arch,
            activation=self.reward_activation,
        ).to(self.device)
        # r_theta, the total reward of Eq. (j_irl): r_p + r_c (Eq. problem), or the one net
        # whose residual r_theta - r_p is r_c
        self.residual_reward_net: MlpRewardNet | None = learned if additive else None
        self.reward_net = SumRewardNet(self.task_reward_net, learned) if additive else learned
        # Q_p(s, a): the task critic (full state and action), with a target copy
        self.task_critic = self._make_task_critic()
        self.task_critic_target = self._make_task_critic()
        self.task_critic_target.load_state_dict(self.task_critic.state_dict())
        self.task_critic_target.set_training_mode(False)

        reward_parameters = list(self.reward_net.parameters())
        if self.residual_reward_net is not None and self.debug_ground_truth_task_reward:
            # r_p is regressed on the true task reward; the IRL step fits r_c around it
            reward_parameters = list(self.residual_reward_net.parameters())
        self.reward_optimizer = th.optim.Adam(reward_parameters, lr=self.reward_lr)
        self.rd_optimizer = th.optim.Adam(
            [*self.task_critic.parameters(), *self.task_reward_net.parameters()], lr=self.rd_lr
        )
        self._ground_truth_task_reward: GroundTruthRewardNet | None = None

    def _make_task_critic(self) -> ContinuousCritic:
        kwargs: dict[str, Any] = {**self.policy.critic_kwargs, "n_critics": 1}
        if self.task_critic_net_arch is not None:
            kwargs["net_arch"] = list(self.task_critic_net_arch)
        kwargs = self.policy._update_features_extractor(kwargs, None)
        return ContinuousCritic(**kwargs).to(self.device)

    def _resolve_demonstrations(self) -> Demonstrations:
        if self.demonstrations is not None:
            return self.demonstrations
        shipped = shipped_env_ids()
        if self._env_id is None or self._env_id not in shipped:
            env = f"the env {self._env_id!r}" if self._env_id else "this env (it has no id)"
            raise ValueError(
                f"TCL needs demonstrations and none are shipped for {env}: pass "
                "`demonstrations=` (a directory written by imitation.data.serialize.save, a "
                "list of imitation Trajectory objects, or Transitions). Shipped ones exist "
                f"for {shipped}."
            )
        return load_demonstrations(self._env_id)

    def _setup_demonstrations(self) -> None:
        """``D_E``: the given demonstrations, or the ones shipped for the env id."""
        if self.demonstrations is not None or self._demo_next_obs is None:
            self.demonstrations = self._resolve_demonstrations()
            if self.mirror_demonstrations:
                assert self.env is not None, "TCL needs its env to mirror the demonstrations"
                self.demonstrations = mirror_demonstrations(self.demonstrations, self.env)
        super()._setup_demonstrations()

    def label_demonstrations(
        self, next_obs: np.ndarray, actions: np.ndarray, transitions: TransitionsLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """Zeros: the policy step relabels every transition with ``r_theta`` (``_rewards``).

        Args:
            next_obs: Observations after each step.
            actions: The env actions.
            transitions: The transitions.

        Returns:
            Zero rewards and costs (TCL never reads either).
        """
        zeros = np.zeros(len(next_obs), dtype=np.float64)
        return zeros, zeros.copy()

    def _env_task_feature_indices(self) -> list[int]:
        message = (
            "TCL needs the task features that span the task-reward space R_p: pass "
            "`task_feature_indices=[...]` (the observation indices r_p may read, e.g. the "
            "displacement from the goal)"
        )
        if self.env is None:
            raise ValueError(f"{message}; there is no env to read them from.")
        try:
            indices = self.env.get_attr("task_feature_indices", [0])[0]
        except AttributeError:
            raise ValueError(f"{message}; the env declares no `task_feature_indices`.") from None
        if not indices:
            raise ValueError(f"{message}; the env's `task_feature_indices` is empty.")
        return [int(i) for i in indices]

    def _env_constraint_feature_indices(self, obs_dim: int) -> list[int]:
        """``r_c``'s inputs: the env's declared ones, else the non-task observation indices."""
        declared: Sequence[int] = ()
        if self.env is not None:
            try:
                declared = self.env.get_attr("constraint_feature_indices", [0])[0]
            except AttributeError:
                declared = ()
        if declared:
            return [int(i) for i in declared]
        task = set(self.task_feature_indices or ())
        rest = [i for i in range(obs_dim) if i not in task]
        if not rest:
            raise ValueError(
                "The additive reward structure needs inputs for r_c: every observation index "
                "is a task feature. Pass `constraint_obs_indices=[...]` or use "
                "`reward_structure='residual'`."
            )
        return rest

    def _env_task_feature_transform(self) -> FeatureTransform:
        """The env's declared transform of its task features (``"none"`` if it has none)."""
        if self.env is None:
            return "none"
        try:
            transform = self.env.get_attr("task_feature_transform", [0])[0]
        except AttributeError:
            return "none"
        if transform not in FEATURE_TRANSFORMS:
            raise ValueError(
                f"The env declares task_feature_transform={transform!r}; valid ones are "
                f"{FEATURE_TRANSFORMS}. Pass `task_feature_transform=` explicitly."
            )
        return transform

    def _ground_truth(self) -> GroundTruthRewardNet:
        if self._ground_truth_task_reward is None:
            assert isinstance(self.action_space, spaces.Box)
            if self.env is None:
                raise ValueError("debug_ground_truth_task_reward needs the env.")
            try:
                fn = self.env.get_attr("task_reward", [0])[0]
            except AttributeError:
                fn = None
            if not callable(fn):
                raise ValueError(
                    "debug_ground_truth_task_reward needs an env with a batched "
                    "`task_reward(obs, action)` (the tcl_gym envs), in a DummyVecEnv."
                )
            self._ground_truth_task_reward = GroundTruthRewardNet(
                fn,
                int(self.observation_space.shape[0]),  # type: ignore[index]
                int(self.action_space.shape[0]),
                self.action_space.low,
                self.action_space.high,
            )
        return self._ground_truth_task_reward

    # ------------------------------------------------------------------ training
    def learn(
        self: SelfTCL,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "TCL",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTCL:
        """Train for ``total_timesteps`` env steps (SB3's ``learn``).

        Args:
            total_timesteps: Number of env steps (over all envs).
            callback: Callback(s) called at every step.
            log_interval: Episodes between two log dumps.
            tb_log_name: Name of the tensorboard run.
            reset_num_timesteps: Whether to reset the timestep counter.
            progress_bar: Display a progress bar (tqdm and rich).

        Returns:
            The trained model.

        Raises:
            ValueError: If the env is wrapped in ``VecNormalize`` (the demonstrations
                would not be normalised like the agent's observations).
        """
        if self._vec_normalize_env is not None:
            raise ValueError(
                "TCL does not support VecNormalize: the demonstrations' observations are "
                "not normalised like the agent's. Train on the raw env."
            )
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """One TCL iteration: policy step, then (at their frequencies) reward and RD steps.

        Args:
            gradient_steps: SAC gradient steps of the policy step.
            batch_size: SAC minibatch size.
        """
        # 1. Policy step, inner min_pi of Eq. (j_irl): SAC on r_theta (see _rewards)
        super().train(gradient_steps, batch_size)
        self._tcl_train_calls += 1
        stats: dict[str, list[th.Tensor]] = {}

        # 2. Reward step, outer max_r of Eq. (j_irl)
        if self._tcl_train_calls % self.reward_update_freq == 0:
            self.reward_net.train()
            for _ in range(self.reward_gradient_steps):
                demo_obs, demo_actions = self._sample_demonstrations(self.reward_batch_size)
                agent = self._sample_agent_batch(self.reward_batch_size)
                loss, info = self.irl_loss(
                    demo_obs, demo_actions, agent.next_observations, agent.actions
                )
                self.reward_optimizer.zero_grad()
                loss.backward()
                self.reward_optimizer.step()
                for key, value in info.items():
                    stats.setdefault(key, []).append(value)

        # 3.+4. Reward decomposition (Sec. approx), Q held fixed
        if self._tcl_train_calls % self.rd_update_freq == 0:
            for _ in range(self.rd_gradient_steps):
                replay_data = self._sample_agent_batch(self.rd_batch_size)
                info = self.decomposition_step(replay_data)
                for key, value in info.items():
                    stats.setdefault(key, []).append(value)

        if stats:  # logged by dump_logs: no host-device sync per step
            names = tuple(stats)
            self._last_tcl_stats = (
                names,
                th.stack([th.stack(stats[name]).mean() for name in names]),
            )

    def _rewards(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
        """The learned total reward ``r_theta(s', a)`` that SAC's critics learn (hook).

        Args:
            replay_data: The minibatch.

        Returns:
            Rewards, shape ``(batch, 1)``, without gradient.
        """
        with th.no_grad():
            return self.reward_net(replay_data.next_observations, replay_data.actions).reshape(
                -1, 1
            )

    def irl_loss(
        self,
        demo_obs: th.Tensor,
        demo_actions: th.Tensor,
        agent_obs: th.Tensor,
        agent_actions: th.Tensor,
    ) -> tuple[th.Tensor, dict[str, th.Tensor]]:
        """The reward step's loss: minus the outer objective of Eq. (j_irl), regularised.

        ``-(E_{D_E}[r] - E_pi[r]) + c_2 (E_{D_E}[r^2] + E_pi[r^2]) + c_gp E[||grad r||^2]``.
        The entropy ``H(pi)`` of Eq. (j_irl) does not depend on ``r``. Without a
        regulariser the objective is unbounded (shift ``r`` up on the demonstrations);
        the L2 term makes its maximiser the bounded ``(p_E - p_pi) / (2 c_2 (p_E + p_pi))``
        over the two sample distributions, and the gradient penalty (zero-centred, on
        random interpolates of the two batches) keeps ``r`` smooth between them.

        Args:
            demo_obs: Demonstration observations after the step, ``(batch, obs_dim)``.
            demo_actions: Their normalised actions, ``(batch, act_dim)``.
            agent_obs: Agent observations after the step (replay buffer).
            agent_actions: Their normalised actions.

        Returns:
            The loss and detached statistics (``irl_loss``, ``reward_demo_mean``,
            ``reward_agent_mean``).
        """
        reward_demo = self.reward_net(demo_obs, demo_actions)
        reward_agent = self.reward_net(agent_obs, agent_actions)
        # Outer max_r of Eq. (j_irl): E_{D_E}[r(s, a)] - E_pi[r(s, a)]
        objective = reward_demo.mean() - reward_agent.mean()
        loss = -objective
        if self.reward_l2_coef > 0.0:
            loss = loss + self.reward_l2_coef * (
                reward_demo.square().mean() + reward_agent.square().mean()
            )
        if self.reward_grad_penalty_coef > 0.0:
            n = min(len(demo_obs), len(agent_obs))
            mix = th.rand(n, 1, device=demo_obs.device)
            obs_hat = (mix * demo_obs[:n] + (1 - mix) * agent_obs[:n]).requires_grad_(True)
            act_hat = (mix * demo_actions[:n] + (1 - mix) * agent_actions[:n]).requires_grad_(True)
            grads = th.autograd.grad(
                self.reward_net(obs_hat, act_hat).sum(),
                [obs_hat, act_hat],
                create_graph=True,
                allow_unused=True,  # a state-only reward does not read the action
            )
            penalty = sum(g.square().sum(dim=1) for g in grads if g is not None)
            assert isinstance(penalty, th.Tensor)
            loss = loss + self.reward_grad_penalty_coef * penalty.mean()
        return loss, {
            "irl_loss": loss.detach(),
            "reward_demo_mean": reward_demo.detach().mean(),
            "reward_agent_mean": reward_agent.detach().mean(),
        }

    def _ent_coef(self) -> th.Tensor:
        """SAC's current temperature ``alpha``, detached."""
        if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
            return th.exp(self.log_ent_coef.detach())
        return self.ent_coef_tensor

    def _q_total(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """``Q(s, a)``, the total reward's critic (SAC's, min over its heads), no gradient.

        Args:
            obs: States, ``(batch, obs_dim)``.
            actions: Normalised actions, ``(batch, act_dim)``.

        Returns:
            ``Q``, shape ``(batch, 1)``.
        """
        with th.no_grad():
            q_values = th.cat(self.critic(obs, actions), dim=1)
            return th.min(q_values, dim=1, keepdim=True)[0]

    def _policy_log_prob(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """``log pi(a|s)`` of given normalised actions, no gradient, shape ``(batch,)``."""
        with th.no_grad():
            mean_actions, log_std, kwargs = self.actor.get_action_dist_params(obs)
            distribution = self.actor.action_dist.proba_distribution(
                mean_actions, log_std, **kwargs
            )
            return distribution.log_prob(actions).reshape(-1)

    def energy_kl(self, obs: th.Tensor, temperature: th.Tensor) -> th.Tensor:
        """``KL(exp(Q_p(s,.)/T)/Z_p || exp(Q(s,.)/T)/Z)``, Eq. (approx), batch mean.

        The energy-based policies ``pi_p ~ exp(Q_p/T)`` and ``pi ~ exp(Q/T)`` share
        one set of sampled actions per state: ``rd_uniform_samples`` uniform over the
        action box and ``rd_policy_samples`` from ``pi``. With the mixture proposal
        ``q(a|s)``, ``Z ~ mean_j exp(Q(s, a_j)/T) / q(a_j|s)`` (likewise ``Z_p``) and
        ``KL ~ sum_j w_j [log pi_p(a_j|s) - log pi(a_j|s)]`` with self-normalised weights
        ``w_j ~ exp(Q_p(s, a_j)/T) / q(a_j|s)`` (a consistent estimate; with uniform
        samples only it is the KL of the two softmaxes over the samples). ``Q`` is fixed;
        the gradient reaches ``Q_p``.

        Args:
            obs: States ``s`` (agent data), ``(batch, obs_dim)``.
            temperature: ``T`` (SAC's ``alpha`` unless ``rd_temperature`` is set).

        Returns:
            The scalar KL estimate.
        """
        batch = obs.shape[0]
        n_uniform, n_policy = self.rd_uniform_samples, self.rd_policy_samples
        n_samples = n_uniform + n_policy
        assert isinstance(self.action_space, spaces.Box)
        act_dim = int(self.action_space.shape[0])
        flat_obs = obs.repeat_interleave(n_samples, dim=0)
        parts = [2.0 * th.rand(batch, n_uniform, act_dim, device=obs.device) - 1.0]
        if n_policy > 0:
            with th.no_grad():
                pi_actions, _ = self.actor.action_log_prob(obs.repeat_interleave(n_policy, dim=0))
            parts.append(pi_actions.reshape(batch, n_policy, act_dim))
        flat_actions = th.cat(parts, dim=1).reshape(batch * n_samples, act_dim)

        # log q(a_j|s) of the mixture proposal (uniform density on [-1, 1]^d is 2^-d)
        log_uniform = -act_dim * math.log(2.0)
        if n_policy == 0:
            log_proposal = th.full((batch, n_samples), log_uniform, device=obs.device)
        else:
            log_pi = self._policy_log_prob(flat_obs, flat_actions).reshape(batch, n_samples)
            if n_uniform == 0:
                log_proposal = log_pi
            else:
                log_proposal = th.logaddexp(
                    math.log(n_uniform / n_samples) + th.full_like(log_pi, log_uniform),
                    math.log(n_policy / n_samples) + log_pi,
                )

        logits = (self._q_total(flat_obs, flat_actions) / temperature).reshape(batch, n_samples)
        logits_p = (self.task_critic(flat_obs, flat_actions)[0] / temperature).reshape(
            batch, n_samples
        )
        # log pi_p(a_j|s) = Q_p/T - log Z_p and log pi(a_j|s) = Q/T - log Z, with the
        # importance-sampled normalisers (their common log(n_samples) cancels)
        log_weights_p = logits_p - log_proposal
        log_pi_p = logits_p - th.logsumexp(log_weights_p, dim=1, keepdim=True)
        log_pi_total = logits - th.logsumexp(logits - log_proposal, dim=1, keepdim=True)
        weights_p = th.softmax(log_weights_p, dim=1)
        return (weights_p * (log_pi_p - log_pi_total)).sum(dim=1).mean()

    def decomposition_loss(
        self, replay_data: CostReplayBufferSamples
    ) -> tuple[th.Tensor, dict[str, th.Tensor]]:
        """``J_RD`` of Sec. "Approximation of TCL" on a batch of agent transitions.

        ``kl_coef * KL(pi_p || pi) + alpha_rd * ||Q_p(s,a) - (r_p(s',a) + gamma V_p(s'))||^2``
        with ``V_p(s') = E_{a'~pi}[Q_p^target(s', a') - alpha log pi(a'|s')]`` (the soft
        value under the total policy ``pi``; ``soft_task_critic=False`` drops the entropy
        term). ``r_p`` keeps its gradient through the Bellman target: the condition
        ``Q_p in Q_p`` is projected onto the reward space ``R_p``. Minimised over ``r_p``
        and ``Q_p``; ``Q`` is fixed.

        Args:
            replay_data: Agent transitions ``(s, a, s', done)``.

        Returns:
            The loss and detached statistics (``rd_loss``, ``kl``, ``bellman_residual``,
            ``task_reward_mean``).
        """
        obs, actions = replay_data.observations, replay_data.actions
        next_obs, dones = replay_data.next_observations, replay_data.dones
        ent_coef = self._ent_coef()
        # r_p(s', a) in R_p: the task reward on the task features of the step's result
        task_rewards = self.task_reward_net(next_obs, actions).reshape(-1, 1)
        # V_p(s') = E_{a' ~ pi}[Q_p(s', a') (- alpha log pi(a'|s'))], "assuming the total
        # policy pi" (Sec. approx), from the target copy of Q_p
        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(next_obs)
            next_value = self.task_critic_target(next_obs, next_actions)[0]
            if self.soft_task_critic:
                next_value = next_value - ent_coef * next_log_prob.reshape(-1, 1)
        # Bellman equation of Q_p: Q_p(s, a) := r_p(s, a) + gamma V_p(s')
        target = task_rewards + (1.0 - dones) * self.gamma * next_value
        bellman = (self.task_critic(obs, actions)[0] - target).square().mean()
        # Eq. (approx): KL between the energy-based policies of Q_p and Q
        if self.kl_coef > 0.0:
            temperature = (
                ent_coef
                if self.rd_temperature is None
                else th.tensor(self.rd_temperature, device=obs.device)
            )
            kl = self.energy_kl(obs, temperature)
        else:
            kl = th.zeros((), device=obs.device)
        loss = self.kl_coef * kl + self.alpha_rd * bellman
        return loss, {
            "rd_loss": loss.detach(),
            "kl": kl.detach(),
            "bellman_residual": bellman.detach(),
            "task_reward_mean": task_rewards.detach().mean(),
        }

    def decomposition_step(self, replay_data: CostReplayBufferSamples) -> dict[str, th.Tensor]:
        """One gradient step of the reward decomposition, then the ``Q_p`` target update.

        With ``debug_ground_truth_task_reward`` the step instead regresses ``r_p`` on the
        env's true task reward (mean squared error, logged as ``rd_loss``).

        Args:
            replay_data: Agent transitions.

        Returns:
            Detached statistics.
        """
        self.task_reward_net.train()
        self.task_critic.set_training_mode(True)
        if self.debug_ground_truth_task_reward:
            truth = self._ground_truth()(replay_data.next_observations, replay_data.actions)
            prediction = self.task_reward_net(replay_data.next_observations, replay_data.actions)
            loss = (prediction - truth).square().mean()
            info = {"rd_loss": loss.detach(), "task_reward_mean": prediction.detach().mean()}
        else:
            loss, info = self.decomposition_loss(replay_data)
        self.rd_optimizer.zero_grad()
        loss.backward()
        if self.rd_max_grad_norm is not None:
            th.nn.utils.clip_grad_norm_(
                [p for group in self.rd_optimizer.param_groups for p in group["params"]],
                self.rd_max_grad_norm,
            )
        self.rd_optimizer.step()
        polyak_update(self.task_critic.parameters(), self.task_critic_target.parameters(), self.tau)
        return info

    def _sample_demonstrations(self, batch_size: int) -> tuple[th.Tensor, th.Tensor]:
        """A uniform minibatch of ``D_E``: next observations and normalised actions."""
        batch = self._demonstration_batch(batch_size)
        return batch.next_observations, batch.actions

    def _sample_agent_batch(self, batch_size: int) -> CostReplayBufferSamples:
        """Agent transitions: the last ``reward_agent_window`` steps (or the whole buffer)."""
        if self.reward_agent_window is None:
            return self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
        buffer = self.replay_buffer
        stored = buffer.buffer_size if buffer.full else buffer.pos
        window = max(1, min(self.reward_agent_window, stored))
        offsets = np.random.randint(0, window, size=batch_size)  # noqa: NPY002
        indices = (buffer.pos - 1 - offsets) % buffer.buffer_size
        return buffer._get_samples(indices, env=self._vec_normalize_env)

    def dump_logs(self) -> None:
        """Record the last TCL statistics (``train/irl_loss``, ``train/kl``, ...), then SB3's."""
        if self._last_tcl_stats is not None:
            names, values = self._last_tcl_stats
            for name, value in zip(names, values.tolist(), strict=True):
                self.logger.record(f"train/{name}", value)
        super().dump_logs()

    # ------------------------------------------------------------------ results
    def _snapshot(self, net: RewardNet) -> RewardNet:
        return copy.deepcopy(net).cpu().eval()

    def _learned_reward(self, name: str, net: RewardNet, description: str) -> LearnedReward:
        assert isinstance(self.action_space, spaces.Box)
        return LearnedReward(
            {name: (1.0, self._snapshot(net))},
            action_low=self.action_space.low,
            action_high=self.action_space.high,
            description=description,
        )

    @property
    def reward(self) -> LearnedReward:
        """The learned total reward ``r_theta`` (a snapshot, on the CPU)."""
        if self.residual_reward_net is not None:
            assert isinstance(self.action_space, spaces.Box)
            return LearnedReward(
                {
                    "task_reward": (1.0, self._snapshot(self.task_reward_net)),
                    "residual_reward": (1.0, self._snapshot(self.residual_reward_net)),
                },
                action_low=self.action_space.low,
                action_high=self.action_space.high,
                description="TCL total reward r = r_p + r_c (Eq. j_irl, additive structure)",
            )
        return self._learned_reward("reward", self.reward_net, "TCL total reward r (Eq. j_irl)")

    @property
    def task_reward(self) -> LearnedReward:
        """The learned task reward ``r_p`` on the task features (a snapshot, on the CPU)."""
        return self._learned_reward(
            "task_reward", self.task_reward_net, "TCL task reward r_p (Sec. problem formulation)"
        )

    @property
    def constraint(self) -> LearnedConstraint:
        """The transferable constraint ``c = -r_c`` (a snapshot, on the CPU).

        ``-r_c`` itself in the additive structure, ``r_p - r_theta`` in the residual one.
        Its threshold is the paper's ``xi = max_{(s,a) in D_E} c(s, a)`` (Sec.
        "Generalization of Learned Constraints"): every demonstrated step is valid.
        """
        assert isinstance(self.action_space, spaces.Box)
        where = self._env_id or "an env"
        if self.residual_reward_net is not None:
            constraint = LearnedConstraint(
                {"residual_reward": (-1.0, self._snapshot(self.residual_reward_net))},
                threshold=0.0,
                action_low=self.action_space.low,
                action_high=self.action_space.high,
                description=(
                    f"TCL constraint c = -r_c on {where} (additive structure); threshold = "
                    "max of c over the demonstrations"
                ),
            )
        else:
            constraint = LearnedConstraint.from_decomposition(
                self._snapshot(self.reward_net),
                self._snapshot(self.task_reward_net),
                threshold=0.0,
                action_low=self.action_space.low,
                action_high=self.action_space.high,
                description=(
                    f"TCL constraint c = r_p - r on {where}; threshold = max of c over the "
                    "demonstrations"
                ),
            )
        assert self._demo_next_obs is not None and self._demo_actions is not None
        with th.no_grad():
            costs = constraint(th.tensor(self._demo_next_obs), th.tensor(self._demo_actions))
        constraint.threshold = float(costs.max())
        return constraint

    # ------------------------------------------------------------------ persistence
    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "demonstrations",
            "reward_net",
            "task_reward_net",
            "residual_reward_net",
            "task_critic",
            "task_critic_target",
            "reward_optimizer",
            "rd_optimizer",
            "_demo_tensors",
            "_ground_truth_task_reward",
            "_last_tcl_stats",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, saved_pytorch_variables = super()._get_torch_save_params()
        return [
            *state_dicts,
            "reward_net",
            "task_reward_net",
            "task_critic",
            "task_critic_target",
            "reward_optimizer",
            "rd_optimizer",
        ], saved_pytorch_variables


def _env_id(env: GymEnv) -> str | None:
    """The registered id of an env object (a ``VecEnv``'s first env), if any."""
    try:
        spec = env.get_attr("spec", [0])[0] if isinstance(env, VecEnv) else env.spec
    except AttributeError:
        return None
    return None if spec is None else str(spec.id)


def _check_hyperparameters(
    *,
    task_feature_transform: str,
    reward_inputs: str,
    reward_structure: str,
    reward_activation: str,
    positive_ints: dict[str, int],
    non_negative: dict[str, float],
    positive: dict[str, float],
) -> None:
    if task_feature_transform not in FEATURE_TRANSFORMS:
        raise ValueError(
            f"Unknown `task_feature_transform` {task_feature_transform!r}; valid ones are "
            f"{FEATURE_TRANSFORMS}."
        )
    if reward_inputs not in REWARD_INPUTS:
        raise ValueError(
            f"Unknown `reward_inputs` {reward_inputs!r}; valid ones are {REWARD_INPUTS}."
        )
    if reward_structure not in REWARD_STRUCTURES:
        raise ValueError(
            f"Unknown `reward_structure` {reward_structure!r}; valid ones are {REWARD_STRUCTURES}."
        )
    if reward_activation not in ACTIVATIONS:
        raise ValueError(
            f"Unknown `reward_activation` {reward_activation!r}; valid ones are "
            f"{sorted(ACTIVATIONS)}."
        )
    check_positive_ints(**positive_ints)
    check_non_negative(**non_negative)
    check_positive(**positive)


__all__ = ["REWARD_INPUTS", "REWARD_STRUCTURES", "TCL", "RewardInputs", "RewardStructure"]
