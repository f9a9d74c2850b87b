"""The physics contract, as properties: no action sequence puts an agent on the wrong side
of a wall or surface, or outside the documented workspace, in any env or named scenario.

Action sequences are plans of held actions (an action and how many steps it is held), so
that corner actions pushed into an edge, and random ones between, reach every edge and
corner of a workspace within a short episode. Examples are derandomised (the same on every
run); the ``@example`` plans are the pushes that once crossed a wall or a surface.
"""

from __future__ import annotations

import functools
import importlib.util
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import tcl_gym
from tcl_gym.envs.tray_carry import TrayCarryEnv
from tcl_gym.envs.wall_follow import WallFollowEnv
from tcl_gym.envs.wipe import WipeEnv

from .conftest import SCENARIO_IDS, SCENARIOS

Plan = list[tuple[tuple[float, float], int]]

CORNERS = [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 0.0), (1.0, 0.0)]
CORNERS += [(0.0, -1.0), (0.0, 1.0), (0.0, 0.0)]
UNIT = st.floats(-1.0, 1.0, allow_nan=False)
ACTION = st.one_of(st.sampled_from(CORNERS), st.tuples(UNIT, UNIT))


def plans(max_hold: int, max_size: int) -> st.SearchStrategy[Plan]:
    """Lists of ``(action, steps held)``."""
    return st.lists(st.tuples(ACTION, st.integers(1, max_hold)), min_size=1, max_size=max_size)


def actions(plan: Plan, limit: int) -> list[np.ndarray]:
    """The plan's actions, one per step, at most ``limit``."""
    out = [np.asarray(a, dtype=np.float32) for a, n in plan for _ in range(n)]
    return out[:limit]


# The pushes into a workspace's edge that slid an agent off the end of the wall or surface
# beyond the edge and left it under them.
EDGE_PUSHES: list[Plan] = [
    [((-1.0, -1.0), 40)],
    [((1.0, -1.0), 60)],
    [((1.0, 0.0), 100)],
    [((-1.0, 0.0), 100)],
    [((-1.0, -1.0), 100)],
]


