"""The Franka Panda (MuJoCo) environments: contract, controller, transfer, rendering."""

from __future__ import annotations

import os
import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tcl_gym
from tcl_gym.envs.tray_objects import ObjectShape
from tcl_gym.experts.base import ScriptedPolicy
from tcl_gym.experts.tray_carry import TrayCarryGreedy
from tcl_gym.experts.wall_follow import WallFollowExpert, WallFollowGreedy

from .helpers import run_python

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("gymnasium_robotics")

from tcl_gym.envs.panda import base as panda_base  # noqa: E402
from tcl_gym.envs.panda.tray_carry import PandaTrayCarryEnv  # noqa: E402
from tcl_gym.envs.panda.wall_follow import PandaWallFollowEnv  # noqa: E402
from tcl_gym.experts.panda_tray_carry import PandaTrayCarryExpert  # noqa: E402

IDS = tcl_gym.ENV_IDS_PANDA

#: A wall of slope +-2: over the path and reach, 3 m of arc.
ZIGZAG = [[x, 0.2 + 0.02 * (i % 2)] for i, x in enumerate(np.arange(-1.5, 1.51, 0.01))]


def greedy(env: gym.Env[Any, Any]) -> Any:
    if isinstance(env.unwrapped, PandaTrayCarryEnv):
        return TrayCarryGreedy(env)
    return WallFollowGreedy(env)


def rollout(env: gym.Env[Any, Any], seed: int, steps: int) -> dict[str, list[Any]]:
    """Alternating random and greedy actions, so the constraint region is visited."""
    env.action_space.seed(seed)
    policy = greedy(env)
    obs, info = env.reset(seed=seed)
    out: dict[str, list[Any]] = {"obs": [obs], "act": [], "rew": [], "info": [info]}
    for t in range(steps):
        act = policy(obs) if t % 2 else env.action_space.sample()
        obs, rew, term, trunc, info = env.step(act)
        out["obs"].append(obs)
        out["act"].append(act)
        out["rew"].append(rew)
        out["info"].append(info)
        assert env.observation_space.contains(obs)
        assert not (term or trunc)
    return out


# ---------------------------------------------------------------- registration, extra
def test_registered_with_string_entry_points() -> None:
    for env_id in IDS:
        spec = gym.spec(env_id)
        assert isinstance(spec.entry_point, str)
        assert spec.max_episode_steps == tcl_gym.EPISODE_STEPS
    assert tcl_gym.ENV_IDS_2D == ("TCL/TrayCarry-v0", "TCL/WallFollow-v0", "TCL/Wipe-v0")


def test_without_mujoco_tcl_gym_imports_and_making_names_the_extra() -> None:
    code = (
        "import sys; sys.modules['mujoco'] = None\n"
        "import gymnasium as gym, tcl_gym\n"
        "assert 'TCL/PandaTrayCarry-v0' in gym.registry\n"
        "env = gym.make('TCL/TrayCarry-v0'); env.reset(seed=0)\n"
        "try:\n"
        "    gym.make('TCL/PandaWallFollow-v0')\n"
        "except ImportError as exc:\n"
        "    print(exc)\n"
    )
    out = run_python(code, check=True, timeout=120)
    assert 'pip install "tcl-rl[mujoco]"' in out.stdout


