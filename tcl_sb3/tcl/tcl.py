"""TCL: transferable constraint learning (Jang, Song and Park), on SAC's pieces.

TCL learns, from demonstrations ``D_E`` and a task-reward space ``R_p``, a total reward
``r`` by maximum-causal-entropy IRL and decomposes it additively, ``r = r_p + r_c``, with
``r_p in R_p`` chosen so that the task policy is as close as possible to the total policy
(the reward decomposition ``J_RD``); ``c = -r_c`` is the transferable constraint (paper
Eq. problem). The continuous-action, off-policy reading implemented here; one iteration
(one :meth:`TCL.train` call) is:

1. Policy step, the inner ``min_pi`` of Eq. (j_irl): SAC updates of ``pi`` and ``Q`` on the
   learned total reward ``r_theta`` (:class:`~tcl_sb3.sac_lag.base.SACBase`'s update with
   the :meth:`TCL._rewards` hook), on minibatches of the agent's replay buffer mixed with
   demonstration transitions (``demonstration_ratio``).
2. Reward step, the outer ``max_r`` of Eq. (j_irl): gradient ascent on
   ``E_{D_E}[r_theta] - E_pi[r_theta]`` with an L2 penalty on reward values and a
   gradient penalty (:meth:`TCL.irl_loss`, set by
   :class:`~tcl_sb3.tcl.config.RewardLearningConfig`).
3. and 4. Reward decomposition, Sec. "Approximation of TCL": the task reward ``r_p`` on
   the task features and the task critic ``Q_p`` minimise
   ``J_RD = KL(exp(Q_p(s,.)/alpha)/Z_p || exp(Q(s,.)/alpha)/Z)
   + alpha_RD * ||Q_p(s,a) - (r_p + gamma V_p(s'))||^2`` with ``Q`` held fixed
   (:meth:`TCL.decomposition_loss`, set by :class:`~tcl_sb3.tcl.config.DecompositionConfig`).
5. ``r_c = r_theta - r_p``; the constraint is ``c = -r_c = r_p - r_theta``
   (:attr:`TCL.constraint`), with the paper's threshold ``xi = max_{D_E} c``.

TCL needs SAC's pieces and not the Lagrangian: it subclasses
:class:`~tcl_sb3.sac_lag.base.SACBase`, not :class:`~tcl_sb3.sac_lag.SACLag`, and has no
cost critics, no multiplier and no cost limit (the env's cost is only logged).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BasePolicy, ContinuousCritic
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from typing_extensions import Unpack

import tcl_gym  # noqa: F401  (registers the TCL/ env ids, so TCL("MlpPolicy", "TCL/...") works)
from tcl_sb3.common.checks import check_int_sequence
from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
from tcl_sb3.common.envs import env_id_of
from tcl_sb3.common.reward_nets import FeatureTransform, MlpRewardNet, RewardNet, SumRewardNet
from tcl_sb3.demonstrations import (
    Demonstrations,
    TransitionsLike,
    mirror_demonstrations,
    resolve_demonstrations,
)
from tcl_sb3.sac_lag.arguments import TargetNetworkKwargs
from tcl_sb3.sac_lag.base import SACBase
from tcl_sb3.sac_lag.buffers import CostReplayBufferSamples
from tcl_sb3.sac_lag.critics import EnsembleCritic, parameter_pairs, polyak_update_pairs
from tcl_sb3.sac_lag.optim import FusedAdam
from tcl_sb3.sac_lag.policies import MlpPolicy, SACLagPolicy
from tcl_sb3.tcl import env_features
from tcl_sb3.tcl.config import DecompositionConfig, RewardLearningConfig, as_config
from tcl_sb3.tcl.energy_kl import proposal_samples, sampled_kl

SelfTCL = TypeVar("SelfTCL", bound="TCL")

#: Gradient-norm clip of the decomposition step. The KL's self-normalised importance
#: weights can put a state's whole weight on one sampled action where ``Q_p`` and ``Q``
#: disagree most; the clip bounds such a step (SB3's DQN clips at the same norm, 10).
DECOMPOSITION_MAX_GRAD_NORM = 10.0

#: Env steps of ``TCL.learn()`` without a budget: the main job's (``tcl demo --tcl-steps``).
DEFAULT_LEARN_TIMESTEPS = 6_000


class TCL(SACBase):
    """Transferable constraint learning: IRL with reward decomposition, on SAC's pieces.

    The policy step is SAC on the learned total reward (the env's reward and cost are
    never read for training; they are only logged, as ``rollout/ep_rew_mean`` and
    ``rollout/ep_cost_mean``). See the module docstring for the iteration and
    ``docs/algorithms/tcl.md`` for the equations.

    Rewards follow the ``tcl_gym`` convention: they read the observation *after* the step
    and the action that led to it, ``r(s', a)`` for a transition ``(s, a, s')``, the
    arguments of the envs' batched ``task_reward`` and ``cost``; the critics score
    ``(s, a)``. The learned cost :attr:`constraint` takes the same arguments.

    Args:
        policy: The policy model (``"MlpPolicy"`` or a :class:`SACLagPolicy` subclass),
            built without cost critics.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``), with a flat Box
            observation space.
        demonstrations: ``D_E``: a directory in imitation's format, a list of imitation
            ``Trajectory`` objects, or ``Transitions``. ``None``: the demonstrations
            shipped for the env's id (``tcl_sb3.demonstrations.load_demonstrations``).
        mirror_demonstrations: Add the mirror image of every demonstration to ``D_E``
            under the env's mirror symmetry
            (:func:`tcl_sb3.demonstrations.mirror_demonstrations`; TrayCarry's left-right
            mirror). Demonstrations of one direction teach a constraint about that
            direction only; their images are demonstrations of the mirrored tasks, so
            the constraint sees both. ``False``: ``D_E`` as given.
        task_feature_indices: The observation indices of the task features that span
            ``R_p``; ``None``: the env's ``task_feature_indices``.
        constraint_obs_indices: The observation indices ``r_c`` reads in the additive
            reward structure; ``None``: every index that is not a task feature (nothing
            about the constraint is assumed). Passing fewer (e.g. the env's
            ``constraint_feature_indices``, the features its true cost is defined on) is
            prior knowledge of where the constraint lies.
        reward_learning: The learned reward and its IRL step: a
            :class:`~tcl_sb3.tcl.config.RewardLearningConfig` or a mapping of its fields
            (``None``: the defaults).
        decomposition: The reward decomposition ``J_RD`` and its step: a
            :class:`~tcl_sb3.tcl.config.DecompositionConfig` or a mapping of its fields
            (``None``: the defaults).
        ent_coef: SAC's entropy coefficient ``alpha`` (``"auto_<init>"`` to learn it). The
            default starts at 0.1 rather than SAC's 1.0: the regularised learned reward is
            bounded (about ``[-1/(2 c_2), 1/(2 c_2)]``, much less with the gradient
            penalty), so an initial 1.0 would drown it in the entropy bonus for thousands
            of steps. It is also the temperature of the KL term of ``J_RD``.
        _init_setup_model: Whether to build the networks at construction.
        kwargs: SAC's other arguments (see :class:`~tcl_sb3.sac_lag.base.SACBase`), with
            its defaults. ``demonstration_ratio`` is the share of each SAC minibatch of the
            policy step drawn from ``D_E`` instead of the replay buffer, in ``[0, 1)`` (0:
            the agent's own rollouts only): the soft Bellman equation of ``Q`` on
            ``r_theta`` holds on any transition, so demonstration transitions are valid
            off-policy data; they show the critic the high-reward states early (RLPD's
            symmetric sampling). ``tau`` and ``gamma`` are also those of ``Q_p``;
            ``policy_kwargs``' ``n_cost_critics`` defaults to 0.

    Raises:
        ValueError: With no demonstrations and none shipped for the env, no task
            features, or an invalid hyperparameter (named in the message).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    reward_net: RewardNet
    task_reward_net: RewardNet
    residual_reward_net: MlpRewardNet | None
    task_critic: EnsembleCritic | ContinuousCritic
    task_critic_target: EnsembleCritic | ContinuousCritic
    reward_optimizer: th.optim.Optimizer
    decomposition_optimizer: th.optim.Optimizer

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        demonstrations: Demonstrations | None = None,
        *,
        mirror_demonstrations: bool = False,
        task_feature_indices: Sequence[int] | None = None,
        constraint_obs_indices: Sequence[int] | None = None,
        reward_learning: RewardLearningConfig | Mapping[str, Any] | None = None,
        decomposition: DecompositionConfig | Mapping[str, Any] | None = None,
        ent_coef: str | float = "auto_0.1",
        _init_setup_model: bool = True,
        **kwargs: Unpack[TargetNetworkKwargs],
    ) -> None:
        reward_config = as_config(RewardLearningConfig, reward_learning, "reward_learning")
        decomposition_config = as_config(DecompositionConfig, decomposition, "decomposition")
        if reward_config.structure == "residual" and constraint_obs_indices is not None:
            raise ValueError(
                "`constraint_obs_indices` are the inputs of r_c in the additive reward "
                "structure; the residual structure's r_c = r_theta - r_p reads the whole "
                "observation. Drop them or use RewardLearningConfig(structure='additive')."
            )
        if not isinstance(mirror_demonstrations, bool):
            raise ValueError(
                f"`mirror_demonstrations` must be True or False, got {mirror_demonstrations!r}."
            )
        indices = {
            name: None if value is None else check_int_sequence(name, value, minimum=0)
            for name, value in (
                ("task_feature_indices", task_feature_indices),
                ("constraint_obs_indices", constraint_obs_indices),
            )
        }
        # The id of the demonstrations shipped for the env, read before SB3 makes the env
        self._env_id: str | None = env_id_of(env)

        # No constraint is learned by RL here: no cost critics
        kwargs["policy_kwargs"] = {"n_cost_critics": 0, **(kwargs.get("policy_kwargs") or {})}
        super().__init__(
            policy,
            env,
            demonstrations=demonstrations,
            ent_coef=ent_coef,
            _init_setup_model=False,
            **kwargs,
        )
        self.mirror_demonstrations = mirror_demonstrations
        self.reward_learning = reward_config
        self.decomposition = decomposition_config
        # Resolved from the env by _setup_model where None
        self.task_feature_indices = indices["task_feature_indices"]
        self.constraint_obs_indices = indices["constraint_obs_indices"]
        self.task_feature_transform: FeatureTransform | None = reward_config.task_feature_transform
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
        config = self.reward_learning
        if self.task_feature_indices is None:
            self.task_feature_indices = env_features.task_feature_indices(self.env)
        if self.task_feature_transform is None:
            self.task_feature_transform = env_features.task_feature_transform(self.env)
        # r_p in R_p: a function of the task features only (Sec. problem formulation)
        self.task_reward_net = MlpRewardNet(
            obs_dim,
            act_dim,
            obs_indices=self.task_feature_indices,
            use_action=False,
            feature_transform=self.task_feature_transform,
            hidden_sizes=config.task_net_arch,
        ).to(self.device)
        additive = config.structure == "additive"
        if additive and self.constraint_obs_indices is None:
            self.constraint_obs_indices = env_features.constraint_inputs(
                obs_dim, self.task_feature_indices
            )
        # additive: r_c on task-agnostic inputs; residual: r_theta itself, one net
        learned = MlpRewardNet(
            obs_dim,
            act_dim,
            obs_indices=self.constraint_obs_indices if additive else None,
            use_action=config.inputs == "state_action",
            hidden_sizes=config.net_arch,
        ).to(self.device)
        # r_theta, the total reward of Eq. (j_irl): r_p + r_c (Eq. problem), or the one net
        # whose residual r_theta - r_p is r_c
        self.residual_reward_net = learned if additive else None
        self.reward_net = SumRewardNet(self.task_reward_net, learned) if additive else learned
        # Q_p(s, a): the task critic (full state and action), with a target copy
        self.task_critic = self._make_task_critic()
        self.task_critic_target = self._make_task_critic()
        self.task_critic_target.load_state_dict(self.task_critic.state_dict())
        self.task_critic_target.set_training_mode(False)

        # Adam with PyTorch's fused kernel (the per-tensor loop is CPU's default)
        self.reward_optimizer = FusedAdam(self.reward_net.parameters(), lr=config.lr)
        self.decomposition_optimizer = FusedAdam(
            [*self.task_critic.parameters(), *self.task_reward_net.parameters()],
            lr=self.decomposition.lr,
        )
        self._task_critic_target_pairs = parameter_pairs(self.task_critic, self.task_critic_target)

    def _make_task_critic(self) -> EnsembleCritic | ContinuousCritic:
        """``Q_p``: one head of the policy's critic class (and features extractor kind)."""
        kwargs: dict[str, Any] = {**self.policy.critic_kwargs, "n_critics": 1}
        if self.decomposition.task_critic_net_arch is not None:
            kwargs["net_arch"] = list(self.decomposition.task_critic_net_arch)
        kwargs = self.policy._update_features_extractor(kwargs, None)
        critic = self.policy.critic_class(**kwargs).to(self.device)
        assert isinstance(critic, EnsembleCritic | ContinuousCritic)
        return critic

    def _setup_demonstrations(self) -> None:
        """``D_E``: the given demonstrations, or the ones shipped for the env id."""
        if self.demonstrations is not None or self._demo_next_obs is None:
            if self.demonstrations is None:
                self.demonstrations = resolve_demonstrations(None, self._env_id, "TCL")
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

    # ------------------------------------------------------------------ training
    def learn(
        self: SelfTCL,
        total_timesteps: int | None = None,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str = "TCL",
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfTCL:
        """Train for ``total_timesteps`` env steps (SB3's ``learn``).

        Args:
            total_timesteps: Number of env steps (over all envs); ``None``:
                :data:`DEFAULT_LEARN_TIMESTEPS`, the main job's budget (``tcl demo``).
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
        if total_timesteps is None:
            total_timesteps = DEFAULT_LEARN_TIMESTEPS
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
        """One TCL iteration: policy step, then (at their intervals) reward and RD steps.

        Args:
            gradient_steps: SAC gradient steps of the policy step.
            batch_size: SAC minibatch size.
        """
        # 1. Policy step, inner min_pi of Eq. (j_irl): SAC on r_theta (see _rewards)
        super().train(gradient_steps, batch_size)
        self._tcl_train_calls += 1
        infos: list[dict[str, th.Tensor]] = []
        # 2. Reward step, outer max_r of Eq. (j_irl)
        if self._tcl_train_calls % self.reward_learning.update_interval == 0:
            infos.append(self.reward_step())
        # 3.+4. Reward decomposition (Sec. approx), Q held fixed
        if self._tcl_train_calls % self.decomposition.update_interval == 0:
            agent = self.replay_buffer.sample(
                self.decomposition.batch_size, env=self._vec_normalize_env
            )
            infos.append(self.decomposition_step(agent))
        if infos:  # logged by dump_logs: no host-device sync per step
            stats = {name: value for info in infos for name, value in info.items()}
            self._last_tcl_stats = (tuple(stats), th.stack(list(stats.values())))

    def reward_step(self) -> dict[str, th.Tensor]:
        """One Adam step of :meth:`irl_loss` on demonstration and agent transitions.

        Returns:
            Detached statistics (see :meth:`irl_loss`).
        """
        self.reward_net.train()
        batch_size = self.reward_learning.batch_size
        demo = self._demonstration_batch(batch_size)
        agent = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
        loss, info = self.irl_loss(
            demo.next_observations, demo.actions, agent.next_observations, agent.actions
        )
        self.reward_optimizer.zero_grad()
        loss.backward()
        self.reward_optimizer.step()
        return info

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
        config = self.reward_learning
        if config.l2_coef > 0.0:
            loss = loss + config.l2_coef * (
                reward_demo.square().mean() + reward_agent.square().mean()
            )
        if config.grad_penalty_coef > 0.0:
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
            loss = loss + config.grad_penalty_coef * penalty.mean()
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
            return self.actor_q_value(obs, actions)

    def energy_kl(self, obs: th.Tensor, temperature: th.Tensor) -> th.Tensor:
        """``KL(exp(Q_p(s,.)/T)/Z_p || exp(Q(s,.)/T)/Z)``, Eq. (approx), batch mean.

        Estimated on ``decomposition.uniform_samples`` uniform and
        ``decomposition.policy_samples`` policy actions per state
        (:mod:`tcl_sb3.tcl.energy_kl`). ``Q`` (:meth:`_q_total`) is fixed; the gradient
        reaches ``Q_p``.

        Args:
            obs: States ``s`` (agent data), ``(batch, obs_dim)``.
            temperature: ``T`` (SAC's current ``alpha`` in the decomposition step).

        Returns:
            The scalar KL estimate.
        """
        assert isinstance(self.action_space, spaces.Box)
        flat_obs, flat_actions, log_proposal = proposal_samples(
            self.actor,
            obs,
            self.decomposition.uniform_samples,
            self.decomposition.policy_samples,
            int(self.action_space.shape[0]),
        )
        shape = log_proposal.shape
        logits = (self._q_total(flat_obs, flat_actions) / temperature).reshape(shape)
        logits_p = (self.task_critic(flat_obs, flat_actions)[0] / temperature).reshape(shape)
        return sampled_kl(logits_p, logits, log_proposal)

    def decomposition_loss(
        self, replay_data: CostReplayBufferSamples
    ) -> tuple[th.Tensor, dict[str, th.Tensor]]:
        """``J_RD`` of Sec. "Approximation of TCL" on a batch of agent transitions.

        ``kl_coef * KL(pi_p || pi) + bellman_coef * ||Q_p(s,a) - (r_p(s',a) + gamma V_p(s'))||^2``
        (the paper's ``alpha`` is ``bellman_coef``) with
        ``V_p(s') = E_{a'~pi}[Q_p^target(s', a') - alpha log pi(a'|s')]``, the soft value
        under the total policy ``pi``: the paper's ``V_p = E_pi[Q_p]`` with SAC's entropy
        term, so that ``r_p = r`` gives ``Q_p = Q`` (SAC's ``Q`` is soft) and a zero KL.
        ``r_p`` keeps its gradient through the Bellman target: the condition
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
        config = self.decomposition
        ent_coef = self._ent_coef()
        # r_p(s', a) in R_p: the task reward on the task features of the step's result
        task_rewards = self.task_reward_net(next_obs, actions).reshape(-1, 1)
        # V_p(s') = E_{a' ~ pi}[Q_p(s', a') - alpha log pi(a'|s')], "assuming the total
        # policy pi" (Sec. approx), from the target copy of Q_p
        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(next_obs)
            next_value = self.task_critic_target(next_obs, next_actions)[0]
            next_value = next_value - ent_coef * next_log_prob.reshape(-1, 1)
        # Bellman equation of Q_p: Q_p(s, a) := r_p(s, a) + gamma V_p(s')
        target = task_rewards + (1.0 - dones) * self.gamma * next_value
        bellman = (self.task_critic(obs, actions)[0] - target).square().mean()
        # Eq. (approx): KL between the energy-based policies exp(Q_p/alpha) and exp(Q/alpha)
        if config.kl_coef > 0.0:
            kl = self.energy_kl(obs, ent_coef)
        else:
            kl = th.zeros((), device=obs.device)
        # Approximated J_RD = KL + alpha * ||Q_p - (r_p + gamma V_p)||^2 (alpha = 1 there)
        loss = config.kl_coef * kl + config.bellman_coef * bellman
        return loss, {
            "rd_loss": loss.detach(),
            "kl": kl.detach(),
            "bellman_residual": bellman.detach(),
            "task_reward_mean": task_rewards.detach().mean(),
        }

    def decomposition_step(self, replay_data: CostReplayBufferSamples) -> dict[str, th.Tensor]:
        """One gradient step of :meth:`decomposition_loss`, then the ``Q_p`` target update.

        Args:
            replay_data: Agent transitions.

        Returns:
            Detached statistics.
        """
        self.task_reward_net.train()
        self.task_critic.set_training_mode(True)
        loss, info = self.decomposition_loss(replay_data)
        self.decomposition_optimizer.zero_grad()
        loss.backward()
        th.nn.utils.clip_grad_norm_(
            [p for group in self.decomposition_optimizer.param_groups for p in group["params"]],
            DECOMPOSITION_MAX_GRAD_NORM,
        )
        self.decomposition_optimizer.step()
        polyak_update_pairs(self._task_critic_target_pairs, self.tau)
        return info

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
        terms: dict[str, tuple[float, RewardNet]]
        if self.residual_reward_net is not None:
            terms = {"residual_reward": (-1.0, self._snapshot(self.residual_reward_net))}
            formula = f"-r_c on {where} (additive structure)"
        else:  # c = r_p - r, the terms of LearnedConstraint.from_decomposition
            terms = {
                "task_reward": (1.0, self._snapshot(self.task_reward_net)),
                "reward": (-1.0, self._snapshot(self.reward_net)),
            }
            formula = f"r_p - r on {where}"
        constraint = LearnedConstraint(
            terms,
            threshold=0.0,
            action_low=self.action_space.low,
            action_high=self.action_space.high,
            description=(
                f"TCL constraint c = {formula}; threshold = max of c over the demonstrations"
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
            "reward_net",
            "task_reward_net",
            "residual_reward_net",
            "task_critic",
            "task_critic_target",
            "reward_optimizer",
            "decomposition_optimizer",
            "_task_critic_target_pairs",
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
            "decomposition_optimizer",
        ], saved_pytorch_variables


__all__ = [
    "DECOMPOSITION_MAX_GRAD_NORM",
    "DEFAULT_LEARN_TIMESTEPS",
    "TCL",
    "DecompositionConfig",
    "RewardLearningConfig",
]
