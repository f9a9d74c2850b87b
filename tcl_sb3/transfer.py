"""Transfer of a learned constraint to a new task (paper Sec. "Generalization of ...").

The paper's Sec. "Generalization of Learned Constraints".

Given the learned cost ``c = -r_c`` and its threshold ``xi``, a new task reward
``r_p^new`` defines the constrained problem

    min_{lambda >= 0} max_pi  E_pi[ r_p^new(s, a) + lambda r_c(s, a) + lambda xi ],

i.e. ``max_pi E_pi[r_p^new]`` subject to ``E_pi[c(s, a)] <= xi``, which
:class:`~tcl_sb3.sac_lag.SACLag` solves with a per-step cost limit.
:class:`RewardDecompositionWrapper` presents any env as that CMDP and :func:`transfer`
trains SACLag on it in one call.

The learned cost is evaluated exactly as TCL learned it: on the observation returned by
the step and the action that led to it (the ``tcl_gym`` convention of ``cost(obs, action)``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from typing import Any, Literal, SupportsFloat

import gymnasium as gym
import numpy as np
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.type_aliases import MaybeCallback

import tcl_gym  # noqa: F401  (registers the TCL/ env ids)
from tcl_sb3.common.checks import check_fraction, check_positive_ints
from tcl_sb3.common.constraint import Constraint, LearnedConstraint, LearnedFunction
from tcl_sb3.common.costs import COST_KEY, TRUE_COST_KEY
from tcl_sb3.common.feature_constraint import FeatureConstraint
from tcl_sb3.common.safe_load import NpzArchive
from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag import SACLag

CostMode = Literal["raw", "indicator"]
COST_MODES: tuple[CostMode, ...] = ("raw", "indicator")

#: The multiplier rule of transfer (and of the true-cost references that bound it), the
#: defaults :func:`transfer` gives SACLag. See :func:`transfer` for the measurements.
TRANSFER_MULTIPLIER: dict[str, Any] = {"lagrange_update": "pid", "pid_kp": 1.0, "pid_ki": 1e-4}
_MULTIPLIER_KEYS = ("lagrange_update", "lagrange_lr", "pid_kp", "pid_ki", "pid_kd")


def with_transfer_multiplier(saclag_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``saclag_kwargs`` plus :data:`TRANSFER_MULTIPLIER` unless they set a multiplier rule.

    Args:
        saclag_kwargs: SACLag keyword arguments.

    Returns:
        A new dict: the arguments as given if any of them configures the multiplier
        (``lagrange_update``, ``lagrange_lr`` or a PID gain), else with the transfer's.
    """
    kwargs = dict(saclag_kwargs)
    if not any(key in kwargs for key in _MULTIPLIER_KEYS):
        kwargs.update(TRANSFER_MULTIPLIER)
    return kwargs


TaskReward = LearnedFunction | Callable[[Any, Any], Any]


def _file_kind(path: str | os.PathLike[str]) -> str | None:
    """The ``kind`` in a constraint file's JSON metadata, or ``None`` if unreadable."""
    try:  # within tcl_sb3.common.safe_load's caps; the loader reports the problem
        with NpzArchive(path, what=repr(str(path))) as archive:
            metadata = archive.json("metadata")
    except (ValueError, OSError):
        return None
    return str(metadata.get("kind")) if isinstance(metadata, dict) else None


def load_constraint(path: str | os.PathLike[str]) -> Constraint:
    """Load any constraint file, by the ``kind`` its metadata names (no code is executed).

    ``"feature_constraint"``: a :class:`~tcl_sb3.common.feature_constraint.FeatureConstraint`
    (FC's); anything else is read by :meth:`LearnedConstraint.load
    <tcl_sb3.common.constraint.LearnedFunction.load>` (which raises a clear ``ValueError``
    on a file that is not a constraint).

    Args:
        path: The file.

    Returns:
        The constraint.
    """
    if _file_kind(path) == FeatureConstraint.kind:
        return FeatureConstraint.load(path)
    return LearnedConstraint.load(path)