def test_missing_gymnasium_robotics_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(panda_base.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(ImportError, match=r'pip install "tcl-rl\[mujoco\]"'):
        panda_base.franka_assets_dir()


# ---------------------------------------------------------------- the shared contract
@pytest.mark.parametrize("env_id", IDS)
def test_checkers_pass_without_warnings(env_id: str) -> None:
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_determinism(env_id: str) -> None:
    a = rollout(gym.make(env_id), seed=3, steps=12)
    b = rollout(gym.make(env_id), seed=3, steps=12)
    np.testing.assert_array_equal(np.array(a["obs"]), np.array(b["obs"]))
    assert a["rew"] == b["rew"]
    assert [i["cost"] for i in a["info"]] == [i["cost"] for i in b["info"]]
    c = rollout(gym.make(env_id), seed=4, steps=2)
    assert not np.array_equal(np.array(a["obs"][:3]), np.array(c["obs"]))


@pytest.mark.parametrize("env_id", IDS)
def test_info_and_batched_functions_match_stepping(env_id: str) -> None:
    env = gym.make(env_id)
    out = rollout(env, seed=0, steps=24)
    for info in out["info"]:
        assert isinstance(info["cost"], float) and info["cost"] in (0.0, 1.0)
        assert isinstance(info["is_success"], bool)
        assert isinstance(info["goal_reached"], bool)
    for rew, info in zip(out["rew"], out["info"][1:], strict=True):
        assert info["reward_goal"] + info["reward_distance"] == rew
    base = env.unwrapped
    o, a = np.array(out["obs"][1:]), np.array(out["act"])
    np.testing.assert_array_equal(base.task_reward(o, a), np.array(out["rew"]))
    costs = np.array([i["cost"] for i in out["info"][1:]])
    np.testing.assert_array_equal(base.cost(o, a), costs)
    assert costs.sum() > 0, "the greedy steps never entered the constraint region"
    # the declared constraint features (TCL's and FC's default inputs) tell a violation
    # alone: swapping every other component between steps leaves the cost unchanged
    others = [i for i in range(o.shape[1]) if i not in type(base).constraint_feature_indices]
    swapped = o.copy()
    swapped[:, others] = o[np.random.default_rng(0).permutation(len(o))][:, others]
    np.testing.assert_array_equal(base.cost(swapped, a), costs)
    assert base.cost(o.reshape(4, 6, -1), a.reshape(4, 6, -1)).shape == (4, 6)
    assert base.task_features(o).shape == (len(o), 2)
    with pytest.raises(ValueError, match="obs"):
        base.cost(np.zeros((3, 99)), np.zeros((3, 2)))


@pytest.mark.parametrize("env_id", IDS)
def test_bad_actions_raise_naming_env_and_action(env_id: str) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    name = type(env.unwrapped).__name__
    for bad in (np.zeros(3), np.zeros((1, 2)), np.array([np.nan, 0.0]), np.array([np.inf, 0.0])):
        with pytest.raises(ValueError, match=f"{name}.*action"):
            env.step(bad)
    with pytest.raises(ValueError, match="action"):
        env.step("left")
    env.step(np.array([5.0, -5.0]))  # out of the box: clipped


@pytest.mark.parametrize(
    ("env_id", "kwargs", "listed"),
    [
        ("TCL/PandaTrayCarry-v0", {"object": "teapot"}, "'L', 'T', 'bar'"),
        ("TCL/PandaTrayCarry-v0", {"start_goal": "sideways"}, "'demo', 'random'"),
        ("TCL/PandaTrayCarry-v0", {"workspace": 0.9}, "0.55"),
        ("TCL/PandaWallFollow-v0", {"wall": "zigzag"}, "'demo', 'sinusoidal'"),
        ("TCL/PandaWallFollow-v0", {"band": (0.1, 0.05)}, "low < high"),
        ("TCL/PandaWallFollow-v0", {"wall": lambda x: 4.0 * x**2}, "reach"),
        # The tip's plane at the wall's top: it would pass over the wall.
        ("TCL/PandaWallFollow-v0", {"plane_height": 0.19}, "wall_height"),
        # A wall ending inside reach, round which the tip could walk.
        ("TCL/PandaWallFollow-v0", {"wall": [[-0.6, 0.2], [0.6, 0.2]]}, "must cover"),
        # A wall longer than its boxes cover without gaps.
        ("TCL/PandaWallFollow-v0", {"wall": ZIGZAG}, "boxes"),
        # Objects that do not fit on the tray.
        ("TCL/PandaTrayCarry-v0", {"object": {"parts": [[(0, 0), (1, 0), (1, 1)]]}}, "width"),
        ("TCL/PandaTrayCarry-v0", {"object": {"parts": [[(0, 0), (1e-4, 0), (0, 1e-4)]]}}, "0.005"),
    ],
)
def test_bad_constructor_values_list_the_valid_ones(
    env_id: str, kwargs: dict[str, Any], listed: str
) -> None:
    with pytest.raises(ValueError, match=listed):
        gym.make(env_id, **kwargs).reset(seed=0)


@pytest.mark.parametrize("env_id", IDS)
def test_step_and_render_need_a_reset(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array").unwrapped  # no OrderEnforcing wrapper
    for call in (lambda: env.step(np.zeros(2)), env.render):
        with pytest.raises(gym.error.ResetNeeded, match="reset"):
            call()
    env.reset(seed=0)
    env.step(np.zeros(2))
    env.close()
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(2))


def test_controller_arguments_are_checked() -> None:
    env = PandaWallFollowEnv()
    common = {"stiffness": [1.0] * 6, "damping": [1.0] * 6, "posture": [0.0] * 7}
    for arg, bad in (("stiffness", [1.0] * 3), ("damping", [1.0] * 7), ("posture", [0.0] * 6)):
        with pytest.raises(ValueError, match=arg):
            panda_base.OperationalSpaceController(
                env.model, env.data, "tcp", **{**common, arg: bad}
            )


# ---------------------------------------------------------------- the controller
@pytest.mark.parametrize("compensate", [True, False])
def test_controller_tracks_a_commanded_force(compensate: bool) -> None:
    """The stylus presses down on the floor with a commanded 15 N, force-controlled in z.

    Without gravity compensation the arm's weight adds to the push, and the floor's
    reaction misses the command by far.
    """
    env = PandaWallFollowEnv()
    env.reset(seed=0)
    ctrl = env.controller
    ctrl.gravity_compensation = compensate
    ctrl.stiffness[2] = 0.0  # z: force-controlled
    ctrl.damping[2] = 60.0
    target = env.data.site_xpos[env._tcp].copy()
    wrench = np.array([0.0, 0.0, -15.0, 0.0, 0.0, 0.0])
    floor = env.model.geom("floor").id
    forces = []
    for i in range(1500):
        env._physics_step(target, env._down, wrench)
        if i >= 1300:
            total = 0.0
            for c in range(env.data.ncon):
                contact = env.data.contact[c]
                if floor in (contact.geom1, contact.geom2):
                    f = np.zeros(6)
                    mujoco.mj_contactForce(env.model, env.data, c, f)
                    total += f[0]
            forces.append(total)
    force = float(np.mean(forces))
    if compensate:
        assert force == pytest.approx(15.0, rel=0.05)
    else:
        assert abs(force - 15.0) > 5.0


def test_tray_force_and_torque_act_as_documented() -> None:
    env = PandaTrayCarryEnv(start_goal="demo", object="bar")
    env.reset(seed=0)
    # Zero action: the tray holds still (gravity compensated, nothing pushes along the rail).
    x0 = env._tray_state()[0]
    for _ in range(5):
        obs, *_ = env.step(np.zeros(2))
    assert abs(obs[0] - x0) < 2e-3 and abs(obs[1]) < 0.01
    # Full torque holds about max_torque / tilt_stiffness.
    for _ in range(15):
        obs, _, _, _, info = env.step(np.array([0.0, 1.0]))
    assert np.degrees(info["tray_angle"]) == pytest.approx(
        np.degrees(env.max_torque / env.tilt_stiffness), abs=1.5
    )
    # A force moves the tray along +x (world +y).
    env.reset(seed=0)
    obs, *_ = env.step(np.array([0.3, 0.0]))
    assert obs[1] > 0.1


def test_rail_holds_the_tray_and_full_force_topples_the_bar() -> None:
    env = PandaTrayCarryEnv(start_goal="demo")
    obs, info = env.reset(seed=1)
    assert info["cost"] == 0.0 and abs(info["object_angle"]) < np.radians(2.0)
    costs = []
    for _ in range(15):
        obs, _, terminated, _, info = env.step(np.array([1.0, 0.0]))
        costs.append(info["cost"])
        assert not terminated
    assert info["lost"] and costs[-1] == 1.0
    assert abs(env._tray_state()[0]) < env.workspace + 0.03
    np.testing.assert_allclose(obs[10:14], [0.0, -1.0, 0.0, 1.0])  # fallen: upside down


def test_fall_terminates_when_asked() -> None:
    env = PandaTrayCarryEnv(start_goal="demo", terminate_when_lost=True)
    env.reset(seed=1)
    for _ in range(15):
        *_, terminated, _, info = env.step(np.array([1.0, 0.0]))
        if terminated:
            break
    assert terminated and info["lost"]


def test_wall_stops_the_tip() -> None:
    env = PandaWallFollowEnv(position_noise=0.0)
    env.reset(seed=0)
    for _ in range(8):
        obs, _, _, _, info = env.step(np.array([0.2, -1.0]))  # into the wall
        assert obs[2] > env.agent_radius - 3e-3
    assert info["cost"] == 1.0
    assert abs(env.data.site_xpos[env._tcp, 2] - env.plane_height) < 0.02


def test_pressed_along_the_wall_the_tip_never_climbs_over_it() -> None:
    env = PandaWallFollowEnv()
    env.reset(seed=0)
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([1.0, -1.0]))
        p = env._tip_task()
        assert p[1] > float(env.curve.y(p[0]))  # on the wall's side
        assert env.data.site_xpos[env._tcp, 2] < env.wall_height - env.agent_radius + 1e-3
        assert not info["lost"]


