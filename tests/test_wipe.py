"""Wipe-specific tests: contact-force physics, the constraint binds, scenarios, bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tcl_gym  # noqa: F401
from tcl_gym.envs.curves import Curve
from tcl_gym.envs.rendering import VIOLATION
from tcl_gym.envs.wipe import F_NORMAL, WipeEnv
from tcl_gym.experts.wipe import WipeExpert, WipeGreedy

from .helpers import assert_expert_succeeds_and_greedy_violates, run_episode

FLAT = [[-1.3, 0.0], [1.3, 0.0]]


def test_weight_is_below_threshold_and_pressing_adds_force():
    env = WipeEnv(surface=FLAT)
    obs, info = env.reset(seed=0)
    weight = env.bar_mass * env.gravity
    assert weight < env.min_force
    assert obs[F_NORMAL] == pytest.approx(weight, abs=1e-3)
    assert info["cost"] == 1.0  # a start below the threshold, not counted as a violation
    for _ in range(3):
        obs, _, _, _, info = env.step(np.zeros(2))
    assert obs[F_NORMAL] == pytest.approx(weight, abs=1e-4) and info["cost"] == 1.0
    for _ in range(3):
        obs, _, _, _, info = env.step(np.array([0.0, -0.5]))
    assert obs[F_NORMAL] == pytest.approx(weight + 0.5, abs=1e-4) and info["cost"] == 0.0
    assert info["f_normal"] == pytest.approx(float(obs[F_NORMAL]), abs=1e-5)


def test_workspace_holds_a_lifted_bar():
    env = WipeEnv(surface=FLAT)
    env.reset(seed=0)
    for _ in range(60):
        obs, _, terminated, _, info = env.step(np.array([1.0, 1.0]))
        assert not terminated and env.observation_space.contains(obs)
        assert env._body.position.y <= env.max_lift + 1e-9
        assert abs(env._body.position.x) <= env.x_limit + 1e-9
    assert info["cost"] == 1.0 and obs[F_NORMAL] == 0.0


def test_a_push_along_a_slope_into_a_side_stays_on_the_ground():
    # Beyond x = 1 this ground keeps falling: the side wall stops the bar on the ground.
    env = WipeEnv(surface=lambda x: 0.3 * np.sin(np.pi * x))
    env.reset(seed=0)
    for _ in range(100):
        *_, info = env.step(np.array([1.0, 0.0]))
        x, y = env._body.position
        assert abs(x) <= env.x_limit and not info["lost"]
        assert y > env.rest_height(x) - env.bar_radius
    assert x == env.x_limit


def test_the_sides_push_is_not_the_contact_force():
    env = WipeEnv(surface=FLAT)
    env.reset(seed=0)
    for _ in range(60):
        obs, *_ = env.step(np.array([1.0, 0.0]))
    assert env._body.position.x == env.x_limit
    # The side wall takes the 1 N push; f_normal is the ground's force alone, the weight.
    assert obs[F_NORMAL] == pytest.approx(env.bar_mass * env.gravity, abs=1e-3)


def test_a_fast_drop_does_not_tunnel_through_the_ground():
    env = WipeEnv(surface=FLAT)
    env.reset(seed=0)
    for action in [[0.0, 1.0]] * 20 + [[0.0, -1.0]] * 15:
        obs, _, _, _, info = env.step(np.array(action))
        assert env._body.position.y > env.rest_height(env._body.position.x) - env.bar_radius
    assert not info["lost"] and obs[F_NORMAL] > env.min_force


def test_lifting_loses_contact_then_terminates():
    env = WipeEnv(surface=FLAT, terminate_when_lost=True)
    env.reset(seed=0)
    obs, _, terminated, _, info = env.step(np.array([0.0, 1.0]))
    assert obs[F_NORMAL] < env.min_force and info["cost"] == 1.0
    for _ in range(40):
        obs, _, terminated, _, _ = env.step(np.array([0.0, 1.0]))
        if terminated:
            break
    assert terminated and obs[F_NORMAL] == 0.0
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("scenario", list(WipeEnv.scenarios))
def test_expert_succeeds_and_greedy_violates(scenario):
    env = gym.make("TCL/Wipe-v0", **WipeEnv.scenarios[scenario])
    assert_expert_succeeds_and_greedy_violates(
        env, WipeExpert(env), WipeGreedy(env), greedy_cost_above=20
    )


@pytest.mark.parametrize("amplitude", [-0.3, 0.3])
def test_steepest_test_surfaces_are_feasible(amplitude):
    env = gym.make("TCL/Wipe-v0", surface=lambda x: amplitude * np.sin(np.pi * x))
    info, costs = run_episode(env, WipeExpert(env), 0)
    assert info["is_success"] and costs == 0.0


@pytest.mark.parametrize(
    "surface",
    [
        lambda x: 0.05 * np.sin(2.0 * np.pi * x),
        [[-1.2, 0.0], [-0.2, 0.1], [0.4, -0.05], [1.2, 0.05]],
        Curve(np.array([[-1.5, 0.1], [1.5, -0.1]]), name="ramp"),
    ],
    ids=["callable", "polyline", "curve"],
)
def test_user_surface(surface):
    env = gym.make("TCL/Wipe-v0", surface=surface)
    info, costs = run_episode(env, WipeExpert(env), 3)
    assert info["is_success"] and costs == 0.0
    assert info["surface"] == ("ramp" if isinstance(surface, Curve) else info["surface"])


def test_sinusoidal_draws_amplitudes_from_the_seed():
    env = WipeEnv(surface="sinusoidal")
    amplitudes = []
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        pts = env.curve.points
        amplitude = pts[np.argmin(np.abs(pts[:, 0] - 0.5)), 1]  # y(0.5) = A
        assert abs(amplitude) <= 0.3 + 1e-9
        amplitudes.append(amplitude)
        assert env.observation_space.contains(obs)
    assert len(set(np.round(amplitudes, 6))) == 20
    assert min(amplitudes) < -0.1 and max(amplitudes) > 0.1


def test_goal_is_the_resting_position():
    env = WipeEnv(surface="sinusoidal", position_noise=0.0, start_x=0.8)
    obs, _ = env.reset(seed=4)
    # Started at the goal's x: at rest there (up to the settling slide), y_rel is ~0.
    assert abs(obs[0]) < 0.01 and abs(obs[1]) < 0.01


def test_fixed_surface_reuses_ground_deterministically():
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, (60, 2)) - [0.0, 0.4]
    long_lived = WipeEnv()
    long_lived.reset(seed=7)
    for action in rng.uniform(-1.0, 1.0, (30, 2)):
        long_lived.step(action)

    def trajectory(env: WipeEnv) -> np.ndarray:
        obs = [env.reset(seed=1)[0]]
        obs += [env.step(a)[0] for a in actions]
        return np.array(obs)

    np.testing.assert_array_equal(trajectory(long_lived), trajectory(WipeEnv()))


def test_cost_reward_edge_cases():
    env = WipeEnv()
    obs = np.zeros((4, 5))
    obs[:, F_NORMAL] = [0.8, 0.7999, 0.0, 5.0]
    obs[:, 0] = [0.01, -0.0101, 0.5, -1.0]
    obs[:, 1] = [0.3, 0.0, -0.2, 0.0]  # y_rel does not enter d
    act = np.zeros((4, 2))
    np.testing.assert_array_equal(env.cost(obs, act), [0.0, 1.0, 1.0, 0.0])
    np.testing.assert_allclose(env.task_reward(obs, act), [1.0, -0.00101, -0.05, -0.1])
    np.testing.assert_allclose(env.goal_distance(obs), [0.01, 0.0101, 0.5, 1.0])
    assert env.task_features(obs[None]).shape == (1, 4, 1)
    assert WipeEnv(min_force=0.5).cost(obs, act).tolist() == [0.0, 0.0, 1.0, 0.0]
    with pytest.raises(ValueError, match="obs"):
        env.cost(np.zeros((3, 4)), np.zeros((3, 2)))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"surface": "flat"}, "sinusoidal"),
        ({"surface": [[-0.5, 0.0], [0.5, 0.0]]}, "cover"),
        ({"surface": [[0.0, 0.0], [0.0, 1.0]]}, "increasing"),
        ({"bar_mass": 0.0}, "bar_mass"),
        ({"friction": -0.1}, "friction"),
        ({"substeps": 0}, "substeps"),
        ({"min_force": 20.0}, "max_obs_force"),
        ({"start_x": -0.99}, "start_x"),
        ({"damping": float("nan")}, "damping"),
    ],
)
def test_bad_kwargs_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WipeEnv(**kwargs)


def test_render_flags_violation():
    env = WipeEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(2))  # resting on its weight alone: a violation
    frame = env.render()
    assert frame.ndim == 3 and tuple(frame[1, env.render().shape[1] // 2]) == VIOLATION
    env.step(np.array([0.0, -0.6]))
    assert tuple(env.render()[1, frame.shape[1] // 2]) != VIOLATION