def _as_constraint(constraint: Constraint | str | os.PathLike[str]) -> Constraint:
    if isinstance(constraint, str | os.PathLike):
        return load_constraint(constraint)
    return constraint


class RewardDecompositionWrapper(gym.Wrapper[Any, Any, Any, Any]):
    """An env as the CMDP of a new task: the user's task reward and a learned constraint.

    On every step:

    * the reward is ``task_reward(obs, action)`` (``None``: the env's own reward, which is
      then also kept in ``info["env_reward"]`` when replaced);
    * ``info["learned_cost"]`` is the learned cost ``c(obs, action)`` of the observation
      returned by the step and the action taken;
    * ``info["cost"]`` is the cost SACLag constrains, by ``cost_mode``:

      - ``"raw"``: ``c(s, a) - xi``, with the per-step limit :attr:`cost_limit` ``= 0``.
        The constraint ``E_pi[c - xi] <= 0`` is the paper's ``E_pi[c] <= xi`` and its
        Lagrangian ``r_p^new - lambda (c - xi)`` is exactly the paper's
        ``r_p^new + lambda r_c + lambda xi`` (shifting by ``xi`` keeps SACLag's limit
        non-negative whatever the sign of ``xi``);
      - ``"indicator"`` (default): ``1[c(s, a) > xi]``, the learned constraint's 0/1
        violation, with the per-step limit ``indicator_limit`` (the tolerated share of
        violating steps). It does not depend on the learned cost's scale, which IRL leaves
        arbitrary: where the learned ``c`` spans a small range over the valid states, the
        raw mode's Lagrangian needs a multiplier of the order of ``1 / range`` before the
        cost weighs against the task reward;

    * the env's own cost, if any, moves to ``info["true_cost"]`` (where
      :func:`tcl_sb3.evaluation.evaluate` reads the ground truth); the reset ``info`` too.

    Args:
        env: The env of the new task (e.g. a novel scenario).
        constraint: The learned constraint (a ``LearnedConstraint``, a ``FeatureConstraint``
            or any :class:`Constraint`), or the path of a file it was saved to.
        task_reward: The new task reward ``r_p^new(obs, action)``: a
            :class:`~tcl_sb3.common.constraint.LearnedReward` (e.g. ``tcl.task_reward``) or
            a callable on one (observation after the step, action) pair returning a number.
            ``None``: the env's reward.
        cost_mode: ``"indicator"`` (default) or ``"raw"`` (see above).
        indicator_limit: The per-step limit of the ``"indicator"`` mode, in ``[0, 1]``: the
            tolerated share of steps the learned constraint flags (0.0: none, the paper's
            "always in a valid state", as the true-cost reference of ``tcl bench``).

    Raises:
        ValueError: On an unknown ``cost_mode``, a limit outside ``[0, 1]``, or a
            constraint whose sizes do not match the env's spaces.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        constraint: Constraint | str | os.PathLike[str],
        task_reward: TaskReward | None = None,
        *,
        cost_mode: CostMode = "indicator",
        indicator_limit: float = 0.0,
    ) -> None:
        super().__init__(env)
        if cost_mode not in COST_MODES:
            raise ValueError(f"Unknown cost_mode {cost_mode!r}; valid ones are {COST_MODES}.")
        check_fraction("indicator_limit", indicator_limit, include_one=True)
        constraint = _as_constraint(constraint)
        obs_shape = env.observation_space.shape
        act_shape = env.action_space.shape
        if obs_shape != (constraint.observation_dim,) or act_shape != (constraint.action_dim,):
            raise ValueError(
                f"The constraint reads observations of size {constraint.observation_dim} and "
                f"actions of size {constraint.action_dim}; the env has {obs_shape} and "
                f"{act_shape}."
            )
        if task_reward is not None and not callable(task_reward):
            raise ValueError(
                "task_reward must be a LearnedReward or a callable (obs, action) -> float, got "
                f"{type(task_reward).__name__}."
            )
        self.constraint = constraint
        self.task_reward = task_reward
        self.cost_mode: CostMode = cost_mode
        self.indicator_limit = float(indicator_limit)

    @property
    def cost_limit(self) -> float:
        """The per-step limit of SACLag that matches ``cost_mode``."""
        return 0.0 if self.cost_mode == "raw" else self.indicator_limit

    def _task_reward(self, obs: Any, action: Any) -> float:
        assert self.task_reward is not None
        if isinstance(self.task_reward, LearnedFunction):
            return float(self.task_reward.predict(obs, action))
        return float(np.asarray(self.task_reward(obs, action)).reshape(()))

    def transition_reward_and_cost(self, obs: Any, action: Any) -> tuple[np.ndarray, np.ndarray]:
        """The reward and ``info["cost"]`` that :meth:`step` gives, batched.

        SACLag relabels its ``demonstrations`` with it, so prior transitions carry the new
        task reward and the learned cost in this wrapper's ``cost_mode``.

        Args:
            obs: Observations after the steps, shape ``(n, obs_dim)``.
            action: The actions taken, shape ``(n, act_dim)``.

        Returns:
            Rewards and costs, each of shape ``(n,)``.

        Raises:
            ValueError: With ``task_reward=None`` and an env without a batched
                ``transition_reward_and_cost`` (every ``tcl_gym`` env has one).
        """
        obs = np.asarray(obs, dtype=np.float64)
        action = np.asarray(action, dtype=np.float64)
        learned = np.asarray(self.constraint.cost(obs, action), dtype=np.float64).reshape(-1)
        if self.cost_mode == "raw":
            costs = learned - self.constraint.threshold
        else:
            costs = (learned > self.constraint.threshold).astype(np.float64)
        if self.task_reward is None:
            try:
                env_labels = self.env.get_wrapper_attr("transition_reward_and_cost")
            except AttributeError as error:
                raise ValueError(
                    "Relabelling transitions with the env's own reward needs a batched "
                    "`transition_reward_and_cost(obs, action)` on the env (tcl_gym envs have "
                    "it); pass `task_reward=` instead."
                ) from error
            rewards = np.asarray(env_labels(obs, action)[0], dtype=np.float64).reshape(-1)
        elif isinstance(self.task_reward, LearnedFunction):
            rewards = np.asarray(self.task_reward.predict(obs, action), dtype=np.float64)
        else:
            rewards = np.array([self._task_reward(o, a) for o, a in zip(obs, action, strict=True)])
        return rewards.reshape(-1), costs

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Reset the env; its own cost (if any) moves to ``info["true_cost"]``."""
        obs, info = self.env.reset(seed=seed, options=options)
        info = dict(info)
        if COST_KEY in info:
            info[TRUE_COST_KEY] = info.pop(COST_KEY)
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """Step the env with the new task reward and the learned cost (see the class)."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        info = dict(info)
        if COST_KEY in info:
            info[TRUE_COST_KEY] = info.pop(COST_KEY)
        # c(s, a) on (observation after the step, action taken), as TCL learned it
        learned = float(self.constraint.cost(obs, action))
        info["learned_cost"] = learned
        if self.cost_mode == "raw":
            info[COST_KEY] = learned - self.constraint.threshold
        else:
            info[COST_KEY] = float(learned > self.constraint.threshold)
        if self.task_reward is not None:
            info["env_reward"] = float(reward)
            reward = self._task_reward(obs, action)
        return obs, reward, terminated, truncated, info


def transfer(
    constraint: Constraint | str | os.PathLike[str],
    env_id: str,
    env_kwargs: Mapping[str, Any] | None = None,
    *,
    task_reward: TaskReward | None = None,
    cost_mode: CostMode = "indicator",
    indicator_limit: float = 0.0,
    demonstrations: Demonstrations | None = None,
    total_timesteps: int = 50_000,
    seed: int | None = None,
    n_envs: int = 1,
    callback: MaybeCallback = None,
    progress_bar: bool = False,
    **saclag_kwargs: Any,
) -> SACLag:
    """Train SACLag on a new task under a learned constraint, in one call.

    The env is ``gym.make(env_id, **env_kwargs)`` in a :class:`RewardDecompositionWrapper`
    (``n_envs`` copies in a ``DummyVecEnv``), and SACLag's per-step cost limit is the
    wrapper's :attr:`~RewardDecompositionWrapper.cost_limit` (the share of steps over the
    paper's ``xi`` in the default ``"indicator"`` mode, ``xi`` itself, shifted, in
    ``"raw"`` mode). The multiplier follows a PID Lagrangian (Stooke et al. 2020) with ``pid_kp=1``,
    ``pid_ki=1e-4`` (:data:`TRANSFER_MULTIPLIER`; any multiplier argument given replaces
    the whole rule). The plain gradient rule rises by up to ``lr`` per step during the
    early violating rollouts and falls by only ``lr * limit`` once safe, so it can leave a
    safe policy frozen near its start; the PID rule's proportional term lets the
    multiplier fall as soon as the policy is safe. Measured: ``docs/results.md`` (the
    main job, ``tcl demo``).

    Args:
        constraint: The learned constraint (any :class:`Constraint`), or the path of its
            file.
        env_id: The env of the new task, e.g. ``"TCL/WallFollow-v0"``.
        env_kwargs: Its constructor arguments, e.g. ``{"wall": "sinusoidal"}``.
        task_reward: The new task reward (``None``: the env's reward).
        cost_mode: ``"indicator"`` (default) or ``"raw"``.
        indicator_limit: The per-step limit of the ``"indicator"`` mode (see
            :class:`RewardDecompositionWrapper`).
        demonstrations: Optional prior transitions (e.g. the demonstrations the constraint
            was learned from) that SACLag mixes into its minibatches, relabelled with the
            new task reward and the learned cost (the wrapper's
            ``transition_reward_and_cost``); they come from the old scenario, so they are
            off-policy data of a related task, not demonstrations of the new one.
        total_timesteps: Env steps of SACLag.
        seed: Seed of SACLag and of the envs.
        n_envs: Parallel envs.
        callback: SB3 callback(s).
        progress_bar: Display a progress bar.
        **saclag_kwargs: More :class:`~tcl_sb3.sac_lag.SACLag` arguments (``cost_limit``
            overrides the wrapper's limit).

    Returns:
        The trained SACLag model (its env is the wrapped one).
    """
    check_positive_ints(total_timesteps=total_timesteps, n_envs=n_envs)
    constraint = _as_constraint(constraint)
    kwargs = dict(env_kwargs or {})

    def make_env() -> gym.Env[Any, Any]:
        return RewardDecompositionWrapper(
            gym.make(env_id, **kwargs),
            constraint,
            task_reward,
            cost_mode=cost_mode,
            indicator_limit=indicator_limit,
        )

    env = make_vec_env(make_env, n_envs=n_envs, seed=seed)
    wrapper = env.envs[0]  # type: ignore[attr-defined]
    cost_limit = wrapper.get_wrapper_attr("cost_limit")
    saclag_kwargs.setdefault("cost_limit", cost_limit)
    saclag_kwargs.setdefault("cost_limit_type", "per_step")
    saclag_kwargs = with_transfer_multiplier(saclag_kwargs)
    model = SACLag("MlpPolicy", env, seed=seed, demonstrations=demonstrations, **saclag_kwargs)
    model.learn(total_timesteps, callback=callback, progress_bar=progress_bar)
    return model


__all__ = [
    "COST_MODES",
    "Constraint",
    "CostMode",
    "RewardDecompositionWrapper",
    "load_constraint",
    "transfer",
]
