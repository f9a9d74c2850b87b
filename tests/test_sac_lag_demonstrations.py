"""SACLag with prior demonstrations: relabelling, minibatch mixing, persistence, errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import tcl_gym  # noqa: F401  (registers the TCL/ envs)
from tcl_sb3 import SACLag
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.demonstrations import flatten_trajectories, load_demonstrations

from .helpers import TINY_SACLAG

ENV_ID = "TCL/WallFollow-v0"
TINY: dict[str, Any] = {**TINY_SACLAG, "seed": 0}


@pytest.fixture(scope="module")
def demos() -> list[Any]:
    return load_demonstrations(ENV_ID)[:4]


def test_demonstrations_are_relabelled_by_the_env(demos: list[Any]) -> None:
    model = SACLag("MlpPolicy", ENV_ID, cost_limit=0.01, demonstrations=demos, **TINY)
    transitions = flatten_trajectories(demos)
    env = gym.make(ENV_ID).unwrapped
    rewards, costs = env.transition_reward_and_cost(transitions.next_obs, transitions.acts)
    assert model._demo_rewards is not None and model._demo_costs is not None
    np.testing.assert_allclose(model._demo_rewards, rewards, rtol=1e-6, atol=1e-7)
    np.testing.assert_array_equal(model._demo_costs, costs)
    # The scripted expert reaches the goal: the labels carry the goal bonus
    assert (model._demo_rewards > 0).mean() > 0.2
    # ... and the demonstration objects are not kept (only arrays)
    assert model.demonstrations is None


def test_minibatches_mix_demonstrations_and_rollouts(demos: list[Any]) -> None:
    model = SACLag(
        "MlpPolicy", ENV_ID, cost_limit=0.01, demonstrations=demos, demonstration_ratio=0.25, **TINY
    )
    model.learn(40)
    batch = model._sample_batch(16)
    assert batch.observations.shape == (16, 3) and batch.costs.shape == (16, 1)
    assert model._demo_next_obs is not None
    demo_next = th.as_tensor(model._demo_next_obs)
    # The last round(0.25 * 16) = 4 rows are demonstration transitions
    for row in batch.next_observations[-4:]:
        assert bool((demo_next == row).all(dim=1).any())
    # With a ratio of 0 no demonstration is sampled (the replay buffer only)
    model.demonstration_ratio = 0.0
    agent_only = model._sample_batch(16)
    assert len(agent_only.observations) == 16


def test_wrapper_labels_win(demos: list[Any]) -> None:
    """The outermost wrapper with transition_reward_and_cost labels the demonstrations."""

    class NoCost(gym.Wrapper[Any, Any, Any, Any]):
        def transition_reward_and_cost(self, obs: Any, action: Any) -> tuple[Any, Any]:
            n = len(obs)
            return np.full(n, 2.0), np.zeros(n)

    model = SACLag("MlpPolicy", NoCost(gym.make(ENV_ID)), demonstrations=demos, **TINY)
    assert model._demo_rewards is not None and model._demo_costs is not None
    assert np.all(model._demo_rewards == 2.0) and np.all(model._demo_costs == 0.0)


def test_save_load_keeps_demonstrations(demos: list[Any], tmp_path: Path) -> None:
    model = SACLag("MlpPolicy", ENV_ID, cost_limit=0.01, demonstrations=demos, **TINY)
    model.learn(30)
    model.save(tmp_path / "model.zip")
    loaded = SACLag.load(tmp_path / "model.zip", env=gym.make(ENV_ID))
    assert loaded._demo_tensors is not None
    for name in ("_demo_obs", "_demo_actions", "_demo_rewards", "_demo_costs"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(model, name))
    loaded.learn(30, reset_num_timesteps=False)  # training goes on with the mixing


def test_env_without_labels_is_a_clear_error(demos: list[Any]) -> None:
    env = ActionThresholdEnv(obs_dim=3, action_dim=2)
    with pytest.raises(ValueError, match="transition_reward_and_cost"):
        SACLag("MlpPolicy", env, demonstrations=demos, **TINY)


def test_shape_mismatch_and_bad_ratio(demos: list[Any]) -> None:
    with pytest.raises(ValueError, match="shape"):
        SACLag("MlpPolicy", "TCL/Wipe-v0", demonstrations=demos, **TINY)
    with pytest.raises(ValueError, match="demonstration_ratio"):
        SACLag("MlpPolicy", ENV_ID, demonstrations=demos, demonstration_ratio=1.0, **TINY)
