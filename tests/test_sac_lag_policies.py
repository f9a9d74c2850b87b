"""SACLag's policy aliases: SB3's names, image observations, and a clear error otherwise."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from tcl_sb3 import TCL, SACLag
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.sac_lag import CnnPolicy


class ImageThresholdEnv(gym.ObservationWrapper[np.ndarray, np.ndarray, np.ndarray]):
    """ActionThresholdEnv seen through a 36 x 36 grey image of its context."""

    def __init__(self) -> None:
        super().__init__(ActionThresholdEnv())
        self.observation_space = spaces.Box(0, 255, shape=(36, 36, 1), dtype=np.uint8)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.full((36, 36, 1), int(127.5 * (observation[0] + 1.0)), dtype=np.uint8)


TINY: dict[str, Any] = dict(
    learning_starts=10, batch_size=8, buffer_size=100, policy_kwargs=dict(net_arch=[8]), seed=0
)


def test_cnn_policy_trains_saves_and_loads(tmp_path: Path) -> None:
    model = SACLag("CnnPolicy", ImageThresholdEnv(), cost_limit=0.1, **TINY)
    assert isinstance(model.policy, CnnPolicy)
    extractor = type(model.policy.cost_critic.features_extractor).__name__
    assert extractor == "NatureCNN"
    model.learn(30)
    assert model.replay_buffer.observations.dtype == np.uint8
    assert model._n_updates > 0
    assert all(bool(th.isfinite(p).all()) for p in model.policy.cost_critic.parameters())
    obs = ImageThresholdEnv().observation(np.array([0.3], dtype=np.float32))
    model.save(tmp_path / "m.zip")
    loaded = SACLag.load(tmp_path / "m.zip", device="cpu")
    assert isinstance(loaded.policy, CnnPolicy)
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )


@pytest.mark.parametrize(
    ("algorithm", "name", "message"),
    [
        (SACLag, "MultiInputPolicy", r"\['CnnPolicy', 'MlpPolicy'\].*FlattenObservation"),
        (SACLag, "MlpLstmPolicy", r"SACLag has no policy 'MlpLstmPolicy'"),
        (TCL, "CnnPolicy", r"TCL has no policy 'CnnPolicy'; pass one of \['MlpPolicy'\]"),
    ],
)
def test_unknown_aliases_list_the_supported_ones(algorithm: Any, name: str, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        algorithm(name, ActionThresholdEnv())
