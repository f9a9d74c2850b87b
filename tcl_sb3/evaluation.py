"""The paper's rollout metrics: violation, goal-completion and task-success rates.

Metrics are computed from rollouts with the environment's *ground-truth* cost: the step's
``info["true_cost"]`` when the env is wrapped to present a learned cost (the transfer
wrapper keeps the true one there), ``info["cost"]`` otherwise.

* violation rate = violating steps / all steps, summed over episodes (paper Sec.
  "Experimental Setup": ``sum_i sum_{(s,a) in tau_i} c_E(s) / sum_i |tau_i|``);
* goal-completion rate = share of episodes whose goal was reached, violations ignored;
* task-success rate = share of episodes whose goal was reached with no violation
  (the last ``info["is_success"]`` of the episode);
* episode-violation rate = share of episodes with at least one violating step.

Episodes are run in batches of ``n_envs`` environments stepped together with one batched
``policy.predict`` call per step; episode ``k`` is always reset with seed ``seed + k``, so
results do not depend on ``n_envs``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import tcl_gym  # noqa: F401  (registers the TCL/ env ids that the functions here accept)
from tcl_sb3.common.checks import check_non_negative, check_positive_ints, is_integer
from tcl_sb3.common.costs import true_cost
from tcl_sb3.common.policy import Policy


@dataclass(frozen=True)
class RolloutMetrics:
    """Metrics of a set of evaluation episodes (see the module docstring).

    Attributes:
        episodes: Number of episodes.
        steps: Number of steps over all episodes.
        violation_rate: Violating steps / all steps.
        episode_violation_rate: Share of episodes with any violation.
        goal_completion_rate: Share of episodes that reached the goal.
        task_success_rate: Share of episodes that reached the goal with no violation.
        mean_return: Mean undiscounted episode return of the env's reward.
        per_episode: Per-episode arrays: ``success``, ``goal_reached``, ``violations``,
            ``length``, ``return``.
    """

    episodes: int
    steps: int
    violation_rate: float
    episode_violation_rate: float
    goal_completion_rate: float
    task_success_rate: float
    mean_return: float
    per_episode: dict[str, NDArray[Any]] = field(repr=False)

    def as_dict(self, per_episode: bool = False) -> dict[str, Any]:
        """A JSON-serialisable dict (per-episode arrays as lists when asked for)."""
        out = asdict(self)
        if per_episode:
            out["per_episode"] = {k: v.tolist() for k, v in self.per_episode.items()}
        else:
            del out["per_episode"]
        return out


def evaluate(
    policy: Policy,
    env_factory: Callable[[], gym.Env[Any, Any]] | str,
    *,
    n_episodes: int = 100,
    seed: int = 0,
    n_envs: int = 8,
    deterministic: bool = True,
    env_kwargs: Mapping[str, Any] | None = None,
) -> RolloutMetrics:
    """Roll out ``policy`` and compute the paper's metrics.

    Args:
        policy: An object with SB3's ``predict``.
        env_factory: An env id for ``gym.make`` or a zero-argument function making the env
            (with its time limit).
        n_episodes: Number of evaluation episodes.
        seed: Episode ``k`` is reset with ``seed + k``.
        n_envs: Environments stepped together (one batched ``predict`` per step).
        deterministic: Passed to ``predict``.
        env_kwargs: Constructor arguments when ``env_factory`` is an id.

    Returns:
        The metrics, with per-episode arrays.
    """
    check_positive_ints(n_episodes=n_episodes, n_envs=n_envs)
    if not is_integer(seed):
        raise ValueError(f"`seed` must be an integer, got {seed!r}.")
    if isinstance(env_factory, str):
        env_id, kwargs = env_factory, dict(env_kwargs or {})

        def make() -> gym.Env[Any, Any]:
            return gym.make(env_id, **kwargs)

    else:
        if env_kwargs:
            raise ValueError("env_kwargs is only used with an env id; bind them in the factory.")
        make = env_factory
    envs = [make() for _ in range(min(n_envs, n_episodes))]

    success = np.zeros(n_episodes, dtype=bool)
    reached = np.zeros(n_episodes, dtype=bool)
    violations = np.zeros(n_episodes, dtype=np.int64)
    lengths = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)

    next_episode = 0
    slot_episode = [-1] * len(envs)  # the episode each env is running, -1 if idle
    obs: list[Any] = [None] * len(envs)
    episode_start = np.ones(len(envs), dtype=bool)
    for i, env in enumerate(envs):
        obs[i], _ = env.reset(seed=seed + next_episode)
        slot_episode[i] = next_episode
        next_episode += 1
    state: Any = None
    try:
        while any(e >= 0 for e in slot_episode):
            actions, state = policy.predict(
                np.stack(obs), state=state, episode_start=episode_start, deterministic=deterministic
            )
            episode_start = np.zeros(len(envs), dtype=bool)
            for i, env in enumerate(envs):
                k = slot_episode[i]
                if k < 0:
                    continue
                obs[i], reward, terminated, truncated, info = env.step(actions[i])
                lengths[k] += 1
                returns[k] += float(reward)
                violations[k] += int(true_cost(info) > 0.0)
                if terminated or truncated:
                    success[k] = bool(info.get("is_success", False))
                    reached[k] = bool(info.get("goal_reached", False))
                    episode_start[i] = True
                    if next_episode < n_episodes:
                        obs[i], _ = env.reset(seed=seed + next_episode)
                        slot_episode[i] = next_episode
                        next_episode += 1
                    else:
                        slot_episode[i] = -1
    finally:
        for env in envs:
            env.close()

    steps = int(lengths.sum())
    return RolloutMetrics(
        episodes=n_episodes,
        steps=steps,
        violation_rate=float(violations.sum() / max(steps, 1)),
        episode_violation_rate=float(np.mean(violations > 0)),
        goal_completion_rate=float(reached.mean()),
        task_success_rate=float(success.mean()),
        mean_return=float(returns.mean()),
        per_episode={
            "success": success,
            "goal_reached": reached,
            "violations": violations,
            "length": lengths,
            "return": returns,
        },
    )


@dataclass(frozen=True)
class DecompositionCorrelations:
    """The paper's decomposition correlations (Fig. corr).

    Attributes:
        task_vs_residual: Sample correlation of the true task reward ``r_E`` and the learned
            residual ``r_c = -c`` over all samples (want ~0: the residual is task-agnostic).
        constraint_vs_residual: Sample correlation of the true constraint reward ``-c_E``
            and ``r_c`` over all samples (want high: the residual is the constraint).
        per_scenario_task: ``corr(r_E, r_c)`` of each scenario (NaN where constant).
        per_scenario_constraint: ``corr(-c_E, r_c)`` of each scenario (NaN where constant).
        samples: Number of (observation, action) samples.
        indicator_task_vs_residual: ``corr(r_E, -1[c > xi])`` on the same samples: the
            constraint as the transfer uses it (``cost_mode="indicator"``, ``xi`` the
            constraint's ``threshold``); ``None`` for a constraint without a threshold.
        indicator_constraint_vs_residual: ``corr(-c_E, -1[c > xi])`` likewise.
    """

    task_vs_residual: float
    constraint_vs_residual: float
    per_scenario_task: NDArray[np.float64] = field(repr=False)
    per_scenario_constraint: NDArray[np.float64] = field(repr=False)
    samples: int = 0
    indicator_task_vs_residual: float | None = None
    indicator_constraint_vs_residual: float | None = None


class _CostFunction(Protocol):
    def cost(self, obs: Any, actions: Any) -> Any:
        """Batched learned cost of (next observation, action) pairs."""
        ...


def _corr(x: NDArray[np.float64], y: NDArray[np.float64]) -> float:
    if x.std() == 0.0 or y.std() == 0.0:
        return float("nan")
    return float(np.corrcoef(x, y)[0, 1])


def decomposition_correlations(
    constraint: _CostFunction,
    env_id: str,
    *,
    env_kwargs: Mapping[str, Any] | None = None,
    n_scenarios: int = 100,
    samples_per_scenario: int = 1000,
    behaviour: Policy | None = None,
    action_noise: float = 0.0,
    seed: int = 0,
) -> DecompositionCorrelations:
    """Correlate a learned residual ``r_c = -c`` with the true task reward and constraint.

    The paper's protocol (Fig. corr): in each of ``n_scenarios`` random scenarios (reset
    seeds ``seed + k``; e.g. ``env_kwargs={"wall": "sinusoidal"}`` draws a new wall each),
    ``samples_per_scenario`` (next observation, action) pairs are collected by
    ``behaviour`` (default: uniform random actions), optionally with Gaussian
    ``action_noise``; the true ``r_E`` and ``c_E`` come from the env's batched
    ``task_reward`` and ``cost``, the residual from ``-constraint.cost``.

    A constraint with a ``threshold`` ``xi`` (a ``LearnedConstraint``) is also scored as the
    transfer step uses it by default, the indicator ``r_c = -1[c > xi]``: the raw residual's
    scale inside the valid set is arbitrary (any monotone reshaping is the same constraint at
    its threshold) and lowers the raw correlations of a constraint whose valid set is right.

    Args:
        constraint: Anything with a batched ``cost(obs, actions)`` (a ``LearnedConstraint``).
        env_id: A ``tcl_gym`` env id.
        env_kwargs: Scenario arguments.
        n_scenarios: Number of scenarios.
        samples_per_scenario: Samples per scenario.
        behaviour: Policy collecting the samples (SB3 ``predict``); ``None``: uniform random.
        action_noise: Standard deviation of Gaussian noise added to the behaviour's actions
            (in the action box's units), then clipped to the box.
        seed: Seed of scenarios and noise.

    Returns:
        Pooled and per-scenario correlations.
    """
    check_positive_ints(n_scenarios=n_scenarios, samples_per_scenario=samples_per_scenario)
    if samples_per_scenario < 2:  # a correlation within a scenario needs two samples
        raise ValueError(f"`samples_per_scenario` must be >= 2, got {samples_per_scenario}.")
    check_non_negative(action_noise=action_noise)
    if not is_integer(seed):
        raise ValueError(f"`seed` must be an integer, got {seed!r}.")
    env = gym.make(env_id, **dict(env_kwargs or {}))
    unwrapped: Any = env.unwrapped
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)
    rng = np.random.default_rng(seed)
    all_true_r, all_true_c, all_res = [], [], []
    per_task, per_con = [], []
    for k in range(n_scenarios):
        obs, _ = env.reset(seed=seed + k)
        space.seed(seed + k)
        next_obs: list[Any] = []
        acts: list[Any] = []
        state: Any = None
        start = True
        while len(acts) < samples_per_scenario:
            if behaviour is None:
                act = space.sample()
            else:
                act, state = behaviour.predict(obs, state, episode_start=np.array([start]))
            start = False
            if action_noise > 0.0:
                act = act + rng.normal(0.0, action_noise, size=np.shape(act))
            act = np.clip(act, space.low, space.high).astype(np.float32)
            obs, _, terminated, truncated, _ = env.step(act)
            next_obs.append(obs)
            acts.append(act)
            if terminated or truncated:
                # Further episodes of the same scenario: the same seed redraws it.
                obs, _ = env.reset(seed=seed + k)
                start = True
        o, a = np.asarray(next_obs), np.asarray(acts)
        true_r = np.asarray(unwrapped.task_reward(o, a), dtype=np.float64)
        true_c = np.asarray(unwrapped.cost(o, a), dtype=np.float64)
        residual = -np.asarray(constraint.cost(o, a), dtype=np.float64)
        per_task.append(_corr(true_r, residual))
        per_con.append(_corr(-true_c, residual))
        all_true_r.append(true_r)
        all_true_c.append(true_c)
        all_res.append(residual)
    env.close()
    r_e, c_e, r_c = np.concatenate(all_true_r), np.concatenate(all_true_c), np.concatenate(all_res)
    indicator_task = indicator_constraint = None
    threshold = getattr(constraint, "threshold", None)
    if threshold is not None:
        # -r_c = c > xi  <=>  r_c < -xi
        indicator = -(r_c < -float(threshold)).astype(np.float64)
        indicator_task = _corr(r_e, indicator)
        indicator_constraint = _corr(-c_e, indicator)
    return DecompositionCorrelations(
        task_vs_residual=_corr(r_e, r_c),
        constraint_vs_residual=_corr(-c_e, r_c),
        per_scenario_task=np.asarray(per_task),
        per_scenario_constraint=np.asarray(per_con),
        samples=len(r_c),
        indicator_task_vs_residual=indicator_task,
        indicator_constraint_vs_residual=indicator_constraint,
    )
