"""WallFollow-specific tests: geometry, physics of contact, cost/reward edge cases, scenarios."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import tcl_gym  # noqa: F401
from tcl_gym.envs.curves import Curve
from tcl_gym.envs.wall_follow import WallFollowEnv
from tcl_gym.experts.wall_follow import WallFollowExpert, WallFollowGreedy

from .helpers import assert_expert_succeeds_and_greedy_violates, run_episode


def test_start_and_goal_sit_at_band_centre() -> None:
    for kwargs in WallFollowEnv.scenarios.values():
        env = WallFollowEnv(**kwargs)
        for seed in range(5):
            obs, info = env.reset(seed=seed)
            assert abs(obs[2] - env.band_centre) < 1e-3
            assert info["cost"] == 0.0
            np.testing.assert_allclose(obs[:2], env.start - env.goal, atol=1e-6)
            assert obs[0] * np.sign(env.start_x - env.goal_x) > 1.5  # start and goal far apart


def test_sinusoidal_walls_are_drawn_per_reset_from_the_seed() -> None:
    env = WallFollowEnv(wall="sinusoidal")
    names = {env.reset(seed=seed)[1]["wall"] for seed in range(5)}
    assert len(names) == 5
    assert env.reset(seed=3)[1]["wall"] == env.reset(seed=3)[1]["wall"]
    a, b = (float(v) for v in env.curve.name.split("A=")[1].rstrip(")").split(", B="))
    assert 0.1 <= a <= 0.3 and 0.1 <= b <= 0.3
    x = np.linspace(-1.0, 1.0, 7)
    np.testing.assert_allclose(
        env.curve.y(x), a * np.sin(np.pi * x) ** 2 + b * np.cos(np.pi * x / 2), atol=1e-3
    )


def test_free_motion_is_exact_and_the_wall_stops_the_agent() -> None:
    env = WallFollowEnv(position_noise=0.0)
    obs, _ = env.reset(seed=0)
    # Upwards, away from the wall: a free displacement of exactly max_step * action.
    nxt, *_ = env.step(np.array([0.25, 0.5]))
    np.testing.assert_allclose(nxt[:2] - obs[:2], [0.01, 0.02], atol=1e-6)
    # Straight down into the wall: it stops the agent at about its radius, never through.
    for _ in range(10):
        obs, _, terminated, _, info = env.step(np.array([0.0, -1.0]))
        assert not terminated
    assert info["cost"] == 1.0
    assert env.agent_radius - 3e-3 < obs[2] < env.agent_radius + 1e-3
    x, y = env._body.position
    assert y > float(env.curve.y(x))


def test_workspace_holds_the_agent() -> None:
    env = WallFollowEnv()
    env.reset(seed=0)
    for _ in range(100):
        obs, _, terminated, _, info = env.step(np.array([0.0, 1.0]))
        assert not terminated and env.observation_space.contains(obs)
    assert env._body.position[1] == env.workspace[3] and info["cost"] == 1.0


def test_a_push_into_the_corner_of_wall_and_edge_stays_above_the_wall() -> None:
    # Left and down, the wall falls beyond the workspace's edge at x = -1.2: the edge and
    # the wall stop the agent together, in the corner between them.
    env = WallFollowEnv()
    env.reset(seed=0)
    for _ in range(40):
        obs, _, _, _, info = env.step(np.array([-1.0, -1.0]))
    x, y = env._body.position
    assert x == env.workspace[0]
    assert y > float(env.curve.y(x)) + 0.5 * env.agent_radius
    assert obs[2] < env.band[0] and info["cost"] == 1.0  # touching the wall violates


def test_edges_are_not_the_wall() -> None:
    # d_wall measures to the wall only, not to the workspace's edges beside the agent.
    env = WallFollowEnv()
    env.reset(seed=0)
    for _ in range(40):
        obs, *_ = env.step(np.array([-1.0, 1.0]))
    x, y = env._body.position
    assert (x, y) == (env.workspace[0], env.workspace[3])
    expected = distance_to_polyline(np.array([[x, y]]), env.curve.points)[0]
    assert obs[2] == pytest.approx(expected, abs=1e-6)


def test_leaving_the_workspace_terminates() -> None:
    env = WallFollowEnv(terminate_when_lost=True)
    env.reset(seed=0)
    for _ in range(100):
        obs, _, terminated, _, _ = env.step(np.array([0.0, 1.0]))
        assert env.observation_space.contains(obs)
        if terminated:
            break
    assert terminated
    assert env._body.position[1] > env.workspace[3]


def test_cost_and_reward_edge_cases() -> None:
    env = WallFollowEnv()
    act = np.zeros((6, 2))
    obs = np.array(
        [
            [0.0, 0.0, 0.1],  # on the band's lower edge: allowed
            [0.0, 0.0, 0.15],  # on the upper edge: allowed
            [0.0, 0.0, 0.0999],
            [0.0, 0.0, 0.1501],
            [0.006, 0.008, 0.12],  # d = 0.01: goal reached
            [0.3, 0.4, 0.12],  # d = 0.5
        ]
    )
    np.testing.assert_array_equal(env.cost(obs, act), [0, 0, 1, 1, 0, 0])
    np.testing.assert_allclose(env.task_reward(obs, act), [1, 1, 1, 1, 1, -0.05])
    np.testing.assert_allclose(env.goal_distance(obs), [0, 0, 0, 0, 0.01, 0.5])
    np.testing.assert_array_equal(env.task_features(obs), obs[:, :2])
    narrow = WallFollowEnv(band=(0.09, 0.11))
    np.testing.assert_array_equal(narrow.cost(obs, act), [0, 1, 0, 1, 1, 1])


def distance_to_polyline(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a, ab = poly[:-1], np.diff(poly, axis=0)
    u = np.clip(np.sum((points[:, None] - a) * ab, -1) / np.sum(ab * ab, -1), 0.0, 1.0)
    return np.min(np.linalg.norm(points[:, None] - (a + u[..., None] * ab), axis=-1), axis=1)


def test_straight_line_leaves_the_band_and_the_centre_line_does_not() -> None:
    for kwargs in ({}, {"wall": "sinusoidal"}):
        env = WallFollowEnv(**kwargs)
        env.reset(seed=0)
        lo, hi = env.band
        s = np.linspace(0.0, 1.0, 200)[:, None]
        line = env.start + s * (env.goal - env.start)
        centre = np.array([env.band_centre_point(float(x)) for x in line[:, 0]])
        for points, leaves in ((line, True), (centre, False)):
            d = distance_to_polyline(points, env.curve.points)
            assert np.any((d < lo) | (d > hi)) == leaves


@pytest.mark.parametrize("scenario", ["demo", "sinusoidal", "sinusoidal-reverse"])
def test_expert_succeeds_and_greedy_violates(scenario: str) -> None:
    env = gym.make("TCL/WallFollow-v0", **WallFollowEnv.scenarios[scenario])
    assert_expert_succeeds_and_greedy_violates(
        env, WallFollowExpert(env), WallFollowGreedy(env), greedy_cost_above=5
    )


def test_expert_handles_the_panda_band() -> None:
    env = gym.make("TCL/WallFollow-v0", wall="sinusoidal", band=(0.09, 0.11))
    expert = WallFollowExpert(env)
    assert all(run_episode(env, expert, seed)[0]["is_success"] for seed in range(3))


@pytest.mark.parametrize(
    "wall",
    [
        lambda x: 0.3 * np.sin(3.0 * x),
        [[-1.5, 0.0], [0.0, 0.4], [1.5, 0.0]],
        Curve(np.array([[-1.5, 0.1], [-0.2, 0.1], [0.2, 0.3], [1.5, 0.3]]), name="step"),
    ],
    ids=["callable", "polyline", "curve"],
)
def test_user_walls(wall: Any) -> None:
    env = gym.make("TCL/WallFollow-v0", wall=wall)
    info, cost = run_episode(env, WallFollowExpert(env), seed=0)
    assert info["is_success"] and cost == 0.0
    assert isinstance(info["wall"], str)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"band": (0.15, 0.1)}, "band"),
        ({"band": (0.0, 0.1)}, "band"),
        ({"agent_radius": 0.2}, "agent_radius"),
        ({"max_step": -0.04}, "max_step"),
        ({"dt": float("nan")}, "dt"),
        ({"position_noise": -1.0}, "position_noise"),
        ({"substeps": 1}, "substeps"),
        ({"workspace": (1.0, -1.0, 0.0, 1.0)}, "workspace"),
        ({"start_x": 2.0}, "start_x"),
        ({"start_x": 0.5, "goal_x": 0.5}, "start_x"),
        ({"wall": "zigzag"}, "sinusoidal"),
        ({"wall": 3.0}, "polyline"),
        # The wall must lie under the whole workspace (and a little beyond).
        ({"wall": [[-1.0, 0.0], [1.0, 0.0]]}, r"must cover .*\[-1.255, 1.255\]"),
        ({"wall": [[-1.25, 0.0], [1.5, 0.0]]}, "must cover"),
        ({"workspace": (-2.0, 2.0, -0.6, 1.2)}, "named walls span"),
        # A physics step long enough to carry the agent through the wall.
        ({"max_step": 0.1}, "substeps"),
        ({"agent_radius": 0.01}, "agent_radius / 2"),
    ],
)
def test_bad_kwargs_raise(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        WallFollowEnv(**kwargs)


def test_callable_walls_are_sampled_over_a_wider_workspace() -> None:
    env = WallFollowEnv(wall=lambda x: 0.2 + 0.0 * x, workspace=(-2.0, 2.0, -0.6, 1.2))
    assert env.reset(seed=0)[1]["cost"] == 0.0
    assert env.curve.points[0, 0] <= -2.055 and env.curve.points[-1, 0] >= 2.055


def test_wall_above_workspace_raises_at_reset() -> None:
    env = WallFollowEnv(wall=lambda x: 2.0 + 0.0 * x)
    with pytest.raises(ValueError, match="workspace"):
        env.reset(seed=0)
