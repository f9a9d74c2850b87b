"""Demonstration data types: imitation's own when it is installed, look-alikes otherwise.

``imitation`` (``pip install --no-deps imitation==1.0.1``, see the README) cannot be a
resolver dependency beside gymnasium 1.x, so this module gives every user the same names:

* with imitation installed, :data:`Trajectory`, :data:`TrajectoryWithRew` and
  :data:`Transitions` *are* ``imitation.data.types``' classes;
* without it, they are frozen dataclasses with the same fields, the same validation and
  the same meaning (``obs`` has one more row than ``acts``; ``infos`` one dict per action).

Functions here accept either kind (anything with the fields), so code written against
imitation's types keeps working.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray


@runtime_checkable
class TrajectoryLike(Protocol):
    """The fields of imitation's ``Trajectory``."""

    obs: Any
    acts: Any
    infos: Any
    terminal: bool


@runtime_checkable
class TransitionsLike(Protocol):
    """The fields of imitation's ``Transitions``."""

    obs: Any
    acts: Any
    next_obs: Any
    dones: Any
    infos: Any


@dataclasses.dataclass(frozen=True, eq=False)
class _Trajectory:
    """One episode: ``obs`` ``(T + 1, *obs_shape)``, ``acts`` ``(T, *act_shape)``.

    Attributes:
        obs: Observations, one more than actions.
        acts: Actions.
        infos: One info dict per action, or ``None``.
        terminal: Whether the trajectory ends in a terminal state.
    """

    obs: NDArray[Any]
    acts: NDArray[Any]
    infos: NDArray[Any] | None
    terminal: bool

    def __len__(self) -> int:
        return len(self.acts)

    def __post_init__(self) -> None:
        if len(self.obs) != len(self.acts) + 1:
            raise ValueError(
                "expected one more observations than actions: "
                f"{len(self.obs)} != {len(self.acts)} + 1"
            )
        if self.infos is not None and len(self.infos) != len(self.acts):
            raise ValueError(
                "infos when present must be present for each action: "
                f"{len(self.infos)} != {len(self.acts)}"
            )
        if len(self.acts) == 0:
            raise ValueError("Degenerate trajectory: must have at least one action.")


@dataclasses.dataclass(frozen=True, eq=False)
class _TrajectoryWithRew(_Trajectory):
    """A trajectory with one reward per action.

    Attributes:
        rews: Rewards, shape ``(T,)``, floating point.
    """

    rews: NDArray[np.floating[Any]]

    def __post_init__(self) -> None:
        super().__post_init__()
        if np.shape(self.rews) != (len(self.acts),):
            raise ValueError(
                "rewards must be 1D array, one entry for each action: "
                f"{np.shape(self.rews)} != ({len(self.acts)},)"
            )


@dataclasses.dataclass(frozen=True, eq=False)
class _Transitions:
    """Flat ``(s, a, s', done)`` samples, as imitation's ``Transitions``.

    Attributes:
        obs: Observations ``(N, *obs_shape)``.
        acts: Actions ``(N, *act_shape)``.
        infos: Info dicts ``(N,)``.
        next_obs: Next observations ``(N, *obs_shape)``.
        dones: Episode-end flags ``(N,)``.
    """

    obs: NDArray[Any]
    acts: NDArray[Any]
    infos: NDArray[Any]
    next_obs: NDArray[Any]
    dones: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.obs)

    def __post_init__(self) -> None:
        n = len(self.obs)
        for name in ("acts", "infos", "next_obs", "dones"):
            if len(getattr(self, name)) != n:
                raise ValueError(
                    f"obs and {name} must have the same number of timesteps: "
                    f"{n} != {len(getattr(self, name))}"
                )


try:  # imitation's own classes when available (users get the types they know)
    from imitation.data.types import (
        Trajectory as _ImTrajectory,
    )
    from imitation.data.types import (
        TrajectoryWithRew as _ImTrajectoryWithRew,
    )
    from imitation.data.types import (
        Transitions as _ImTransitions,
    )

    HAVE_IMITATION = True
    Trajectory: type = _ImTrajectory
    TrajectoryWithRew: type = _ImTrajectoryWithRew
    Transitions: type = _ImTransitions
except ImportError:  # pragma: no cover - exercised in CI's no-imitation test
    HAVE_IMITATION = False
    Trajectory = _Trajectory
    TrajectoryWithRew = _TrajectoryWithRew
    Transitions = _Transitions


def make_trajectory(
    obs: Any, acts: Any, infos: Any, terminal: bool, rews: Any = None
) -> TrajectoryLike:
    """Build a :data:`Trajectory` (or :data:`TrajectoryWithRew` when ``rews`` is given).

    Args:
        obs: Observations ``(T + 1, *obs_shape)``.
        acts: Actions ``(T, *act_shape)``.
        infos: One dict per action, or ``None``.
        terminal: Whether the episode ended in a terminal state.
        rews: Rewards ``(T,)`` or ``None``.

    Returns:
        The trajectory, of imitation's class when imitation is installed.
    """
    info_arr = None if infos is None else np.array(list(infos), dtype=object)
    if rews is None:
        traj: TrajectoryLike = Trajectory(
            obs=np.asarray(obs), acts=np.asarray(acts), infos=info_arr, terminal=bool(terminal)
        )
    else:
        traj = TrajectoryWithRew(
            obs=np.asarray(obs),
            acts=np.asarray(acts),
            infos=info_arr,
            terminal=bool(terminal),
            rews=np.asarray(rews, dtype=np.float32),
        )
    return traj


def flatten_trajectories(trajectories: Sequence[TrajectoryLike]) -> TransitionsLike:
    """Concatenate trajectories into :data:`Transitions` (as imitation's function does).

    Args:
        trajectories: Episodes.

    Returns:
        All their ``(s, a, s', done)`` samples, ``done`` true on each episode's last step
        when the episode is terminal.
    """
    if len(trajectories) == 0:
        raise ValueError("No trajectories to flatten; pass at least one demonstration.")
    obs, acts, next_obs, dones, infos = [], [], [], [], []
    for traj in trajectories:
        n = len(traj.acts)
        o = np.asarray(traj.obs)
        obs.append(o[:-1])
        next_obs.append(o[1:])
        acts.append(np.asarray(traj.acts))
        done = np.zeros(n, dtype=bool)
        done[-1] = bool(traj.terminal)
        dones.append(done)
        infos.append(
            np.array(list(traj.infos) if traj.infos is not None else [{}] * n, dtype=object)
        )
    transitions: TransitionsLike = Transitions(
        obs=np.concatenate(obs),
        acts=np.concatenate(acts),
        infos=np.concatenate(infos),
        next_obs=np.concatenate(next_obs),
        dones=np.concatenate(dones),
    )
    return transitions
