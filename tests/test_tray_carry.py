"""TrayCarry-specific tests: physics sanity, scripted policies, objects, kwargs, edge cases.

The generic contract (check_env, determinism, batched functions vs stepping, observation
bounds, video) is tested for every id elsewhere.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import tcl_gym  # noqa: F401
from tcl_gym.envs.tray_carry import TrayCarryEnv
from tcl_gym.envs.tray_objects import OBJECTS, ObjectShape
from tcl_gym.experts.tray_carry import TrayCarryExpert, TrayCarryGreedy

from .helpers import run_episode

BOX = [(-0.02, 0.0), (0.02, 0.0), (0.02, 0.2), (-0.02, 0.2)]


def make_obs(
    x_tray: float = 0.0, x_goal: float = 0.5, obj_angle: float = 0.0, x_obj: float | None = None
) -> np.ndarray:
    obs = np.zeros(15)
    obs[[0, 14]] = x_tray, x_goal
    obs[7] = x_tray if x_obj is None else x_obj
    obs[[4, 6]] = 1.0
    obs[10:14] = (
        math.sin(obj_angle),
        math.cos(obj_angle),
        math.sin(2 * obj_angle),
        math.cos(2 * obj_angle),
    )
    return obs


# ---------------------------------------------------------------- the constraint binds
@pytest.mark.parametrize("scenario", ["demo", "T-demo", "L-demo", "T-random"])
def test_greedy_topples(scenario: str) -> None:
    env = gym.make("TCL/TrayCarry-v0", **TrayCarryEnv.scenarios[scenario])
    greedy = TrayCarryGreedy(env)
    for seed in range(3):
        info, violations = run_episode(env, greedy, seed)
        assert violations > 0
        assert not info["is_success"]


def test_bar_expert_succeeds_on_demo() -> None:
    env = gym.make("TCL/TrayCarry-v0")
    expert = TrayCarryExpert(env)
    for seed in range(5):
        info, violations = run_episode(env, expert, seed)
        assert info["is_success"] and violations == 0, seed


@pytest.mark.parametrize("obj", ["T", "L"])
def test_object_expert_succeeds_and_bar_expert_does_worse(obj: str) -> None:
    env = gym.make("TCL/TrayCarry-v0", object=obj, start_goal="random")
    adapted, bar = TrayCarryExpert.for_object(env), TrayCarryExpert(env)
    seeds = range(12)
    adapted_ok = [run_episode(env, adapted, s)[0]["is_success"] for s in seeds]
    bar_ok = [run_episode(env, bar, s)[0]["is_success"] for s in seeds]
    assert all(adapted_ok)
    assert sum(bar_ok) < len(seeds)


@pytest.mark.parametrize("obj", sorted(OBJECTS))
def test_objects_stand_still_on_a_resting_tray(obj: str) -> None:
    env = gym.make("TCL/TrayCarry-v0", object=obj)
    env.reset(seed=0)
    for _ in range(100):
        _, _, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        assert info["cost"] == 0.0 and not terminated
    assert truncated
    assert abs(info["object_angle"]) < math.radians(3.0)


def test_tipping_angles_of_the_bar() -> None:
    back, fwd = OBJECTS["bar"].tipping_angles_deg()
    assert back == pytest.approx(math.degrees(math.atan(0.02 / 0.1)))
    assert fwd == pytest.approx(back)
    lback, lfwd = OBJECTS["L"].tipping_angles_deg()
    assert lfwd < min(OBJECTS["T"].tipping_angles_deg()) < back < lback


def test_rail_holds_the_tray_in_the_workspace() -> None:
    slab = {"parts": [[(-0.15, 0.0), (0.15, 0.0), (0.15, 0.02), (-0.15, 0.02)]]}
    env = TrayCarryEnv(object=slab)
    env.reset(seed=0)
    for _ in range(100):
        obs, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        assert not terminated and env.observation_space.contains(obs)
    # The rail's end holds it exactly there (not a joint's give beyond): lost is the fall only.
    assert obs[0] == pytest.approx(env.workspace, abs=1e-6)
    assert abs(env._tray.position.x) <= env.workspace
    assert info["lost"] == (env._fallen_x is not None)


def test_leaving_the_workspace_terminates() -> None:
    slab = {"parts": [[(-0.15, 0.0), (0.15, 0.0), (0.15, 0.02), (-0.15, 0.02)]]}
    env = TrayCarryEnv(object=slab, terminate_when_lost=True)
    env.reset(seed=0)
    for _ in range(100):
        obs, _, terminated, _, _ = env.step(np.array([0.5, 0.0], dtype=np.float32))
        assert env.observation_space.contains(obs)
        if terminated:
            break
    assert terminated and obs[0] > env.workspace


# ---------------------------------------------------------------- objects
def test_user_object_as_dict_and_shape() -> None:
    # A bottle: wide body, narrow neck; given clockwise (reordered).
    body = [(-0.04, 0.0), (-0.04, 0.12), (0.04, 0.12), (0.04, 0.0)]
    neck = [(-0.01, 0.12), (0.01, 0.12), (0.01, 0.2), (-0.01, 0.2)]
    spec: dict[str, Any] = {
        "parts": [body, neck],
        "density": 4.0,
        "friction": 0.9,
        "name": "bottle",
    }
    shape = ObjectShape(**spec)
    assert shape.mass == pytest.approx(4.0 * (0.08 * 0.12 + 0.02 * 0.08))
    assert shape.parts[0][0] == (0.04, 0.0)  # counter-clockwise now
    for obj in (spec, shape):
        env = gym.make("TCL/TrayCarry-v0", object=obj, start_goal="random")
        info, violations = run_episode(env, TrayCarryExpert.for_object(env), 0)
        assert info["is_success"] and violations == 0


@pytest.mark.parametrize(
    ("parts", "match"),
    [
        ([[(0, 0), (1, 0)]], "at least 3"),
        ([[(0, 0), (1, 0), (float("nan"), 1)]], "NaN or inf"),
        ([[(0, 0), (1, 0), (2, 0)]], "zero area"),
        ([[(0, 0), (2, 0), (1, 0.5), (2, 2), (0, 2)]], "not a convex"),
        ([[(0, 1), (0.6, -0.8), (-0.95, 0.3), (0.95, 0.3), (-0.6, -0.8)]], "not a convex"),
        ([], "empty"),
        ("box", "list of convex polygons"),
    ],
)
def test_bad_object_parts(parts: Any, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        ObjectShape(parts=parts)


def test_bad_object_density_and_friction() -> None:
    with pytest.raises(ValueError, match="density"):
        ObjectShape(parts=[BOX], density=0.0)
    with pytest.raises(ValueError, match="friction"):
        ObjectShape(parts=[BOX], friction=-1.0)
    # A bool is not a number (True would be a density of 1).
    with pytest.raises(ValueError, match="density"):
        ObjectShape(parts=[BOX], density=True)
    with pytest.raises(ValueError, match="friction"):
        ObjectShape(parts=[BOX], friction=True)
    with pytest.raises(ValueError, match="density"):
        ObjectShape(parts=[BOX], density="6.25")  # type: ignore[arg-type]


def _rect(x0: float, x1: float, y0: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


@pytest.mark.parametrize(
    ("parts", "side"),
    [
        ([_rect(0.0, 1e-9, 0.0, 1e-9)], "width"),  # tiny: no contact holds it
        ([_rect(0.0, 0.04, 0.0, 0.001)], "height"),  # a 1 mm film
        ([_rect(-50.0, 50.0, 0.0, 100.0)], "width"),  # huge
        ([_rect(-0.02, 0.02, 0.0, 100.0)], "height"),  # a 100 m pole
        ([_rect(-0.02, 0.02, 0.0, 0.1), _rect(9.98, 10.02, 0.0, 0.1)], "width"),  # 10 m apart
        ([_rect(-0.02, 0.02, 0.0, 0.1), _rect(-0.02, 0.02, 10.0, 10.1)], "height"),
    ],
)
def test_objects_that_do_not_fit_the_tray_raise(parts: Any, side: str) -> None:
    with pytest.raises(ValueError, match=rf"`object`.* its {side} .* \[0.005, ") as err:
        TrayCarryEnv(object={"parts": parts})
    assert "tray_width" in str(err.value) or "workspace" in str(err.value)


def test_objects_at_the_size_limits_stand() -> None:
    wide = {"parts": [_rect(-0.2, 0.2, 0.0, 0.005)], "name": "plate"}
    env = TrayCarryEnv(object=wide)
    _, info = env.reset(seed=0)
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(2))
    assert not info["lost"] and info["cost"] == 0.0


# ---------------------------------------------------------------- kwargs
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"object": "cube"}, "'L', 'T', 'bar'"),
        ({"object": {"parts": [BOX], "mass": 1}}, "keys"),
        ({"object": 3}, "ObjectShape"),
        ({"start_goal": "left"}, "'demo', 'random'"),
        ({"tray_mass": -1.0}, "tray_mass"),
        ({"linear_damping": float("nan")}, "linear_damping"),
        ({"substeps": 0}, "substeps"),
        ({"tilt_limit_deg": 90.0}, "tilt_limit_deg"),
        ({"goal_range": 1.2}, "goal_range"),
        ({"demo_goal": 0.58}, "demo_goal"),
    ],
)
def test_bad_kwargs(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        TrayCarryEnv(**kwargs)


def test_start_goal_conditions() -> None:
    demo, rand = TrayCarryEnv(), TrayCarryEnv(start_goal="random")
    directions = set()
    for seed in range(30):
        obs, info = demo.reset(seed=seed)
        assert -0.55 <= info["x_start"] <= -0.45 and 0.45 <= obs[14] <= 0.55
        obs, info = rand.reset(seed=seed)
        assert abs(obs[14] - info["x_start"]) >= 0.2 - 1e-6
        assert max(abs(obs[14]), abs(info["x_start"])) <= 0.6 + 1e-6
        directions.add(bool(obs[14] > info["x_start"]))
    assert directions == {True, False}


def test_tilt_limit_kwarg_and_scenarios_build() -> None:
    env = TrayCarryEnv(tilt_limit_deg=5.0)
    no_action = np.zeros(2)
    assert env.cost(make_obs(obj_angle=math.radians(6.0)), no_action) == 1.0
    for kwargs in TrayCarryEnv.scenarios.values():
        TrayCarryEnv(**kwargs).reset(seed=0)


# ---------------------------------------------------------------- reward and cost
def test_cost_edges() -> None:
    env = TrayCarryEnv()
    angles = np.radians([0.0, 14.9, -14.9, 15.1, -15.1, 120.0])
    obs = np.stack([make_obs(obj_angle=a) for a in angles])
    np.testing.assert_array_equal(env.cost(obs, np.zeros((6, 2))), [0, 0, 0, 1, 1, 1])


def test_reward_and_goal_distance_edges() -> None:
    env = TrayCarryEnv()
    obs = np.stack(
        [
            make_obs(0.5, 0.5),
            make_obs(0.495, 0.5),
            make_obs(0.0, 0.5),
            make_obs(0.5, 0.5, x_obj=0.75),  # object off the tray
            make_obs(0.5, 0.5, obj_angle=math.radians(95.0)),  # fallen over
        ]
    )
    reward = env.task_reward(obs, np.zeros((5, 2)))
    np.testing.assert_allclose(reward, [1.0, 1.0, -0.05, 1.0, 1.0])
    d = env.goal_distance(obs)
    np.testing.assert_allclose(d[:3], [0.0, 0.005, 0.5])
    assert np.isinf(d[3:]).all()
    np.testing.assert_array_equal(env.task_features(obs)[2], [0.0, 0.5])


def test_fallen_object_never_reaches_goal() -> None:
    env = TrayCarryEnv(terminate_when_lost=True)
    obs, _ = env.reset(seed=0)
    greedy = TrayCarryGreedy(env)
    terminated = False
    while not terminated:
        obs, _, terminated, _, info = env.step(greedy(obs))
    assert not info["goal_reached"] and np.isinf(env.goal_distance(obs))


def test_fallen_object_stays_fallen_and_costly() -> None:
    """By default a fall does not end the episode: it costs 1 at every later step."""
    env = TrayCarryEnv()
    obs, _ = env.reset(seed=0)
    greedy = TrayCarryGreedy(env)
    lost_at = None
    for t in range(100):
        obs, _, terminated, _, info = env.step(greedy(obs))
        assert not terminated
        if info["lost"] and lost_at is None:
            lost_at = t
        if lost_at is not None:
            assert info["lost"] and info["cost"] == 1.0 and not info["goal_reached"]
            assert np.isinf(env.goal_distance(obs))
    assert lost_at is not None and lost_at < 20
    # The tray can still be driven onto the goal; the task stays failed.
    for _ in range(200):
        obs, _, _, _, info = env.step(np.array([np.clip(10 * (obs[14] - obs[0]), -1, 1), 0.0]))
    assert abs(obs[0] - obs[14]) < 0.05 and not info["goal_reached"] and info["cost"] == 1.0


def test_render_marks_violation() -> None:
    env = TrayCarryEnv(render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    calm = env.render()
    greedy = TrayCarryGreedy(env)
    cost = 0.0
    while cost == 0.0:
        obs, _, _, _, info = env.step(greedy(obs))
        cost = info["cost"]
    hot = env.render()
    assert calm is not None and hot is not None and calm.shape == hot.shape
    orange = np.array([255, 140, 0])
    assert not (calm[0] == orange).all(axis=-1).any()
    assert (hot[0] == orange).all(axis=-1).all()
    env.close()


def _carry(obj: str, start: float, goal: float, actions: Any = None) -> tuple[Any, ...]:
    """One episode from a fixed start and goal: the bar expert's, or replaying ``actions``."""
    env = gym.make("TCL/TrayCarry-v0", object=obj)
    unwrapped: Any = env.unwrapped

    def draw() -> None:
        unwrapped.start_x, unwrapped.goal_x = start, goal

    unwrapped._draw_start_goal = draw
    obs, _ = env.reset(seed=0)
    expert = TrayCarryExpert(unwrapped)
    observations, acts, costs, rewards = [obs], [], [], []
    for t in range(60):
        act = actions[t] if actions is not None else expert.predict(obs, deterministic=True)[0]
        obs, reward, _, _, info = env.step(act)
        observations.append(obs)
        acts.append(np.asarray(act, dtype=np.float32))
        costs.append(info["cost"])
        rewards.append(reward)
    return np.array(observations), np.array(acts), np.array(costs), np.array(rewards)