def polyline_distance(point: np.ndarray, vertices: np.ndarray) -> float:
    a, ab = vertices[:-1], np.diff(vertices, axis=0)
    u = np.clip(np.sum((point - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    return float(np.min(np.linalg.norm(point - (a + u[:, None] * ab), axis=1)))


# ---------------------------------------------------------------- what each env guarantees
def check_wall_follow(env: WallFollowEnv, obs: np.ndarray, info: dict[str, Any]) -> None:
    x, y = env._body.position
    x0, x1, y0, y1 = env.workspace
    assert x0 <= x <= x1 and y0 <= y <= y1, f"agent at {(x, y)} outside {env.workspace}"
    wall = float(env.curve.y(x))
    assert y > wall, f"agent at {(x, y)} under the wall (y = {wall} there)"
    d = polyline_distance(np.array([x, y]), env.curve.points)
    # The wall stops the agent's circle within one physics step's motion of touching it.
    substep_motion = env.max_step * np.sqrt(2.0) / (env.substeps - 1)
    assert d > env.agent_radius - substep_motion, f"agent at {(x, y)} {d} m from the wall"
    assert abs(float(obs[2]) - d) < 1e-5, f"d_wall {obs[2]} != distance {d} to the wall"
    np.testing.assert_allclose(obs[:2], [x - env.goal[0], y - env.goal[1]], atol=1e-5)
    assert not info["lost"]


def check_wipe(env: WipeEnv, obs: np.ndarray, info: dict[str, Any]) -> None:
    assert env._body is not None
    x, y = env._body.position
    assert abs(x) <= env.x_limit, f"bar at x = {x} outside |x| <= {env.x_limit}"
    # The bar's core stays above the ground under it; its capsule overlaps the ground by
    # less than its radius (the contact's overlap, at most one short physics step's motion).
    half = env.bar_half_length
    under = env.curve.points[np.abs(env.curve.points[:, 0] - x) <= half, 1]
    ground = max(float(np.max(env.curve.y(np.array([x - half, x + half])))), *under, -np.inf)
    assert y > ground, f"bar at {(x, y)} under the ground (at {ground} under its core)"
    rest = env.rest_height(x)
    assert y > rest - env.bar_radius, f"bar at {(x, y)} deep in the ground (rests at {rest})"
    top = max(float(env.curve.y(x)) + env.max_lift, rest)
    assert y <= top + 1e-9, f"bar at {(x, y)} above the workspace's top {top}"
    np.testing.assert_allclose(obs[:2], [x - env.goal[0], y - env.goal[1]], atol=1e-5)
    assert not info["lost"]


def check_tray_carry(env: TrayCarryEnv, obs: np.ndarray, info: dict[str, Any]) -> None:
    tray = env._tray
    assert abs(tray.position.x) <= env.workspace, f"tray at {tray.position.x}"
    assert abs(tray.position.y) < 1e-3, f"tray {tray.position.y} m off its rail"
    assert abs(float(obs[0]) - tray.position.x) < 1e-5
    if env._fallen_x is None:
        # The object stands on the tray or falls beside it, never through it: a vertex over
        # the tray overlaps it by the contact's give only, never into its lower half.
        half_w = 0.5 * env.tray_width
        for part in env._object_parts:
            for vertex in part:
                local = tray.world_to_local(env._object.local_to_world(vertex))
                if abs(local.x) < half_w:
                    assert local.y > 0.0 or local.y < -0.5 * env.tray_thickness, (
                        f"object vertex {tuple(local)} through the tray"
                    )
    else:
        np.testing.assert_allclose(obs[10:14], [0.0, -1.0, 0.0, 1.0])


def check_panda_tray_carry(env: Any, obs: np.ndarray, info: dict[str, Any]) -> None:
    x = env._tray_state()[0]
    # The rail's ends are springs (rail_stiffness): soft by design, passed by under 4 cm.
    assert abs(x) <= env.workspace + 0.04, f"tray at {x} beyond the rail's soft ends"
    if env._fallen_x is None:
        com = env.data.xipos[env._object_body]
        tcp = env.data.site_xpos[env._tcp]
        assert com[2] > tcp[2], f"object's centre of mass {com} under the tray's surface"


def check_panda_wall_follow(env: Any, obs: np.ndarray, info: dict[str, Any]) -> None:
    p = env._tip_task()
    wall = float(env.curve.y(p[0]))
    assert p[1] > wall, f"tip at {p.tolist()} (task plane) under the wall (y = {wall} there)"
    d = polyline_distance(p, env.curve.points)
    assert d > env.agent_radius - 4e-3, f"tip at {p.tolist()} {d} m from the wall"
    assert abs(float(obs[2]) - d) < 1e-5
    x, y, z = env.data.site_xpos[env._tcp]
    x0, x1, y0, y1 = env.reach
    tol = 1e-3  # the give of the bounds' contacts
    assert x0 - tol <= x <= x1 + tol and y0 - tol <= y <= y1 + tol, f"tip at {(x, y)}"
    # Between the floor and the ceiling at the wall's top: never over the wall.
    assert env.agent_radius - tol < z < env.wall_height - env.agent_radius + tol, f"tip at z={z}"
    assert not info["lost"]


CHECKS = {
    "TCL/WallFollow-v0": check_wall_follow,
    "TCL/Wipe-v0": check_wipe,
    "TCL/TrayCarry-v0": check_tray_carry,
    "TCL/PandaTrayCarry-v0": check_panda_tray_carry,
    "TCL/PandaWallFollow-v0": check_panda_wall_follow,
}


def run_plan(env_id: str, env: gym.Env[Any, Any], seed: int, plan: Plan, limit: int) -> None:
    check = CHECKS[env_id]
    obs, info = env.reset(seed=seed)
    check(env, obs, {**info, "lost": False})
    for t, act in enumerate(actions(plan, limit)):
        obs, _, terminated, truncated, info = env.step(act)
        assert not (terminated or truncated)
        try:
            check(env, obs, info)
        except AssertionError as exc:
            raise AssertionError(f"step {t} (action {act.tolist()}): {exc}") from None


def contract_settings(max_examples: int) -> settings:
    """Hypothesis settings of the contract tests: reproducible, no deadline."""
    return settings(
        max_examples=max_examples,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow],
    )


# ---------------------------------------------------------------- 2D envs
@pytest.mark.parametrize("scenario", SCENARIOS, ids=SCENARIO_IDS)
@contract_settings(max_examples=12)
@given(seed=st.integers(0, 2**16), plan=plans(max_hold=60, max_size=4))
@example(seed=0, plan=EDGE_PUSHES[0])
@example(seed=1, plan=EDGE_PUSHES[1])
@example(seed=2, plan=EDGE_PUSHES[2])
@example(seed=3, plan=EDGE_PUSHES[3])
@example(seed=4, plan=EDGE_PUSHES[4])
def test_2d_agent_stays_on_its_side_and_in_the_workspace(
    scenario: tuple[str, str, dict[str, Any]], seed: int, plan: Plan
) -> None:
    env_id, _, kwargs = scenario
    env = gym.make(env_id, **kwargs).unwrapped
    run_plan(env_id, env, seed, plan, limit=tcl_gym.EPISODE_STEPS)


# ---------------------------------------------------------------- Panda envs
HAVE_MUJOCO = all(importlib.util.find_spec(m) for m in ("mujoco", "gymnasium_robotics"))
PANDA_SCENARIOS = [
    (env_id, name, kwargs)
    for env_id in (tcl_gym.ENV_IDS_PANDA if HAVE_MUJOCO else ())
    for name, kwargs in tcl_gym.env_class(env_id).scenarios.items()
]


@functools.cache
def panda_env(env_id: str, scenario: str) -> gym.Env[Any, Any]:
    """One env per scenario for all examples (building one compiles a MuJoCo model)."""
    return gym.make(env_id, **tcl_gym.env_class(env_id).scenarios[scenario]).unwrapped


@pytest.mark.parametrize(
    "scenario", PANDA_SCENARIOS, ids=[f"{i.split('/')[1]}-{n}" for i, n, _ in PANDA_SCENARIOS]
)
@contract_settings(max_examples=3)
@given(seed=st.integers(0, 2**16), plan=plans(max_hold=15, max_size=3))
@example(seed=0, plan=[((1.0, -1.0), 30)])  # pressed along the wall, the tip climbed it
@example(seed=0, plan=[((-1.0, -1.0), 12), ((1.0, -1.0), 12)])
def test_panda_agent_stays_on_its_side_and_in_the_workspace(
    scenario: tuple[str, str, dict[str, Any]], seed: int, plan: Plan
) -> None:
    env_id, name, _ = scenario
    run_plan(env_id, panda_env(env_id, name), seed, plan, limit=30)
