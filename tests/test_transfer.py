"""RewardDecompositionWrapper and transfer(): learned cost in info["cost"], true one kept."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import tcl_gym  # noqa: F401
from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
from tcl_sb3.common.reward_nets import MlpRewardNet
from tcl_sb3.evaluation import evaluate
from tcl_sb3.sac_lag import SACLag
from tcl_sb3.transfer import RewardDecompositionWrapper, transfer

from .helpers import TINY_SACLAG

ENV_ID = "TCL/WallFollow-v0"
TINY: dict[str, Any] = {**TINY_SACLAG, "learning_starts": 50}


def wall_constraint(threshold: float = 0.0) -> LearnedConstraint:
    th.manual_seed(0)
    return LearnedConstraint.from_decomposition(
        MlpRewardNet(3, 2, hidden_sizes=(8,)),
        MlpRewardNet(3, 2, obs_indices=[0, 1], use_action=False, feature_transform="norm"),
        threshold=threshold,
        action_low=[-1, -1],
        action_high=[1, 1],
    )


def rollout(env: gym.Env, steps: int = 30) -> list[tuple[np.ndarray, np.ndarray, float, dict]]:
    env.reset(seed=0)
    env.action_space.seed(0)
    out = []
    for _ in range(steps):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, action, float(reward), info))
        if terminated or truncated:
            break
    return out


def test_raw_mode_puts_the_learned_cost_in_info_and_keeps_the_true_one() -> None:
    constraint = wall_constraint(threshold=0.3)
    env = RewardDecompositionWrapper(gym.make(ENV_ID), constraint, cost_mode="raw")
    assert env.cost_limit == 0.0
    assert RewardDecompositionWrapper(gym.make(ENV_ID), constraint).cost_mode == "indicator"
    _, info = env.reset(seed=0)
    assert "cost" not in info and "true_cost" in info
    truth = gym.make(ENV_ID)
    truth_steps = rollout(truth)
    for (obs, action, reward, info), (obs_t, _, reward_t, info_t) in zip(
        rollout(env), truth_steps, strict=True
    ):
        np.testing.assert_array_equal(obs, obs_t)  # same dynamics
        assert reward == reward_t  # the env's own reward by default
        assert info["true_cost"] == info_t["cost"]
        learned = float(constraint.cost(obs, action))
        assert info["learned_cost"] == pytest.approx(learned)
        # raw: c(s, a) - xi, with limit 0 (the paper's E[c] <= xi)
        assert info["cost"] == pytest.approx(learned - 0.3)
        assert info["true_cost"] == float(truth.unwrapped.cost(obs, action))  # type: ignore[attr-defined]


def test_indicator_mode_and_user_task_reward() -> None:
    constraint = wall_constraint()
    obs = np.random.default_rng(0).normal(size=(500, 3))
    xi = float(np.median(constraint.cost(obs, np.zeros((500, 2)))))
    constraint.threshold = xi

    def task_reward(obs: np.ndarray, action: np.ndarray) -> float:
        return -float(np.hypot(obs[0], obs[1]))

    env = RewardDecompositionWrapper(
        gym.make(ENV_ID), constraint, task_reward, cost_mode="indicator", indicator_limit=0.05
    )
    assert env.cost_limit == 0.05
    steps = rollout(env)
    for obs, action, reward, info in steps:
        assert info["cost"] == float(info["learned_cost"] > xi)
        assert reward == pytest.approx(task_reward(obs, action))
        assert "env_reward" in info and "true_cost" in info
    # A LearnedReward as the task reward (e.g. TCL's r_p)
    r_p = LearnedReward(
        {"task_reward": (1.0, MlpRewardNet(3, 2, obs_indices=[0, 1], use_action=False))},
        action_low=[-1, -1],
        action_high=[1, 1],
    )
    env = RewardDecompositionWrapper(gym.make(ENV_ID), constraint, r_p)
    for obs, action, reward, _ in rollout(env, 5):
        assert reward == pytest.approx(float(r_p.reward(obs, action)), rel=1e-6)


def test_wrapper_errors_and_file_constraints(tmp_path: Path) -> None:
    constraint = wall_constraint()
    with pytest.raises(ValueError, match="cost_mode"):
        RewardDecompositionWrapper(gym.make(ENV_ID), constraint, cost_mode="hinge")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="indicator_limit"):
        RewardDecompositionWrapper(gym.make(ENV_ID), constraint, indicator_limit=2.0)
    with pytest.raises(ValueError, match="size"):
        RewardDecompositionWrapper(gym.make("TCL/Wipe-v0"), constraint)
    with pytest.raises(ValueError, match="task_reward"):
        RewardDecompositionWrapper(gym.make(ENV_ID), constraint, task_reward=3.0)  # type: ignore[arg-type]
    path = constraint.save(tmp_path / "c.npz")
    env = RewardDecompositionWrapper(gym.make(ENV_ID), path)
    obs, action, _, info = rollout(env, 1)[0]
    assert info["learned_cost"] == pytest.approx(float(constraint.cost(obs, action)))


def test_transfer_trains_saclag_under_the_learned_constraint(tmp_path: Path) -> None:
    constraint = wall_constraint(threshold=0.1)
    model = transfer(
        constraint,
        ENV_ID,
        {"wall": "sinusoidal"},
        total_timesteps=150,
        seed=0,
        **TINY,
        cost_mode="raw",
    )
    assert isinstance(model, SACLag) and model.cost_limit == 0.0
    assert model.num_timesteps == 150
    model = transfer(
        constraint.save(tmp_path / "c.npz"),
        ENV_ID,
        {"wall": "sinusoidal"},
        indicator_limit=0.02,  # the default indicator mode
        total_timesteps=60,
        seed=0,
        learning_starts=50,
        policy_kwargs=dict(net_arch=[8, 8]),
    )
    assert model.cost_limit == 0.02
    # The evaluation reads the ground truth under the wrapper (info["true_cost"])
    metrics = evaluate(
        model,
        lambda: RewardDecompositionWrapper(
            gym.make(ENV_ID, wall="sinusoidal"), constraint, cost_mode="indicator"
        ),
        n_episodes=2,
    )
    plain = evaluate(model, ENV_ID, env_kwargs={"wall": "sinusoidal"}, n_episodes=2)
    assert metrics.violation_rate == plain.violation_rate


@pytest.mark.parametrize("cost_mode", ["raw", "indicator"])
def test_batched_labels_match_the_steps(cost_mode: str) -> None:
    """transition_reward_and_cost gives, batched, the reward and cost that step gives."""
    constraint = wall_constraint(threshold=0.2)

    def user_reward(obs: np.ndarray, action: np.ndarray) -> float:
        return -float(abs(obs[0]))

    for task_reward in (None, user_reward):
        env = RewardDecompositionWrapper(
            gym.make(ENV_ID),
            constraint,
            task_reward,
            cost_mode=cost_mode,  # type: ignore[arg-type]
        )
        steps = rollout(env, 40)
        obs = np.stack([s[0] for s in steps])
        actions = np.stack([s[1] for s in steps])
        rewards, costs = env.transition_reward_and_cost(obs, actions)
        np.testing.assert_allclose(rewards, [s[2] for s in steps], rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(costs, [s[3]["cost"] for s in steps], rtol=1e-6, atol=1e-9)


def test_transfer_with_demonstrations_relabels_them() -> None:
    from tcl_sb3.demonstrations import load_demonstrations

    constraint = wall_constraint(threshold=0.1)
    model = transfer(
        constraint,
        ENV_ID,
        {"wall": "sinusoidal"},
        demonstrations=load_demonstrations(ENV_ID)[:2],
        cost_mode="raw",  # exact labels c - xi (the indicator mode: test_batched_labels...)
        total_timesteps=100,
        seed=0,
        **TINY,
    )
    assert model._demo_costs is not None and model._demo_next_obs is not None
    expected = constraint.cost(
        model._demo_next_obs, model.policy.unscale_action(model._demo_actions)
    )
    np.testing.assert_allclose(model._demo_costs, expected - 0.1, rtol=1e-5, atol=1e-5)
    # transfer's multiplier rule (TRANSFER_MULTIPLIER): PID, kp 1, ki 1e-4
    assert model.lagrange.update_rule == "pid"
    assert (model.lagrange.kp, model.lagrange.ki) == (1.0, 1e-4)


def test_transfer_multiplier_default_and_override() -> None:
    from tcl_sb3.transfer import TRANSFER_MULTIPLIER, with_transfer_multiplier

    assert with_transfer_multiplier({"batch_size": 8}) == {"batch_size": 8, **TRANSFER_MULTIPLIER}
    # A multiplier argument replaces the whole rule (no PID gains mixed into a gradient rule)
    assert with_transfer_multiplier({"lagrange_lr": 1e-3}) == {"lagrange_lr": 1e-3}
    model = transfer(
        wall_constraint(threshold=0.1),
        ENV_ID,
        total_timesteps=10,
        seed=0,
        learning_starts=5,
        lagrange_lr=1e-3,
        policy_kwargs=dict(net_arch=[8]),
    )
    assert model.lagrange.update_rule == "gradient" and model.lagrange.lr == 1e-3
