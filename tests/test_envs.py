"""The shared contract of every 2D environment, over every registered id and scenario."""

from __future__ import annotations

import inspect
import re
import subprocess
import sys
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tcl_gym
from tcl_gym.experts import make_expert, make_greedy

from .conftest import SCENARIO_IDS, SCENARIOS


def rollout(env: gym.Env[Any, Any], seed: int, steps: int) -> dict[str, list[Any]]:
    """Random actions from a seeded action space; resets on episode end."""
    env.action_space.seed(seed)
    obs, info = env.reset(seed=seed)
    out: dict[str, list[Any]] = {"obs": [obs], "act": [], "rew": [], "info": [info], "done": []}
    for _ in range(steps):
        act = env.action_space.sample()
        obs, rew, term, trunc, info = env.step(act)
        out["obs"].append(obs)
        out["act"].append(act)
        out["rew"].append(rew)
        out["info"].append(info)
        out["done"].append(term or trunc)
        if term or trunc:
            obs, info = env.reset()
            out["obs"].append(obs)
            out["info"].append(info)
    return out


def test_registered() -> None:
    for env_id in tcl_gym.ENV_IDS_2D:
        spec = gym.spec(env_id)
        assert spec.max_episode_steps == tcl_gym.EPISODE_STEPS
        assert isinstance(spec.entry_point, str)


def test_gymnasium_check_env(scenario: tuple[str, str, dict[str, Any]]) -> None:
    env_id, _, kwargs = scenario
    env = gym.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)


def test_sb3_check_env(scenario: tuple[str, str, dict[str, Any]]) -> None:
    env_id, _, kwargs = scenario
    env = gym.make(env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True)


def test_determinism(scenario: tuple[str, str, dict[str, Any]]) -> None:
    env_id, _, kwargs = scenario
    a = rollout(gym.make(env_id, **kwargs), seed=3, steps=150)
    b = rollout(gym.make(env_id, **kwargs), seed=3, steps=150)
    np.testing.assert_array_equal(np.array(a["obs"]), np.array(b["obs"]))
    assert a["rew"] == b["rew"]
    assert [i["cost"] for i in a["info"]] == [i["cost"] for i in b["info"]]
    # A different seed gives a different episode.
    c = rollout(gym.make(env_id, **kwargs), seed=4, steps=150)
    assert not np.array_equal(np.array(a["obs"][:50]), np.array(c["obs"][:50]))


def test_info_keys_and_types(scenario: tuple[str, str, dict[str, Any]]) -> None:
    env_id, _, kwargs = scenario
    env = gym.make(env_id, **kwargs)
    out = rollout(env, seed=0, steps=120)
    for info in out["info"]:
        assert isinstance(info["cost"], float) and info["cost"] in (0.0, 1.0)
        assert isinstance(info["is_success"], bool)
        assert isinstance(info["goal_reached"], bool)
        assert not info["is_success"] or info["goal_reached"]
    step_infos = [i for i in out["info"] if "reward_goal" in i]
    assert len(step_infos) == len(out["rew"])
    for rew, info in zip(out["rew"], step_infos, strict=True):
        # The reward terms sum to the reward exactly.
        assert info["reward_goal"] + info["reward_distance"] == rew


def test_batched_functions_match_stepping(scenario: tuple[str, str, dict[str, Any]]) -> None:
    env_id, _, kwargs = scenario
    env = gym.make(env_id, **kwargs)
    unwrapped = env.unwrapped
    env.action_space.seed(1)
    env.reset(seed=1)
    next_obs, acts, rews, costs = [], [], [], []
    policy = make_greedy(env)  # visits the constraint region, so costs of 1 appear
    obs = env.reset(seed=1)[0]
    for t in range(200):
        act = policy(obs) if t % 2 else env.action_space.sample()
        obs, rew, term, trunc, info = env.step(act)
        next_obs.append(obs)
        acts.append(act)
        rews.append(rew)
        costs.append(info["cost"])
        if term or trunc:
            obs, _ = env.reset()
    o, a = np.array(next_obs), np.array(acts)
    np.testing.assert_array_equal(unwrapped.task_reward(o, a), np.array(rews))
    np.testing.assert_array_equal(unwrapped.cost(o, a), np.array(costs))
    assert np.mean(costs) > 0.0, "the sampled rollout never entered the constraint region"
    feats = unwrapped.task_features(o)
    assert feats.shape[0] == len(o) and feats.ndim == 2
    # Batches of any leading shape.
    assert unwrapped.cost(o.reshape(20, 10, -1), a.reshape(20, 10, -1)).shape == (20, 10)


