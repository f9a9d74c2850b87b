"""Copies are exact: ``copy.deepcopy`` and ``pickle`` of every env replay the original.

Over every registered id and every scenario of its class, unwrapped and through
``gym.make``: a copy reset with the original's seed, and a copy taken mid-episode, return
the same observations, rewards, flags and infos, bit for bit, for the same actions.
"""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from tcl_gym import ENV_IDS_2D, ENV_IDS_PANDA, env_class

pytest.importorskip("mujoco")

CASES = [
    pytest.param(env_id, scenario, id=f"{env_id.split('/')[1]}-{scenario}")
    for env_id in (*ENV_IDS_2D, *ENV_IDS_PANDA)
    for scenario in env_class(env_id).scenarios
]

COPIERS: dict[str, Callable[[Any], Any]] = {
    "deepcopy": copy.deepcopy,
    "pickle": lambda env: pickle.loads(pickle.dumps(env)),
}


def make(env_id: str, scenario: str, wrapped: bool) -> gym.Env:
    kwargs = env_class(env_id).scenarios[scenario]
    if wrapped:
        return gym.make(env_id, **kwargs)
    env: gym.Env = env_class(env_id)(**kwargs)
    return env


def steps(env_id: str) -> int:
    """Steps per rollout: the Panda envs simulate 100 ms of 1 kHz physics per step."""
    return 6 if env_id in ENV_IDS_PANDA else 30


def rollout(env: gym.Env, n: int, seed: int) -> list[tuple[Any, ...]]:
    """``n`` steps of seeded uniform actions (fewer if the episode ends)."""
    rng = np.random.default_rng(seed)
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)
    out = []
    for _ in range(n):
        action = rng.uniform(space.low, space.high).astype(space.dtype)
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            break
    return out


def assert_same(original: list[tuple[Any, ...]], copied: list[tuple[Any, ...]]) -> None:
    assert len(original) == len(copied)
    for t, (a, b) in enumerate(zip(original, copied, strict=True)):
        obs_a, reward_a, term_a, trunc_a, info_a = a
        obs_b, reward_b, term_b, trunc_b, info_b = b
        gap = float(np.max(np.abs(np.asarray(obs_a, float) - np.asarray(obs_b, float))))
        assert np.array_equal(obs_a, obs_b), f"step {t}: observations differ by up to {gap:.3g}"
        assert np.array_equal(reward_a, reward_b), f"step {t}: reward {reward_a} != {reward_b}"
        assert (term_a, trunc_a) == (term_b, trunc_b), f"step {t}: episode flags differ"
        assert np.array_equal(info_a["cost"], info_b["cost"]), f"step {t}: cost differs"
        assert info_a.keys() == info_b.keys()
        for key in info_a:
            assert np.array_equal(info_a[key], info_b[key]), f"step {t}: info[{key!r}] differs"


def every_copy(test: Callable[..., None]) -> Callable[..., None]:
    """``test`` over every (env id, scenario), copier, unwrapped and through ``gym.make``."""
    test = pytest.mark.parametrize(("env_id", "scenario"), CASES)(test)
    test = pytest.mark.parametrize("how", sorted(COPIERS))(test)
    return pytest.mark.parametrize("wrapped", [False, True], ids=["unwrapped", "gym.make"])(test)


def used_env_and_copy(
    env_id: str, scenario: str, how: str, wrapped: bool, *, seed: int, n: int
) -> tuple[gym.Env, gym.Env]:
    """An env reset with ``seed`` and stepped ``n`` times (seed ``seed + 1``), and its copy."""
    env = make(env_id, scenario, wrapped)
    env.reset(seed=seed)
    rollout(env, n, seed=seed + 1)
    return env, COPIERS[how](env)


@every_copy
def test_copy_replays_after_reset(env_id: str, scenario: str, how: str, wrapped: bool) -> None:
    # A used env: its scene holds a past episode
    env, clone = used_env_and_copy(env_id, scenario, how, wrapped, seed=1, n=3)
    obs, info = env.reset(seed=3)
    obs_c, info_c = clone.reset(seed=3)
    assert np.array_equal(obs, obs_c)
    assert info.keys() == info_c.keys()
    assert all(np.array_equal(info[key], info_c[key]) for key in info)
    assert_same(rollout(env, steps(env_id), seed=4), rollout(clone, steps(env_id), seed=4))
    env.close()
    clone.close()


@every_copy
def test_copy_continues_mid_episode(env_id: str, scenario: str, how: str, wrapped: bool) -> None:
    env, clone = used_env_and_copy(env_id, scenario, how, wrapped, seed=5, n=4)
    assert_same(rollout(env, steps(env_id), seed=7), rollout(clone, steps(env_id), seed=7))
    env.close()
    clone.close()


def test_named_wall_families_pickle() -> None:
    """Every named wall family is a picklable object; a copy draws the same curve."""
    from tcl_gym.envs.wall_follow import WALL_FAMILIES

    for name, family in WALL_FAMILIES.items():
        clone = pickle.loads(pickle.dumps(family))
        a = family(np.random.default_rng(0))
        b = clone(np.random.default_rng(0))
        assert np.array_equal(a.points, b.points) and a.name == b.name, name


@pytest.mark.parametrize("env_id", ENV_IDS_PANDA)
def test_panda_copy_after_render(env_id: str) -> None:
    """A rendering Panda env copies (its renderer is not copied) and the copy renders."""
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    try:
        env.render()
    except RuntimeError as exc:
        if "OpenGL" not in str(exc):
            raise
        pytest.skip(f"no OpenGL backend here: {exc}")
    for how, copier in COPIERS.items():
        clone = copier(env)
        assert_same(rollout(env, 2, seed=8), rollout(clone, 2, seed=8))
        frame, frame_c = env.render(), clone.render()
        assert isinstance(frame, np.ndarray) and np.array_equal(frame, frame_c), how
        clone.close()
    env.close()
