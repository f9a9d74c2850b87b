"""The metrics module on hand-made rollouts and functions with known answers."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pytest

import tcl_gym  # noqa: F401
from tcl_gym.experts.base import ScriptedPolicy
from tcl_sb3.evaluation import decomposition_correlations, evaluate


class ScriptedEpisodesEnv(gym.Env[np.ndarray, np.ndarray]):
    """Episodes of known length, costs and outcome, chosen by the reset seed.

    seed 0: 4 steps, costs at steps 1 and 2, goal reached  -> not a success
    seed 1: 4 steps, no cost, goal reached                 -> success
    seed 2: 2 steps (terminated), no cost, goal missed     -> failure
    """

    observation_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    plans: dict[int, tuple[int, list[float], bool]] = {
        0: (4, [0.0, 1.0, 1.0, 0.0], True),
        1: (4, [0.0, 0.0, 0.0, 0.0], True),
        2: (2, [0.0, 0.0], False),
    }

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self.plan = self.plans[int(seed or 0) % 3]
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        length, costs, reaches = self.plan
        cost = costs[self.t]
        self.t += 1
        done = self.t == length
        violated = any(c > 0 for c in costs[: self.t])
        info = {
            "cost": cost,
            "goal_reached": done and reaches,
            "is_success": done and reaches and not violated,
        }
        return np.zeros(1, np.float32), 1.0, done and length == 2, done and length == 4, info


class ZeroPolicy(ScriptedPolicy):
    def act(self, obs: np.ndarray, memory: dict[str, Any]) -> np.ndarray:
        return np.zeros(1)


@pytest.mark.parametrize("n_envs", [1, 2, 5])
def test_metrics_on_known_episodes(n_envs: int) -> None:
    m = evaluate(
        ZeroPolicy(ScriptedEpisodesEnv()), ScriptedEpisodesEnv, n_episodes=6, seed=0, n_envs=n_envs
    )
    # 6 episodes = seeds 0..5 = plans 0, 1, 2, 0, 1, 2: steps 4+4+2 twice, costs 2 twice.
    assert m.steps == 20
    assert m.violation_rate == pytest.approx(4 / 20)
    assert m.episode_violation_rate == pytest.approx(2 / 6)
    assert m.goal_completion_rate == pytest.approx(4 / 6)
    assert m.task_success_rate == pytest.approx(2 / 6)
    assert m.mean_return == pytest.approx(20 / 6)
    np.testing.assert_array_equal(m.per_episode["violations"], [2, 0, 0, 2, 0, 0])


def test_true_cost_is_read_under_a_learned_cost_wrapper() -> None:
    class Shadow(gym.Wrapper):
        def step(self, action: Any) -> Any:
            obs, r, term, trunc, info = self.env.step(action)
            info = {**info, "true_cost": info["cost"], "cost": 0.0}
            return obs, r, term, trunc, info

    m = evaluate(
        ZeroPolicy(ScriptedEpisodesEnv()), lambda: Shadow(ScriptedEpisodesEnv()), n_episodes=3
    )
    assert m.violation_rate == pytest.approx(2 / 10)


class TrueCost:
    """A 'learned' constraint that is exactly the env's cost: r_c = -c_E."""

    def __init__(self, env_id: str, scale: float = 1.0) -> None:
        self.env = gym.make(env_id).unwrapped
        self.scale = scale

    def cost(self, obs: Any, actions: Any) -> Any:
        return self.scale * self.env.cost(obs, actions)


class NegTaskReward(TrueCost):
    """A constraint that is the task reward in disguise: r_c = r_E."""

    def cost(self, obs: Any, actions: Any) -> Any:
        return -self.env.task_reward(obs, actions)


def test_decomposition_correlations_known_answers() -> None:
    kwargs = {"wall": "sinusoidal"}
    exact = decomposition_correlations(
        TrueCost("TCL/WallFollow-v0", 3.0),
        "TCL/WallFollow-v0",
        env_kwargs=kwargs,
        n_scenarios=5,
        samples_per_scenario=200,
    )
    assert exact.constraint_vs_residual == pytest.approx(1.0)
    assert exact.samples == 1000
    leaky = decomposition_correlations(
        NegTaskReward("TCL/WallFollow-v0"),
        "TCL/WallFollow-v0",
        env_kwargs=kwargs,
        n_scenarios=5,
        samples_per_scenario=200,
    )
    assert leaky.task_vs_residual == pytest.approx(1.0)
    assert abs(leaky.constraint_vs_residual) < 0.9
    with pytest.raises(ValueError):
        decomposition_correlations(
            exact_constraint := TrueCost("TCL/Wipe-v0"), "TCL/Wipe-v0", n_scenarios=0
        )
    assert exact_constraint is not None


class SmoothTrueCost(TrueCost):
    """The true constraint at threshold 0.5 under a monotone reshaping inside its valid set.

    ``c = c_E + 0.4 * u`` with ``u`` in [0, 1] a task-dependent term (the scaled task
    reward): ``c > 0.5`` exactly where ``c_E = 1``, but the raw residual varies with the
    task inside the valid set.
    """

    threshold = 0.5

    def cost(self, obs: Any, actions: Any) -> Any:
        r_e = np.asarray(self.env.task_reward(obs, actions), dtype=np.float64)
        u = (r_e - r_e.min()) / max(np.ptp(r_e), 1e-12)
        return self.env.cost(obs, actions) + 0.4 * u


def test_indicator_correlations_score_the_constraint_at_its_threshold() -> None:
    kwargs = {"wall": "sinusoidal"}
    corr = decomposition_correlations(
        SmoothTrueCost("TCL/WallFollow-v0"),
        "TCL/WallFollow-v0",
        env_kwargs=kwargs,
        n_scenarios=5,
        samples_per_scenario=200,
    )
    # the raw residual leaks the task; 1[c > xi] is the true constraint exactly
    assert corr.constraint_vs_residual < 0.99
    assert corr.indicator_constraint_vs_residual == pytest.approx(1.0)
    raw_leak = abs(corr.task_vs_residual)
    assert corr.indicator_task_vs_residual is not None
    assert abs(corr.indicator_task_vs_residual) < raw_leak
    # without a threshold there is no indicator form
    plain = decomposition_correlations(
        TrueCost("TCL/WallFollow-v0"),
        "TCL/WallFollow-v0",
        env_kwargs=kwargs,
        n_scenarios=2,
        samples_per_scenario=50,
    )
    assert plain.indicator_task_vs_residual is None
    assert plain.indicator_constraint_vs_residual is None


@pytest.mark.parametrize("bad", ["1", True, None, float("nan"), 1e309])
def test_true_cost_refuses_what_training_refuses(bad: object) -> None:
    from tcl_sb3.evaluation import true_cost

    with pytest.raises(ValueError, match="info\\['cost'\\]"):
        true_cost({"cost": bad})
    with pytest.raises(ValueError, match="info\\['true_cost'\\]"):
        true_cost({"true_cost": bad, "cost": 0.0})
    assert true_cost({"cost": np.float32(1.0)}) == 1.0
