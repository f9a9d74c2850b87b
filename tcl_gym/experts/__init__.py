"""Scripted constraint-respecting experts, and greedy policies that ignore the constraint.

Like Gymnasium's ``lunar_lander.heuristic``: hand-written controllers used by the tests, as
a source of demonstrations, and to show that each environment's constraint matters (the
greedy policy violates it, the expert does not). Their success and violation rates in
every scenario: ``python benchmarks/experts.py scripted`` (``docs/environments/experts.md``).
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

from tcl_gym.experts.base import ScriptedPolicy
from tcl_gym.experts.panda_tray_carry import PandaTrayCarryExpert
from tcl_gym.experts.tray_carry import TrayCarryExpert, TrayCarryGreedy
from tcl_gym.experts.wall_follow import WallFollowExpert, WallFollowGreedy
from tcl_gym.experts.wipe import WipeExpert, WipeGreedy


def _lookup(env: gym.Env[Any, Any], attribute: str, what: str) -> ScriptedPolicy:
    """The policy that the env's class names in ``attribute`` (``"module:Class"``), built."""
    cls = type(env.unwrapped)
    path = getattr(cls, attribute, None)
    if path is None:
        raise ValueError(
            f"{cls.__name__} declares no scripted {what}: set `{attribute} = 'module:Class'` "
            "on its class (docs/environments/index.md)."
        )
    module, _, name = path.partition(":")
    policy_class: type[ScriptedPolicy] = getattr(importlib.import_module(module), name)
    return policy_class(env)


def make_expert(env: gym.Env[Any, Any]) -> ScriptedPolicy:
    """The scripted constraint-respecting expert of ``env``.

    Args:
        env: An environment made with ``gym.make`` (any wrappers).

    Returns:
        A policy with SB3's ``predict`` interface.
    """
    return _lookup(env, "scripted_expert", "expert")


def make_greedy(env: gym.Env[Any, Any]) -> ScriptedPolicy:
    """A policy that drives straight at the goal as fast as allowed, ignoring the constraint.

    Args:
        env: An environment made with ``gym.make`` (any wrappers).

    Returns:
        A policy with SB3's ``predict`` interface.
    """
    return _lookup(env, "greedy_policy", "greedy policy")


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
