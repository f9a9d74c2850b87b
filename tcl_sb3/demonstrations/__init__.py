"""Demonstrations in imitation's format: types, disk I/O, recording, and the shipped sets.

* :data:`Trajectory`, :data:`TrajectoryWithRew`, :data:`Transitions`: imitation's classes
  when imitation is installed, look-alikes otherwise (:mod:`.types`).
* :func:`save` / :func:`load`: imitation's on-disk format, both ways, loaded without
  executing code and saved without losing data (:mod:`.serialize`).
* :func:`collect_demonstrations`: record episodes of any policy with their ``info``.
* :func:`load_demonstrations`: the demonstrations shipped with the package for an env id,
  and :func:`demonstration_record` for how they were made; :func:`resolve_demonstrations`:
  a learner's ``D_E``, the shipped ones when it is given none.
* :func:`as_transitions`: the one normaliser algorithms use (a path, trajectories or
  transitions in, checked :data:`Transitions` out).
* :func:`mirror_demonstrations`: the demonstrations plus their mirror images under the
  env's mirror symmetry (TrayCarry's left-right one).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from importlib import resources
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the TCL/ env ids that the functions here accept)
from tcl_sb3.common.safe_load import read_json_file
from tcl_sb3.demonstrations.collect import CollectionRecord, collect_demonstrations
from tcl_sb3.demonstrations.serialize import (
    MARKER,
    check_save_target,
    decode_info,
    encode_info,
    load,
    save,
)
from tcl_sb3.demonstrations.types import (
    HAVE_IMITATION,
    Trajectory,
    TrajectoryLike,
    TrajectoryWithRew,
    Transitions,
    TransitionsLike,
    flatten_trajectories,
    make_trajectory,
)

Demonstrations = str | os.PathLike[str] | Sequence[TrajectoryLike] | TransitionsLike


def shipped_directory(env_id: str) -> Path:
    """Where the demonstrations shipped for ``env_id`` live inside the package."""
    name = env_id.split("/")[-1]
    return Path(str(resources.files("tcl_sb3"))) / "data" / "demonstrations" / name


def shipped_env_ids() -> list[str]:
    """The env ids that have shipped demonstrations."""
    root = Path(str(resources.files("tcl_sb3"))) / "data" / "demonstrations"
    if not root.is_dir():
        return []
    return sorted(f"TCL/{p.name}" for p in root.iterdir() if (p / "record.json").exists())


def load_demonstrations(env_id: str) -> list[TrajectoryLike]:
    """The demonstrations shipped with the package for ``env_id``.

    Args:
        env_id: e.g. ``"TCL/WallFollow-v0"``.

    Returns:
        The trajectories (with rewards and per-step infos, cost included).
    """
    directory = shipped_directory(env_id)
    if not (directory / "record.json").exists():
        raise ValueError(
            f"No demonstrations are shipped for {env_id!r}; shipped ones exist for "
            f"{shipped_env_ids()}. Record your own with `tcl demos --env {env_id}` or "
            "tcl_sb3.demonstrations.collect_demonstrations, and pass them explicitly."
        )
    return load(directory / "trajectories")


def resolve_demonstrations(
    demonstrations: Demonstrations | None, env_id: str | None, method: str
) -> Demonstrations:
    """``demonstrations``, or the ones shipped for ``env_id`` when it is ``None``.

    Args:
        demonstrations: The user's demonstrations, or ``None``.
        env_id: The env's registered id (``None``: the env has none).
        method: The method's name, for the error message.

    Returns:
        The demonstrations to use.

    Raises:
        ValueError: With no demonstrations and none shipped for the env.
    """
    if demonstrations is not None:
        return demonstrations
    shipped = shipped_env_ids()
    if env_id is None or env_id not in shipped:
        env = f"the env {env_id!r}" if env_id else "this env (it has no id)"
        raise ValueError(
            f"{method} needs demonstrations and none are shipped for {env}: pass "
            "`demonstrations=` (a directory written by imitation.data.serialize.save, a list "
            f"of imitation Trajectory objects, or Transitions). Shipped ones exist for {shipped}."
        )
    return load_demonstrations(env_id)


def demonstration_record(env_id: str) -> dict[str, Any]:
    """How the shipped demonstrations of ``env_id`` were made (expert, seeds, rates)."""
    path = shipped_directory(env_id) / "record.json"
    if not path.exists():
        raise ValueError(f"No demonstrations are shipped for {env_id!r}.")
    record = read_json_file(path)
    if not isinstance(record, dict):
        raise ValueError(f"{path} is not a JSON object.")
    return record


def as_transitions(demos: Demonstrations, env: gym.Env[Any, Any] | None = None) -> TransitionsLike:
    """Normalise demonstrations to checked :data:`Transitions`.

    Args:
        demos: A directory in imitation's format, a sequence of trajectories (imitation's
            or this package's), or transitions.
        env: If given, observation and action shapes must match its spaces.

    Returns:
        Flat transitions.
    """
    obs_shape = env.observation_space.shape if env is not None else None
    act_shape = env.action_space.shape if env is not None else None
    if isinstance(demos, str | os.PathLike):
        transitions = flatten_trajectories(
            load(demos, observation_shape=obs_shape, action_shape=act_shape)
        )
    elif isinstance(demos, TransitionsLike):
        transitions = demos
    elif isinstance(demos, Sequence) and all(isinstance(t, TrajectoryLike) for t in demos):
        transitions = flatten_trajectories(cast(Sequence[TrajectoryLike], demos))
    else:
        raise ValueError(
            f"Cannot use {type(demos).__name__} as demonstrations: pass a directory written "
            "by imitation.data.serialize.save, a list of imitation Trajectory objects, or "
            "imitation Transitions."
        )
    if len(transitions.obs) == 0:
        raise ValueError("The demonstrations are empty.")
    if obs_shape is not None and transitions.obs.shape[1:] != obs_shape:
        raise ValueError(
            f"Demonstration observations have shape {transitions.obs.shape[1:]}, but the "
            f"environment's observations have shape {obs_shape}."
        )
    if act_shape is not None and transitions.acts.shape[1:] != act_shape:
        raise ValueError(
            f"Demonstration actions have shape {transitions.acts.shape[1:]}, but the "
            f"environment's actions have shape {act_shape}."
        )
    return transitions


def mirror_demonstrations(demos: Demonstrations, env: Any) -> TransitionsLike:
    """The demonstrations and their mirror images under the env's mirror symmetry.

    Each transition ``(s, a, s')`` gains its image ``(M s, M_a a, M s')`` (the env's
    ``mirror``, e.g. TrayCarry's left-right mirror: a rightward carry becomes a leftward
    one), a demonstration of the mirrored task with the same rewards and costs. Infos are
    copied unchanged (per-step scalars such as ``cost`` are mirror-invariant).

    Args:
        demos: Demonstrations (anything :func:`as_transitions` reads).
        env: The env they were recorded in (its unwrapped ``mirror`` is used), or a
            ``VecEnv`` of it (its first env's).

    Returns:
        Transitions: the originals, then their images.

    Raises:
        ValueError: If the env has no mirror symmetry (or, on TrayCarry, the object has
            none), or the demonstrations' shapes do not match the env.
    """
    # as_transitions checks the shapes against the env's spaces (a VecEnv has them too)
    transitions = as_transitions(demos, env)
    mirror: Callable[[Any, Any], Any] | None
    if hasattr(env, "env_method"):  # a VecEnv: ask its first env
        name = env.get_attr("unwrapped", indices=[0])[0].__class__.__name__
        mirror = (
            (lambda obs, act: env.env_method("mirror", obs, act, indices=[0])[0])
            if env.has_attr("mirror")
            else None
        )
    else:
        name = type(env.unwrapped).__name__
        mirror = getattr(env.unwrapped, "mirror", None)
    if mirror is None:
        raise ValueError(
            f"{name} has no mirror(obs, action); only tcl_gym envs that declare a mirror "
            "symmetry (e.g. TCL/TrayCarry-v0) can mirror demonstrations."
        )
    obs, acts = mirror(transitions.obs, transitions.acts)
    next_obs, _ = mirror(transitions.next_obs, transitions.acts)
    dtype = np.asarray(transitions.obs).dtype
    mirrored: TransitionsLike = Transitions(
        obs=np.concatenate([transitions.obs, obs.astype(dtype)]),
        acts=np.concatenate([transitions.acts, acts.astype(np.asarray(transitions.acts).dtype)]),
        infos=np.concatenate([transitions.infos, transitions.infos]),
        next_obs=np.concatenate([transitions.next_obs, next_obs.astype(dtype)]),
        dones=np.concatenate([transitions.dones, transitions.dones]),
    )
    return mirrored


__all__ = [
    "HAVE_IMITATION",
    "MARKER",
    "CollectionRecord",
    "Demonstrations",
    "Trajectory",
    "TrajectoryLike",
    "TrajectoryWithRew",
    "Transitions",
    "TransitionsLike",
    "as_transitions",
    "check_save_target",
    "collect_demonstrations",
    "decode_info",
    "demonstration_record",
    "encode_info",
    "flatten_trajectories",
    "load",
    "load_demonstrations",
    "make_trajectory",
    "mirror_demonstrations",
    "resolve_demonstrations",
    "save",
    "shipped_directory",
    "shipped_env_ids",
]
