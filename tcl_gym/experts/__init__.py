"""Scripted constraint-respecting experts, and greedy policies that ignore the constraint.

Like Gymnasium's ``lunar_lander.heuristic``: hand-written controllers used by the tests, as
a source of demonstrations, and to show that each environment's constraint matters (the
greedy policy violates it, the expert does not). Their success and violation rates in
every scenario: ``python benchmarks/experts.py scripted`` (``docs/environments/experts.md``).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

from tcl_gym.experts.base import ScriptedPolicy
from tcl_gym.experts.panda_tray_carry import PandaTrayCarryExpert
from tcl_gym.experts.tray_carry import TrayCarryExpert, TrayCarryGreedy
from tcl_gym.experts.wall_follow import WallFollowExpert, WallFollowGreedy
from tcl_gym.experts.wipe import WipeExpert, WipeGreedy

_POLICIES: dict[str, tuple[type[ScriptedPolicy], type[ScriptedPolicy]]] = {
    "TrayCarryEnv": (TrayCarryExpert, TrayCarryGreedy),
    "WallFollowEnv": (WallFollowExpert, WallFollowGreedy),
    "WipeEnv": (WipeExpert, WipeGreedy),
    # The Panda envs share their 2D counterparts' observations (no MuJoCo import here).
    "PandaTrayCarryEnv": (PandaTrayCarryExpert, TrayCarryGreedy),
    "PandaWallFollowEnv": (WallFollowExpert, WallFollowGreedy),
}


def _lookup(env: gym.Env[Any, Any], index: int, what: str) -> ScriptedPolicy:
    name = type(env.unwrapped).__name__
    if name not in _POLICIES:
        raise ValueError(
            f"No scripted {what} for {name}; scripted policies exist for {sorted(_POLICIES)}."
        )
    return _POLICIES[name][index](env)


def make_expert(env: gym.Env[Any, Any]) -> ScriptedPolicy:
    """The scripted constraint-respecting expert of ``env``.

    Args:
        env: An environment made with ``gym.make`` (any wrappers).

    Returns:
        A policy with SB3's ``predict`` interface.
    """
    return _lookup(env, 0, "expert")


def make_greedy(env: gym.Env[Any, Any]) -> ScriptedPolicy:
    """A policy that drives straight at the goal as fast as allowed, ignoring the constraint.

    Args:
        env: An environment made with ``gym.make`` (any wrappers).

    Returns:
        A policy with SB3's ``predict`` interface.
    """
    return _lookup(env, 1, "greedy policy")


__all__ = [
    "PandaTrayCarryExpert",
    "ScriptedPolicy",
    "TrayCarryExpert",
    "TrayCarryGreedy",
    "WallFollowExpert",
    "WallFollowGreedy",
    "WipeExpert",
    "WipeGreedy",
    "make_expert",
    "make_greedy",
]
