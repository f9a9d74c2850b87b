"""SACLag persistence: save/load, replay buffers, set_env and determinism.

In the style of sb3-contrib's ``test_save_load.py``: tiny budgets, one concern per test.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC

from tcl_sb3 import SACLag
from tcl_sb3.sac_lag import CostReplayBuffer

from .helpers import (
    SAVE_LOAD_CONSTRAINT,
    TINY_SACLAG,
    assert_same_predictions,
    assert_same_state_dicts,
    make_toy,
)

TINY = TINY_SACLAG


@pytest.mark.parametrize("lagrange_update", ["gradient", "pid"])
def test_save_load_round_trip(tmp_path: Path, lagrange_update: str) -> None:
    model = SACLag(
        "MlpPolicy",
        make_toy(n_envs=2),
        cost_limit_type="per_step",
        lagrange_update=lagrange_update,  # type: ignore[arg-type]
        lagrange_lr=0.05,
        seed=0,
        **SAVE_LOAD_CONSTRAINT,
        **TINY,
    )
    model.learn(200)
    assert model.lagrange_multiplier > 0.0
    path = tmp_path / "sac_lag.zip"
    model.save(path)

    loaded = SACLag.load(path, env=make_toy(n_envs=2))
    assert isinstance(loaded, SACLag)

    # Every network, cost critics and their targets included
    assert_same_state_dicts(model.policy.state_dict(), loaded.policy.state_dict())
    assert any(key.startswith("cost_critic_target.") for key in loaded.policy.state_dict())
    # Optimisers, the cost critics' included, and the temperature
    for name in ("actor", "critic", "cost_critic"):
        original = getattr(model, name).optimizer.state_dict()
        assert_same_state_dicts(original, getattr(loaded, name).optimizer.state_dict())
    assert loaded.log_ent_coef is not None and model.log_ent_coef is not None
    assert th.equal(loaded.log_ent_coef, model.log_ent_coef)
    # The multiplier, its rule and its PID state
    assert loaded.lagrange.value == model.lagrange.value
    assert loaded.lagrange.update_rule == lagrange_update
    assert loaded.lagrange.integral == model.lagrange.integral
    assert loaded.lagrange.previous_violation == model.lagrange.previous_violation
    assert loaded.lagrange.max_value == 10.0
    # The constraint's definition
    assert (loaded.cost_limit, loaded.cost_limit_type, loaded.cost_gamma) == (
        0.05,
        "per_step",
        model.cost_gamma,
    )
    assert loaded.measured_cost() == model.measured_cost()

    # Same predictions
    assert_same_predictions(model, loaded)

    # Training continues from the loaded state
    loaded.learn(40, reset_num_timesteps=False)
    assert loaded.num_timesteps == 240


def test_loaded_aliases_are_the_policy_networks(tmp_path: Path) -> None:
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.1, seed=0, **TINY).learn(40)
    model.save(tmp_path / "m.zip")
    loaded = SACLag.load(tmp_path / "m.zip")
    assert loaded.cost_critic is loaded.policy.cost_critic
    assert loaded.cost_critic_target is loaded.policy.cost_critic_target
    # the cached parameter lists used by the updates point at the loaded tensors
    sources, targets = loaded._cost_critic_target_pairs
    assert sources[-1] is list(loaded.cost_critic.parameters())[-1]
    assert targets[-1] is list(loaded.cost_critic_target.parameters())[-1]


def test_replay_buffer_save_load(tmp_path: Path) -> None:
    model = SACLag("MlpPolicy", make_toy(n_envs=2), cost_limit=0.1, seed=0, **TINY).learn(60)
    path = tmp_path / "buffer.pkl"
    model.save_replay_buffer(path)
    original = model.replay_buffer

    model.replay_buffer = CostReplayBuffer(
        1000, model.observation_space, model.action_space, n_envs=2
    )
    model.load_replay_buffer(path)
    assert isinstance(model.replay_buffer, CostReplayBuffer)
    assert model.replay_buffer.pos == original.pos
    np.testing.assert_array_equal(model.replay_buffer.costs, original.costs)
    np.testing.assert_array_equal(model.replay_buffer.rewards, original.rewards)
    assert model.replay_buffer.costs.any()
    model.learn(20, reset_num_timesteps=False)


def test_loading_a_replay_buffer_without_costs_raises(tmp_path: Path) -> None:
    sac = SAC("MlpPolicy", make_toy(), seed=0, **TINY).learn(30)
    sac.save_replay_buffer(tmp_path / "sac_buffer.pkl")
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.1, seed=0, **TINY)
    with pytest.raises(ValueError, match="CostReplayBuffer"):
        model.load_replay_buffer(tmp_path / "sac_buffer.pkl")


def test_set_env() -> None:
    model = SACLag("MlpPolicy", make_toy(n_envs=2), cost_limit=0.1, seed=0, **TINY).learn(40)
    model.set_env(make_toy(n_envs=2, seed=1))
    model.learn(40, reset_num_timesteps=False)
    assert model.num_timesteps == 80
    assert model._running_episode_costs.shape == (2,)
    with pytest.raises(AssertionError):  # SB3's own check
        model.set_env(make_toy(n_envs=3))


def test_load_with_a_different_number_of_envs(tmp_path: Path) -> None:
    model = SACLag("MlpPolicy", make_toy(n_envs=2), cost_limit=0.1, seed=0, **TINY).learn(40)
    model.save(tmp_path / "m.zip")
    loaded = SACLag.load(tmp_path / "m.zip", env=make_toy(n_envs=3))
    loaded.learn(30)
    assert loaded._running_episode_costs.shape == (3,)


@pytest.mark.parametrize("lagrange_update", ["gradient", "pid"])
def test_deterministic_under_a_seed(lagrange_update: str) -> None:
    def train() -> SACLag:
        return SACLag(
            "MlpPolicy",
            make_toy(n_envs=2),
            cost_limit=0.05,
            lagrange_update=lagrange_update,  # type: ignore[arg-type]
            lagrange_lr=0.05,
            seed=7,
            device="cpu",
            **TINY,
        ).learn(120)

    first, second = train(), train()
    assert_same_state_dicts(first.policy.state_dict(), second.policy.state_dict())
    assert first.lagrange.value == second.lagrange.value > 0.0
    np.testing.assert_array_equal(first.replay_buffer.costs, second.replay_buffer.costs)


def test_save_is_atomic_and_keeps_the_old_model_when_interrupted(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.1, seed=0, **TINY).learn(30)
    model.save(tmp_path / "m")  # SB3's rule: a name without a suffix gets ".zip"
    path = tmp_path / "m.zip"
    old_bytes = path.read_bytes()
    old_action = model.predict(np.zeros(2, dtype=np.float32), deterministic=True)[0]

    model.learn(30, reset_num_timesteps=False)

    def interrupted(*args: Any, **kwargs: Any) -> None:
        raise KeyboardInterrupt  # e.g. Ctrl-C while the weights are written

    monkeypatch.setattr(th, "save", interrupted)
    with pytest.raises(KeyboardInterrupt):
        model.save(path)
    monkeypatch.undo()
    # the old model is intact and no temporary file is left
    assert path.read_bytes() == old_bytes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.zip"]
    loaded = SACLag.load(path)
    np.testing.assert_array_equal(
        loaded.predict(np.zeros(2, dtype=np.float32), deterministic=True)[0], old_action
    )

    model.save(path)  # a complete save replaces it
    assert path.read_bytes() != old_bytes
    model.save_replay_buffer(tmp_path / "buffer")
    assert (tmp_path / "buffer.pkl").is_file()
    (tmp_path / "folder.zip").mkdir()
    with pytest.raises(ValueError, match="is a folder"):
        model.save(tmp_path / "folder.zip")


def test_save_to_an_open_file(tmp_path: Path) -> None:
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.1, seed=0, **TINY).learn(30)
    with open(tmp_path / "m.zip", "wb") as file:
        model.save(file)
    assert isinstance(SACLag.load(tmp_path / "m.zip"), SACLag)
