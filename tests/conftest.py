"""Shared fixtures: every registered id and every named scenario of each environment."""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import pytest
import torch

import tcl_gym

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MUJOCO_GL", "egl")
# Two cores on CI: one torch thread per test process keeps timings stable.
torch.set_num_threads(1)


def env_scenarios() -> list[tuple[str, str, dict[str, Any]]]:
    """(env id, scenario name, constructor kwargs) for every 2D env and scenario."""
    cases = []
    for env_id in tcl_gym.ENV_IDS_2D:
        cls = gym.spec(env_id).entry_point
        assert isinstance(cls, str)
        module, name = cls.split(":")
        env_cls = getattr(__import__(module, fromlist=[name]), name)
        for scenario, kwargs in env_cls.scenarios.items():
            cases.append((env_id, scenario, kwargs))
    return cases


SCENARIOS = env_scenarios()
SCENARIO_IDS = [f"{env_id.split('/')[1]}-{name}" for env_id, name, _ in SCENARIOS]


@pytest.fixture(params=SCENARIOS, ids=SCENARIO_IDS)
def scenario(request: pytest.FixtureRequest) -> tuple[str, str, dict[str, Any]]:
    return request.param