@pytest.mark.parametrize("scenario", SCENARIOS, ids=SCENARIO_IDS)
def test_cost_reads_only_the_declared_constraint_features(
    scenario: tuple[str, str, dict[str, Any]],
) -> None:
    # FC reads `constraint_feature_indices` by default (TCL only when a user passes them): the
    # declared features
    # must be enough to tell a violation, so swapping every other component between
    # observations leaves the true cost unchanged.
    env_id, _, kwargs = scenario
    env = gym.make(env_id, **kwargs)
    unwrapped = env.unwrapped
    declared = list(type(unwrapped).constraint_feature_indices)
    assert declared, f"{env_id} declares no constraint features"
    policy = make_greedy(env)  # visits the constraint region
    env.action_space.seed(3)
    obs, _ = env.reset(seed=3)
    next_obs, acts = [], []
    for t in range(200):
        act = policy(obs) if t % 2 else env.action_space.sample()
        obs, _, term, trunc, _ = env.step(act)
        next_obs.append(obs)
        acts.append(act)
        if term or trunc:
            obs, _ = env.reset()
    o, a = np.array(next_obs), np.array(acts)
    cost = unwrapped.cost(o, a)
    assert 0.0 < cost.mean() < 1.0, "the rollout should hold both valid and violating steps"
    others = [i for i in range(o.shape[1]) if i not in declared]
    swapped = o.copy()
    swapped[:, others] = o[np.random.default_rng(0).permutation(len(o))][:, others]
    np.testing.assert_array_equal(unwrapped.cost(swapped, a), cost)


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_bad_actions_raise(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    for bad in (np.zeros(3), np.zeros((1, 2)), np.array([np.nan, 0.0]), np.array([np.inf, 0.0])):
        with pytest.raises(ValueError, match="action"):
            env.step(bad)
    with pytest.raises(ValueError, match="action"):
        env.step("left")
    # Out-of-box actions are clipped, not rejected.
    env.step(np.array([5.0, -5.0]))


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_batched_functions_reject_bad_shapes(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    with pytest.raises(ValueError, match="obs"):
        env.cost(np.zeros((4, 99)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="obs"):
        env.task_features(np.zeros((4, 99)))


BAD_KWARGS = [
    ("TCL/TrayCarry-v0", {"object": "teapot"}),
    ("TCL/TrayCarry-v0", {"start_goal": "sideways"}),
    ("TCL/TrayCarry-v0", {"object": {"parts": [[(0.0, 0.0), (0.1, 0.0)]], "density": 1.0}}),
    ("TCL/TrayCarry-v0", {"object": {"parts": [[(0.0, 0.0), (0.1, 0.0), (0.2, 0.0)]]}}),
    ("TCL/TrayCarry-v0", {"object": {"parts": [[(0, 0), (0.1, 0), (0.02, 0.02), (0, 0.1)]]}}),
    ("TCL/TrayCarry-v0", {"object": {"parts": [[(0, 0), (0.1, 0), (np.nan, 0.1)]]}}),
    ("TCL/WallFollow-v0", {"wall": "zigzag"}),
    ("TCL/WallFollow-v0", {"wall": [[0.0, 0.0]]}),
    ("TCL/WallFollow-v0", {"wall": [[0.0, 0.0], [0.0, 1.0], [-1.0, 2.0]]}),
    ("TCL/WallFollow-v0", {"wall": lambda x: np.log(x - 10.0)}),
    ("TCL/Wipe-v0", {"surface": "bumpy"}),
    ("TCL/Wipe-v0", {"surface": [[0.0, np.inf], [1.0, 0.0]]}),
]


@pytest.mark.parametrize(("env_id", "kwargs"), BAD_KWARGS)
def test_bad_constructor_arguments_raise(env_id: str, kwargs: dict[str, Any]) -> None:
    with pytest.raises(ValueError):
        env = gym.make(env_id, **kwargs)
        env.reset(seed=0)


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_step_and_render_need_a_reset(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array").unwrapped  # no OrderEnforcing wrapper
    act = env.action_space.sample()
    with pytest.raises(gym.error.ResetNeeded, match=r"reset\(\) before step"):
        env.step(act)
    with pytest.raises(gym.error.ResetNeeded, match=r"reset\(\) before render"):
        env.render()
    env.reset(seed=0)
    env.step(act)
    assert env.render() is not None
    env.close()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(act)
    env.reset(seed=0)  # a reset after close starts over
    env.step(act)


def test_reset_checks_hold_under_python_optimisations() -> None:
    # `python -O` strips asserts: the checks must be real ones.
    code = (
        "import gymnasium as gym, tcl_gym\n"
        "for env_id in tcl_gym.ENV_IDS_2D:\n"
        "    env = gym.make(env_id).unwrapped\n"
        "    try:\n"
        "        env.step(env.action_space.sample())\n"
        "    except gym.error.ResetNeeded:\n"
        "        continue\n"
        "    raise SystemExit(f'{env_id} stepped before reset()')\n"
    )
    subprocess.run([sys.executable, "-O", "-c", code], check=True, timeout=120)


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), extreme=st.booleans())
def test_random_long_episodes_stay_in_space(env_id: str, seed: int, extreme: bool) -> None:
    env = gym.make(env_id, max_episode_steps=400)
    space = env.observation_space
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    assert space.contains(obs)
    for _ in range(400):
        # Bang-bang actions (and beyond the box) stress the physics more than uniform ones.
        act = rng.choice([-3.0, 3.0], size=2) if extreme else env.action_space.sample()
        obs, _, term, trunc, _ = env.step(act)
        assert space.contains(obs), f"{obs} outside {space}"
        if term or trunc:
            obs, _ = env.reset()
            assert space.contains(obs)


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_render_rgb_array(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray) and frame.dtype == np.uint8
    assert frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 5.0, "the frame is blank"
    # A violation changes the picture (orange highlight).
    policy = make_greedy(env)
    obs, info = env.reset(seed=0)
    for _ in range(100):
        obs, _, term, trunc, info = env.step(policy(obs))
        if info["cost"] > 0 or term or trunc:
            break
    assert info["cost"] > 0, "greedy policy produced no violation to draw"
    violating = env.render()
    assert violating is not None
    orange = np.all(np.abs(violating.astype(int) - (255, 140, 0)) < 30, axis=-1)
    assert orange.sum() > 50


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_record_video(env_id: str, tmp_path: Any) -> None:
    pytest.importorskip("moviepy")
    env = gym.make(env_id, render_mode="rgb_array", max_episode_steps=20)
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda _: True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_scripted_expert_succeeds(env_id: str) -> None:
    env = gym.make(env_id)
    policy = make_expert(env)
    successes, violations = 0, 0
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        state, start = None, True
        done = False
        while not done:
            act, state = policy.predict(obs, state, episode_start=np.array([start]))
            start = False
            obs, _, term, trunc, info = env.step(act)
            violations += int(info["cost"] > 0)
            done = term or trunc
        successes += int(info["is_success"])
    assert successes >= 4, f"expert succeeded in {successes}/5 episodes"
    assert violations <= 2


def test_scenario_ids_cover_paper_grid() -> None:
    names = set(SCENARIO_IDS)
    assert {"TrayCarry-v0-demo", "WallFollow-v0-demo", "Wipe-v0-demo"} <= names
    assert sum(n.startswith("TrayCarry") for n in names) >= 6  # 3 objects x 2 conditions
    assert len(SCENARIOS) == len(names)


def test_env_class_without_making_an_env() -> None:
    from tcl_gym import env_class
    from tcl_gym.envs.tray_carry import TrayCarryEnv

    assert env_class("TCL/TrayCarry-v0") is TrayCarryEnv
    assert "T-random" in env_class("TCL/TrayCarry-v0").scenarios
    with pytest.raises(ValueError, match="Unknown env id 'TCL/Moon-v0'; tcl_gym registers"):
        env_class("TCL/Moon-v0")


@pytest.mark.parametrize("env_id", (*tcl_gym.ENV_IDS_2D, *tcl_gym.ENV_IDS_PANDA))
def test_report_declarations_name_the_env_s_scenarios(env_id: str) -> None:
    cls = tcl_gym.env_class(env_id)
    assert cls.trajectory_scenario in cls.scenarios and cls.trajectory_scenario != "demo"
    if cls.success_grid:  # the report's cells read these two keyword arguments
        assert all(set(kwargs) <= {"object", "start_goal"} for kwargs in cls.scenarios.values())


def _numeric_parameters(env_id: str) -> list[tuple[str, str]]:
    """``(name, annotation)`` of every number or number-tuple argument of the env class."""
    parameters = inspect.signature(tcl_gym.env_class(env_id).__init__).parameters
    return [
        (name, str(p.annotation))
        for name, p in parameters.items()
        if p.annotation in ("float", "int") or str(p.annotation).startswith("tuple[float")
    ]


NOT_NUMBERS: dict[str, list[Any]] = {
    "float": ["0.1", None, True, float("nan"), float("inf")],
    "int": ["10", None, True, 10.5],
    "tuple": ["ab", None, (0.1,), (None, 0.1, 0.2, 0.3)],
}
NUMERIC_ARGUMENTS = [
    (env_id, name, bad)
    for env_id in (*tcl_gym.ENV_IDS_2D, *tcl_gym.ENV_IDS_PANDA)
    for name, annotation in _numeric_parameters(env_id)
    for bad in NOT_NUMBERS[annotation.split("[")[0]]
]


def test_every_env_has_numeric_arguments_to_check() -> None:
    counts = {env_id: len(_numeric_parameters(env_id)) for env_id in tcl_gym.ENV_IDS_2D}
    counts |= {env_id: len(_numeric_parameters(env_id)) for env_id in tcl_gym.ENV_IDS_PANDA}
    assert all(count >= 8 for count in counts.values()), counts


@pytest.mark.parametrize(
    ("env_id", "name", "bad"),
    NUMERIC_ARGUMENTS,
    ids=[f"{env_id}-{name}-{bad!r}" for env_id, name, bad in NUMERIC_ARGUMENTS],
)
def test_a_non_number_argument_is_named_in_a_value_error(env_id: str, name: str, bad: Any) -> None:
    """A string, ``None``, ``bool``, NaN or a wrong-length tuple: ``ValueError`` naming it,
    never a ``TypeError`` from a comparison deep in the constructor."""
    with pytest.raises(ValueError, match=re.escape(name)):
        tcl_gym.env_class(env_id)(**{name: bad})