def test_wall_start_sits_at_band_centre_and_free_motion_follows_the_action() -> None:
    env = PandaWallFollowEnv(wall="demo")
    obs, info = env.reset(seed=2)
    assert abs(obs[2] - env.band_centre) < 1e-3 and info["cost"] == 0.0
    np.testing.assert_allclose(obs[:2], env.start - env.goal, atol=1e-4)
    prev = obs
    for _ in range(3):
        obs, *_ = env.step(np.array([1.0, 0.25]))
    step = obs[:2] - prev[:2]
    np.testing.assert_allclose(step / 3, [0.04, 0.01], rtol=0.15)


# ---------------------------------------------------------------- policies
def _run_to_goal(
    env: gym.Env[Any, Any], policy: ScriptedPolicy, seed: int, max_steps: int
) -> dict[str, Any]:
    """Run ``policy`` from a seeded reset until the goal is reached; the last step's info."""
    obs, _ = env.reset(seed=seed)
    memory: dict[str, Any] = {}
    for _ in range(max_steps):
        obs, _, _, _, info = env.step(policy(obs, memory))
        if info["goal_reached"]:
            break
    return info


def test_2d_wall_expert_runs_unchanged_on_new_walls() -> None:
    expert = WallFollowExpert(gym.make("TCL/WallFollow-v0", band=(0.09, 0.11)))
    env = gym.make("TCL/PandaWallFollow-v0", wall=lambda x: 0.2 + 0.08 * np.sin(4.0 * x))
    for seed in range(2):
        info = _run_to_goal(env, expert, seed, max_steps=60)
        assert info["is_success"], info


