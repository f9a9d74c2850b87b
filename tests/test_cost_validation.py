"""The per-step cost is checked at the replay buffer's door: a real number, finite as stored."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from tcl_sb3 import SACLag
from tcl_sb3.common.costs import check_cost, costs_from_infos
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.demonstrations import make_trajectory
from tcl_sb3.sac_lag import CostReplayBuffer

TINY: dict[str, Any] = dict(
    learning_starts=5, batch_size=8, buffer_size=200, policy_kwargs=dict(net_arch=[8]), seed=0
)


class CostAfter(gym.Wrapper[Any, Any, Any, Any]):
    """Replace ``info["cost"]`` with ``value`` from the ``after``-th step on."""

    def __init__(self, env: gym.Env[Any, Any], value: Any, after: int = 3) -> None:
        super().__init__(env)
        self.value, self.after, self.steps = value, after, 0

    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.steps += 1
        if self.steps >= self.after:
            info = {**info, "cost": self.value}
        return obs, reward, terminated, truncated, info


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (1e39, r"env 1.*1e\+39.*float32"),
        (-1e39, r"env 1.*float32"),
        (float("nan"), r"env 1.*nan"),
        (float("inf"), r"env 1.*inf"),
        ("1", r"env 1.*a real number.*'1'.*str"),
        (True, r"env 1.*a real number.*True.*bool"),
        (np.bool_(False), r"env 1.*a real number.*bool"),
        (None, r"env 1.*a real number.*None"),
        ([0.0, 1.0], r"env 1.*a real number"),
        (np.zeros(2), r"env 1.*a real number"),
        (1 + 0j, r"env 1.*a real number"),
    ],
)
def test_bad_costs_name_the_env_and_the_value(value: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        costs_from_infos([{"cost": 0.0}, {"cost": value}])


@pytest.mark.parametrize(
    "value", [0, 1, 0.25, -2.5, np.float32(0.5), np.float64(1.0), np.int64(1), np.array(0.5)]
)
def test_real_numbers_are_accepted(value: Any) -> None:
    np.testing.assert_array_equal(costs_from_infos([{"cost": value}]), [float(value)])
    assert check_cost(value, env_index=0) == float(value)


def test_largest_float32_is_finite_and_accepted() -> None:
    top = float(np.finfo(np.float32).max)
    assert costs_from_infos([{"cost": top}])[0] == np.float32(top)


def test_a_missing_cost_and_a_none_cost_are_different_errors() -> None:
    with pytest.raises(ValueError, match="no 'cost' key"):
        costs_from_infos([{}])
    with pytest.raises(ValueError, match="None"):
        costs_from_infos([{"cost": None}])
    # Unconstrained runs: a missing cost is NaN, a present one is still checked
    assert np.isnan(costs_from_infos([{}], required=False)[0])
    with pytest.raises(ValueError, match="a real number"):
        costs_from_infos([{"cost": "1"}], required=False)


def test_a_rejected_step_leaves_the_buffer_unchanged() -> None:
    env = ActionThresholdEnv()
    buffer = CostReplayBuffer(10, env.observation_space, env.action_space, device="cpu", n_envs=2)
    obs = np.zeros((2, 1), dtype=np.float32)
    step = (obs, obs, np.zeros((2, 1)), np.zeros(2), np.zeros(2))
    buffer.add(*step, [{"cost": 0.5}, {"cost": 1.0}])
    for bad in ([{"cost": 0.0}, {"cost": 1e39}], [{"cost": 0.0}, {"cost": "1"}]):
        with pytest.raises(ValueError, match="env 1"):
            buffer.add(*step, bad)
    assert buffer.pos == 1 and not buffer.full
    np.testing.assert_array_equal(buffer.costs[:2], [[0.5, 1.0], [0.0, 0.0]])


def test_a_reward_that_overflows_the_buffer_is_refused() -> None:
    env = ActionThresholdEnv()
    buffer = CostReplayBuffer(10, env.observation_space, env.action_space, device="cpu", n_envs=2)
    obs = np.zeros((2, 1), dtype=np.float32)
    with pytest.raises(ValueError, match=r"reward of env 1.*1e\+39.*float32"):
        buffer.add(
            obs, obs, np.zeros((2, 1)), np.array([0.0, 1e39]), np.zeros(2), [{"cost": 0.0}] * 2
        )
    assert buffer.pos == 0


@pytest.mark.parametrize("cost_limit", [0.1, None])
@pytest.mark.parametrize("value", [1e39, "1", True])
def test_saclag_stops_at_the_first_bad_cost(cost_limit: float | None, value: Any) -> None:
    """Every learner reads costs through the buffer: a bad one stops training at once."""
    venv = DummyVecEnv([ActionThresholdEnv, lambda: CostAfter(ActionThresholdEnv(), value)])
    model = SACLag("MlpPolicy", venv, cost_limit=cost_limit, **TINY)
    with pytest.raises(ValueError, match=r"info\['cost'\] of env 1"):
        model.learn(50)
    # It stopped at the step that brought the bad cost (the third), not later
    assert model.num_timesteps <= 2 * 3
    assert model.replay_buffer.pos <= 2


def test_demonstration_labels_are_checked_as_stored() -> None:
    class HugeLabels(gym.Wrapper[Any, Any, Any, Any]):
        def transition_reward_and_cost(self, obs: Any, action: Any) -> tuple[Any, Any]:
            return np.zeros(len(obs)), np.full(len(obs), 1e39)

    demo = make_trajectory(np.zeros((4, 1)), np.zeros((3, 1)), [{}] * 3, False, np.zeros(3))
    with pytest.raises(ValueError, match=r"costs.*float32"):
        SACLag("MlpPolicy", HugeLabels(ActionThresholdEnv()), demonstrations=[demo], **TINY)


def test_tcl_reads_costs_through_the_same_check() -> None:
    """TCL never trains on the env's cost, but it logs it: a bad one still stops it."""
    from tcl_sb3 import TCL

    env = CostAfter(gym.make("TCL/WallFollow-v0"), "1")
    model = TCL(
        "MlpPolicy",
        env,
        learning_starts=5,
        batch_size=8,
        buffer_size=100,
        policy_kwargs=dict(net_arch=[8]),
        reward_learning={"net_arch": (8,), "task_net_arch": (8,)},
        seed=0,
    )
    with pytest.raises(ValueError, match=r"info\['cost'\] of env 0 must be a real number"):
        model.learn(20)
    assert isinstance(model.replay_buffer, CostReplayBuffer)