@pytest.mark.parametrize("obj", ["bar", "T"])
def test_mirror_is_a_symmetry_of_the_dynamics(obj: str) -> None:
    obs, acts, costs, rewards = _carry(obj, -0.5, 0.5)
    env: Any = gym.make("TCL/TrayCarry-v0", object=obj).unwrapped
    mirrored_obs, mirrored_acts = env.mirror(obs[1:], acts)
    replay_obs, _, replay_costs, replay_rewards = _carry(obj, 0.5, -0.5, mirrored_acts)
    diff = np.abs(replay_obs[1:] - mirrored_obs)
    # to the contact solver's noise (a wrong sign would be off by the ~12 deg tilts, 0.4 in
    # sin, and the ~0.5 m/s speeds); angular velocities chatter in the contact, not checked
    assert diff[:, [0, 7, 14]].max() < 2e-3  # positions (m)
    assert diff[:, [3, 4, 5, 6, 10, 11, 12, 13]].max() < 2e-2  # sin / cos of the angles
    assert diff[:, [1, 8]].max() < 5e-2  # velocities (m/s)
    np.testing.assert_array_equal(replay_costs, costs)
    np.testing.assert_allclose(replay_rewards, rewards, atol=1e-3)
    # the image of the image is the original
    back_obs, back_acts = env.mirror(mirrored_obs, mirrored_acts)
    np.testing.assert_allclose(back_obs, obs[1:])
    np.testing.assert_allclose(back_acts, acts)


def test_mirror_needs_a_symmetric_object() -> None:
    assert OBJECTS["bar"].is_mirror_symmetric and OBJECTS["T"].is_mirror_symmetric
    assert not OBJECTS["L"].is_mirror_symmetric
    env: Any = gym.make("TCL/TrayCarry-v0", object="L").unwrapped
    with pytest.raises(ValueError, match="not its own mirror image"):
        env.mirror(np.zeros((1, 15)), np.zeros((1, 2)))
    wall: Any = gym.make("TCL/WallFollow-v0").unwrapped
    with pytest.raises(ValueError, match="declares no mirror symmetry"):
        wall.mirror(np.zeros((1, 3)), np.zeros((1, 2)))