def test_panda_tray_expert_carries_bar_and_t() -> None:
    for seed, obj in enumerate(("bar", "T")):
        env = gym.make("TCL/PandaTrayCarry-v0", object=obj)
        info = _run_to_goal(env, PandaTrayCarryExpert(env), seed, max_steps=40)
        assert info["is_success"], info


def test_user_object_with_a_non_box_part() -> None:
    cup = ObjectShape(parts=[[(-0.03, 0.0), (0.03, 0.0), (0.04, 0.12), (-0.04, 0.12)]])
    env = PandaTrayCarryEnv(object=cup)
    _, info = env.reset(seed=0)
    assert env.model.geom_type[env._object_geoms[0]] == mujoco.mjtGeom.mjGEOM_MESH
    assert info["cost"] == 0.0 and abs(info["object_angle"]) < np.radians(2.0)
    assert env.model.body_subtreemass[env._object_body] == pytest.approx(cup.mass, rel=1e-3)


# ---------------------------------------------------------------- rendering
def _render_or_skip(env: gym.Env[Any, Any]) -> np.ndarray:
    try:
        frame = env.render()
    except RuntimeError as exc:
        if "OpenGL" in str(exc):
            pytest.skip(f"no OpenGL backend here: {exc}")
        raise
    assert isinstance(frame, np.ndarray)
    return frame


@pytest.mark.parametrize("env_id", IDS)
def test_render_rgb_array_shows_scene_and_violation(env_id: str) -> None:
    os.environ.setdefault("MUJOCO_GL", "egl")  # conftest sets it before mujoco is imported
    env = gym.make(env_id, render_mode="rgb_array", render_width=240, render_height=180)
    obs, _ = env.reset(seed=0)
    frame = _render_or_skip(env)
    assert frame.shape == (180, 240, 3) and frame.dtype == np.uint8
    assert frame.std() > 5.0, "the frame is blank"
    policy = greedy(env)
    for _ in range(20):
        obs, _, _, _, info = env.step(policy(obs))
        if info["cost"] > 0:
            break
    assert info["cost"] > 0
    violating = _render_or_skip(env)
    orange = np.all(np.abs(violating.astype(int) - (255, 140, 0)) < 45, axis=-1)
    assert orange.sum() > 3
    env.close()


def test_record_video(tmp_path: Any) -> None:
    pytest.importorskip("moviepy")
    env = gym.make(
        "TCL/PandaWallFollow-v0",
        render_mode="rgb_array",
        render_width=160,
        render_height=120,
        max_episode_steps=4,
    )
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda _: True)
    env.reset(seed=0)
    try:
        done = False
        while not done:
            *_, term, trunc, _ = env.step(env.action_space.sample())
            done = term or trunc
    except RuntimeError as exc:
        if "OpenGL" in str(exc):
            pytest.skip(f"no OpenGL backend here: {exc}")
        raise
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


def test_human_mode_shows_frames_in_a_window() -> None:
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # conftest: no display needed
    env = PandaTrayCarryEnv(render_mode="human", render_width=96, render_height=72)
    try:
        env.reset(seed=0)
        env.step(np.zeros(2))
    except RuntimeError as exc:
        if "OpenGL" in str(exc):
            pytest.skip(f"no OpenGL backend here: {exc}")
        raise
    assert env._window is not None
    env.close()
    assert env._window is None


def test_make_expert_knows_the_panda_envs() -> None:
    from tcl_gym.experts import make_expert, make_greedy

    assert isinstance(make_expert(gym.make("TCL/PandaTrayCarry-v0")), PandaTrayCarryExpert)
    assert isinstance(make_greedy(gym.make("TCL/PandaWallFollow-v0")), WallFollowGreedy)


def test_no_opengl_backend_error_names_the_fix(monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(*args: Any, **kwargs: Any) -> None:
        raise mujoco.FatalError("gladLoadGL error")

    monkeypatch.setattr(panda_base.mujoco, "Renderer", fail)
    env = PandaWallFollowEnv(render_mode="rgb_array")
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="MUJOCO_GL=egl"):
        env.render()
