"""SACLag on a learned cost: the forward step that ICRL and ICL-Soft alternate with.

Both baselines are "forward constrained RL with the true task reward and the current
constraint" interleaved with "update the constraint from the demonstrations and the
agent's samples". :class:`LearnedCostSACLag` is that loop on SACLag's pieces:

* the reward is the env's (the ground-truth task reward: these methods are given it);
* the cost is the learned ``c_theta(s', a)``: :class:`LearnedCostVecEnvWrapper` puts its
  current value in ``info["cost"]`` at collection time (so that SACLag's measured
  constraint value and its multiplier update read it; the env's own cost moves to
  ``info["true_cost"]`` and is never used for training), and the ``_costs`` hook
  recomputes it with the current net for the cost critics (the replay buffer's stored
  costs go stale as the net changes);
* every ``constraint_update_interval`` :meth:`~LearnedCostSACLag.train` calls, the
  subclass's :meth:`~LearnedCostSACLag.constraint_step` updates the net.

The constraint net is an :class:`~tcl_sb3.common.reward_nets.MlpRewardNet` whose output is a
logit; each subclass says how the cost reads it (:meth:`~LearnedCostSACLag.learned_cost`)
and how the learned constraint is stored (:meth:`~LearnedCostSACLag._constraint_terms`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from typing import ClassVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvObs, VecEnvStepReturn
from typing_extensions import Unpack

import tcl_gym  # noqa: F401  (registers the TCL/ env ids)
from tcl_sb3.baselines.common.demonstrations import (
    demonstration_arrays,
)
from tcl_sb3.common.checks import (
    check_choice,
    check_finite,
    check_int_sequence,
    check_optional_positive_ints,
    check_positive,
    check_positive_ints,
)
from tcl_sb3.common.constraint import LearnedConstraint
from tcl_sb3.common.costs import COST_KEY, TRUE_COST_KEY
from tcl_sb3.common.envs import env_id_of
from tcl_sb3.common.reward_nets import ACTIVATIONS, NET_INPUTS, MlpRewardNet, NetInputs, RewardNet
from tcl_sb3.demonstrations import Demonstrations, resolve_demonstrations
from tcl_sb3.sac_lag import CostReplayBufferSamples, SACLagPolicy
from tcl_sb3.sac_lag.arguments import TargetNetworkKwargs
from tcl_sb3.sac_lag.lagrangian import ConstraintSettingsKwargs
from tcl_sb3.sac_lag.sac_lag import SACLag

ConstraintInputs = NetInputs
CONSTRAINT_INPUTS: tuple[ConstraintInputs, ...] = NET_INPUTS


class ForwardStepKwargs(ConstraintSettingsKwargs, TargetNetworkKwargs, total=False):
    """SACLag's arguments that the forward step passes on with SACLag's defaults.

    All but ``cost_limit`` (each method's own), ``demonstrations`` (here ``D_E``, not
    SACLag's prior minibatch data) and ``_init_setup_model``.
    """

    ent_coef: str | float


class LearnedCostKwargs(ForwardStepKwargs, total=False):
    """The arguments of :class:`LearnedCostSACLag` that ICRL and ICL-Soft take with its defaults.

    The constraint net's (documented on :class:`LearnedCostSACLag`) and SACLag's
    (:class:`ForwardStepKwargs`); ``cost_limit`` and ``constraint_agent_window`` have a
    default of each method's own.
    """

    constraint_inputs: ConstraintInputs
    constraint_obs_indices: Sequence[int] | None
    constraint_net_arch: Sequence[int]
    constraint_activation: str
    constraint_lr: float
    constraint_update_interval: int
    constraint_gradient_steps: int
    constraint_batch_size: int
    _init_setup_model: bool


class LearnedCostVecEnvWrapper(VecEnvWrapper):
    """Put a learned cost ``c(s', a)`` in ``info["cost"]``; the env's own goes to ``"true_cost"``.

    The forward step's CMDP: the same reward, the learned cost. ``s'`` is the observation
    returned by the step (the terminal observation at an episode's end, not the reset
    one) and ``a`` the env action.

    Args:
        venv: The vectorised env.
        cost_fn: ``cost_fn(next_obs, env_actions) -> costs`` on batches of ``num_envs``.
    """

    def __init__(
        self, venv: VecEnv, cost_fn: Callable[[np.ndarray, np.ndarray], np.ndarray]
    ) -> None:
        super().__init__(venv)
        self.cost_fn = cost_fn
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        """Reset every env."""
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        """Send the actions (kept to evaluate the cost)."""
        self._actions = np.array(actions, copy=True)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        """The env's step with ``info["cost"]`` replaced by the learned cost."""
        obs, rewards, dones, infos = self.venv.step_wait()
        assert self._actions is not None, "step_wait() without step_async()"
        next_obs = np.array(obs, copy=True)
        for i, done in enumerate(dones):
            if done and "terminal_observation" in infos[i]:
                next_obs[i] = infos[i]["terminal_observation"]
        costs = np.asarray(self.cost_fn(next_obs, self._actions), dtype=np.float64).reshape(-1)
        self._actions = None
        new_infos = []
        for info, cost in zip(infos, costs, strict=True):
            info = dict(info)
            if COST_KEY in info:
                info[TRUE_COST_KEY] = info.pop(COST_KEY)
            info[COST_KEY] = float(cost)
            new_infos.append(info)
        return obs, rewards, dones, new_infos


class LearnedCostSACLag(SACLag):
    """SACLag with the env's reward and a learned cost, updated from demonstrations.

    The base class of :class:`~tcl_sb3.baselines.icrl.ICRL` and
    :class:`~tcl_sb3.baselines.icl_soft.ICLSoft` (see the module docstring). Subclasses
    implement :meth:`learned_cost`, :meth:`constraint_step` and :meth:`_constraint_terms`.

    Args:
        policy: The policy model (``"MlpPolicy"`` or a :class:`SACLagPolicy` subclass).
        env: The env (a Gymnasium env, its id, or a ``VecEnv``), with a flat Box
            observation space; its reward is the task reward the method is given.
        demonstrations: ``D_E``: a directory in imitation's format, a list of imitation
            ``Trajectory`` objects, or ``Transitions``. ``None``: the demonstrations
            shipped for the env's id.
        cost_limit: The forward step's constraint limit (see SACLag's ``cost_limit``).
        constraint_inputs: ``"state_action"`` (``c(s', a)``) or ``"state"`` (``c(s')``).
        constraint_obs_indices: The observation components the constraint net reads
            (``None``: all).
        constraint_net_arch: Hidden layers of the constraint net.
        constraint_activation: Its activation (a name of
            :data:`tcl_sb3.common.reward_nets.ACTIVATIONS`).
        constraint_lr: Adam learning rate of the constraint net.
        constraint_update_interval: Update the constraint every this many :meth:`train`
            calls (env steps with ``train_freq=1`` and one env).
        constraint_gradient_steps: Gradient steps of one constraint update.
        constraint_batch_size: Demonstration and agent transitions per gradient step (each).
        constraint_agent_window: Agent transitions are drawn from the last this many steps
            (per env) of the replay buffer; ``None``: the whole buffer.
        _init_setup_model: Whether to build the networks at construction.
        **saclag_kwargs: Further :class:`~tcl_sb3.sac_lag.SACLag` arguments
            (:class:`ForwardStepKwargs`: ``learning_rate``, ``buffer_size``,
            ``learning_starts``, ``batch_size``, ``cost_limit_type``, ``lagrange_lr``,
            ``policy_kwargs``, ``seed``, ``verbose``, ``device``, ...), with SACLag's
            defaults.

    Raises:
        ValueError: With no demonstrations and none shipped for the env, a ``VecNormalize``
            env, or an invalid hyperparameter.
    """

    #: The method's name, for messages and descriptions.
    method_name: ClassVar[str] = "LearnedCostSACLag"
    default_tb_log_name: ClassVar[str] = method_name
    constraint_net: MlpRewardNet
    constraint_optimizer: th.optim.Optimizer

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        demonstrations: Demonstrations | None = None,
        *,
        cost_limit: float,
        constraint_inputs: ConstraintInputs = "state_action",
        constraint_obs_indices: Sequence[int] | None = None,
        constraint_net_arch: Sequence[int] = (64, 64),
        constraint_activation: str = "relu",
        constraint_lr: float = 3e-4,
        constraint_update_interval: int = 1000,
        constraint_gradient_steps: int = 10,
        constraint_batch_size: int = 256,
        constraint_agent_window: int | None = None,
        _init_setup_model: bool = True,
        **saclag_kwargs: Unpack[ForwardStepKwargs],
    ) -> None:
        if cost_limit is None:
            raise ValueError(
                f"{self.method_name} trains a constrained policy: `cost_limit` must be a number."
            )
        check_choice("constraint_inputs", constraint_inputs, CONSTRAINT_INPUTS)
        check_choice("constraint_activation", constraint_activation, sorted(ACTIVATIONS))
        check_finite(cost_limit=cost_limit)
        check_positive_ints(
            constraint_update_interval=constraint_update_interval,
            constraint_gradient_steps=constraint_gradient_steps,
            constraint_batch_size=constraint_batch_size,
        )
        check_optional_positive_ints(constraint_agent_window=constraint_agent_window)
        check_positive(constraint_lr=constraint_lr)
        obs_indices = (
            None
            if constraint_obs_indices is None
            else check_int_sequence("constraint_obs_indices", constraint_obs_indices, minimum=0)
        )
        net_arch = check_int_sequence("constraint_net_arch", constraint_net_arch, minimum=1)
        # The id of the demonstrations shipped for the env, read before SB3 makes the env
        self._env_id: str | None = env_id_of(env)
        super().__init__(
            policy, env, cost_limit=cost_limit, _init_setup_model=False, **saclag_kwargs
        )
        # D_E (not SACLag's `demonstrations`, which are prior minibatch data): read by
        # _setup_model, then dropped for the arrays
        self.expert_demonstrations = demonstrations
        self.constraint_inputs: ConstraintInputs = constraint_inputs
        self.constraint_obs_indices = obs_indices
        self.constraint_net_arch = net_arch
        self.constraint_activation = constraint_activation
        self.constraint_lr = float(constraint_lr)
        self.constraint_update_interval = int(constraint_update_interval)
        self.constraint_gradient_steps = int(constraint_gradient_steps)
        self.constraint_batch_size = int(constraint_batch_size)
        self.constraint_agent_window = constraint_agent_window
        # D_E as arrays (saved with the model): next observations and normalised actions
        self._expert_next_obs: np.ndarray | None = None
        self._expert_actions: np.ndarray | None = None
        self._constraint_train_calls = 0
        self._n_constraint_updates = 0
        self._last_constraint_stats: dict[str, float] | None = None
        self.env = self._wrap_learned_cost(self.env)

        if _init_setup_model:
            self._setup_model()

    # ------------------------------------------------------------------ setup
    def _setup_model(self) -> None:
        super()._setup_model()
        assert isinstance(self.observation_space, spaces.Box)
        assert isinstance(self.action_space, spaces.Box), "SAC needs a Box action space"
        if self.expert_demonstrations is not None or self._expert_next_obs is None:
            demos = demonstration_arrays(
                resolve_demonstrations(self.expert_demonstrations, self._env_id, self.method_name),
                self.observation_space,
                self.action_space,
            )
            self._expert_next_obs = demos.next_obs
            self._expert_actions = demos.normalized_actions(self.action_space)
            # Keep only the arrays (what the model saves); the argument may be large
            self.expert_demonstrations = None
        assert self._expert_next_obs is not None and self._expert_actions is not None
        self._expert_tensors = (
            th.as_tensor(np.array(self._expert_next_obs), device=self.device),
            th.as_tensor(np.array(self._expert_actions), device=self.device),
        )
        self.constraint_net = MlpRewardNet(
            int(self.observation_space.shape[0]),
            int(self.action_space.shape[0]),
            obs_indices=self.constraint_obs_indices,
            use_action=self.constraint_inputs == "state_action",
            hidden_sizes=self.constraint_net_arch,
            activation=self.constraint_activation,
        ).to(self.device)
        self.constraint_optimizer = th.optim.Adam(
            self.constraint_net.parameters(), lr=self.constraint_lr
        )

    def _wrap_learned_cost(self, env: VecEnv | None) -> VecEnv | None:
        if env is None or isinstance(env, LearnedCostVecEnvWrapper):
            return env
        return LearnedCostVecEnvWrapper(env, self._learned_cost_numpy)

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        """Set the env (SB3's ``set_env``); its cost becomes the learned one.

        Args:
            env: The new env.
            force_reset: Reset it before the next training (SB3's default).
        """
        super().set_env(env, force_reset)
        self.env = self._wrap_learned_cost(self.env)

    # ------------------------------------------------------------------ the learned cost
    def learned_cost(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The learned cost ``c_theta(s', a)`` on tensors, differentiable (subclass).

        Args:
            obs: Observations after the step, ``(batch, obs_dim)``.
            actions: Normalised actions, ``(batch, act_dim)``.

        Returns:
            Costs, shape ``(batch,)``.
        """
        raise NotImplementedError

    def _constraint_terms(
        self, net: MlpRewardNet
    ) -> tuple[dict[str, tuple[float, RewardNet]], float]:
        """The stored constraint's terms and offset, from a snapshot of the net (subclass)."""
        raise NotImplementedError

    def constraint_step(self) -> dict[str, float]:
        """One update of the constraint net (subclass); returns statistics to log."""
        raise NotImplementedError

    def _learned_cost_numpy(self, next_obs: np.ndarray, env_actions: np.ndarray) -> np.ndarray:
        """The current learned cost of a vectorised step (for the env wrapper)."""
        assert isinstance(self.action_space, spaces.Box)
        actions = np.clip(
            np.asarray(env_actions, dtype=np.float32), self.action_space.low, self.action_space.high
        )
        normalised = self.policy.scale_action(actions)
        with th.no_grad():
            costs = self.learned_cost(
                th.as_tensor(np.asarray(next_obs, dtype=np.float32), device=self.device),
                th.as_tensor(np.asarray(normalised, dtype=np.float32), device=self.device),
            )
        return costs.cpu().numpy().astype(np.float64)

    def _costs(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
        """The current learned cost ``c_theta(s', a)`` the cost critics learn (hook).

        Recomputed on every batch: the costs stored at collection time were those of an
        older constraint net.

        Args:
            replay_data: The minibatch.

        Returns:
            Costs, shape ``(batch, 1)``, without gradient.
        """
        with th.no_grad():
            return self.learned_cost(replay_data.next_observations, replay_data.actions).reshape(
                -1, 1
            )

    # ------------------------------------------------------------------ training
    def _setup_learn(
        self,
        total_timesteps: int,
        callback: MaybeCallback = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, BaseCallback]:
        """SB3's set-up of ``learn`` (the tensorboard run is named :attr:`method_name`).

        Raises:
            ValueError: If the env is wrapped in ``VecNormalize`` (the demonstrations
                would not be normalised like the agent's observations).
        """
        if self._vec_normalize_env is not None:
            raise ValueError(
                f"{self.method_name} does not support VecNormalize: the demonstrations' "
                "observations are not normalised like the agent's. Train on the raw env."
            )
        return super()._setup_learn(
            total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar
        )

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """The forward step (SACLag's updates), then, at its interval, a constraint update.

        Args:
            gradient_steps: SAC gradient steps.
            batch_size: SAC minibatch size.
        """
        # Forward step: constrained RL with the true reward and the current learned cost
        super().train(gradient_steps, batch_size)
        self._constraint_train_calls += 1
        if self._constraint_train_calls % self.constraint_update_interval == 0:
            self.constraint_net.train()
            self._last_constraint_stats = self.constraint_step()
            self.constraint_net.eval()
            self._n_constraint_updates += 1

    def _sample_expert(self, batch_size: int) -> tuple[th.Tensor, th.Tensor]:
        """A uniform minibatch of ``D_E``: next observations and normalised actions."""
        obs, actions = self._expert_tensors
        # The global numpy RNG, as SB3's buffers (seeded by set_random_seed)
        index = th.as_tensor(
            np.random.randint(0, len(obs), size=batch_size),  # noqa: NPY002
            device=obs.device,
        )
        return obs[index], actions[index]

    def _sample_agent_batch(self, batch_size: int) -> CostReplayBufferSamples:
        """Agent transitions: the last ``constraint_agent_window`` steps, or the whole buffer."""
        if self.constraint_agent_window is None:
            return self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
        buffer = self.replay_buffer
        stored = buffer.buffer_size if buffer.full else buffer.pos
        window = max(1, min(self.constraint_agent_window, stored))
        offsets = np.random.randint(0, window, size=batch_size)  # noqa: NPY002
        indices = (buffer.pos - 1 - offsets) % buffer.buffer_size
        return buffer._get_samples(indices, env=self._vec_normalize_env)

    def _optimize_constraint(self, loss: th.Tensor) -> None:
        self.constraint_optimizer.zero_grad()
        loss.backward()
        self.constraint_optimizer.step()

    def dump_logs(self) -> None:
        """Record the last constraint-update statistics (``train/<name>``), then SACLag's."""
        if self._last_constraint_stats is not None:
            for name, value in self._last_constraint_stats.items():
                self.logger.record(f"train/{name}", value)
            self.logger.record("train/n_constraint_updates", self._n_constraint_updates)
        super().dump_logs()

    # ------------------------------------------------------------------ results
    @property
    def constraint(self) -> LearnedConstraint:
        """The learned constraint (a snapshot, on the CPU), with the paper's threshold.

        ``xi = max_{(s,a) in D_E} c(s, a)`` (Sec. "Generalization of Learned
        Constraints"), the rule the transfer step uses for every method.
        """
        assert isinstance(self.action_space, spaces.Box)
        net = copy.deepcopy(self.constraint_net).cpu().eval()
        terms, offset = self._constraint_terms(net)
        constraint = LearnedConstraint(
            terms,
            threshold=0.0,
            offset=offset,
            action_low=self.action_space.low,
            action_high=self.action_space.high,
            description=(
                f"{self.method_name} constraint on {self._env_id or 'an env'} after "
                f"{self.num_timesteps} steps; threshold = max of c over the demonstrations"
            ),
        )
        assert self._expert_next_obs is not None and self._expert_actions is not None
        with th.no_grad():
            costs = constraint(th.tensor(self._expert_next_obs), th.tensor(self._expert_actions))
        xi = float(costs.max())
        if not math.isfinite(xi):
            raise ValueError(f"The learned cost is not finite on the demonstrations (max {xi}).")
        constraint.threshold = xi
        return constraint

    # ------------------------------------------------------------------ persistence
    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "expert_demonstrations",
            "constraint_net",
            "constraint_optimizer",
            "_expert_tensors",
            "_last_constraint_stats",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, saved_pytorch_variables = super()._get_torch_save_params()
        return [*state_dicts, "constraint_net", "constraint_optimizer"], saved_pytorch_variables


__all__ = [
    "CONSTRAINT_INPUTS",
    "ConstraintInputs",
    "ForwardStepKwargs",
    "LearnedCostKwargs",
    "LearnedCostSACLag",
    "LearnedCostVecEnvWrapper",
]
