"""The keyword arguments of :class:`~tcl_sb3.sac_lag.base.SACBase`, typed once (PEP 692).

The learners built on SACBase (SACLag, TQCLag, CrossQLag, TCL) take SAC's arguments as
``**kwargs: Unpack[...]`` of these dictionaries and pass them on: each argument is
documented, with its default, once, on :class:`~tcl_sb3.sac_lag.base.SACBase`. The
dictionaries differ only in the arguments a learner takes itself, with a default of its
own (CrossQ's ``learning_rate``, TCL's ``ent_coef`` and ``demonstrations``) or not at all
(CrossQ has no ``tau`` or ``target_update_interval``: no target networks).
"""

from __future__ import annotations

from typing import Any, TypedDict

import torch as th
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.type_aliases import Schedule

from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag.buffers import CostReplayBuffer


class CommonSACKwargs(TypedDict, total=False):
    """The arguments of SACBase that every learner on it takes with SACBase's default.

    Not ``_init_setup_model``, which a learner that builds networks of its own takes itself.
    """

    demonstration_ratio: float
    buffer_size: int
    learning_starts: int
    batch_size: int
    gamma: float
    train_freq: int | tuple[int, str]
    gradient_steps: int
    action_noise: ActionNoise | None
    replay_buffer_class: type[CostReplayBuffer] | None
    replay_buffer_kwargs: dict[str, Any] | None
    optimize_memory_usage: bool
    target_entropy: str | float
    use_sde: bool
    sde_sample_freq: int
    use_sde_at_warmup: bool
    stats_window_size: int
    tensorboard_log: str | None
    policy_kwargs: dict[str, Any] | None
    verbose: int
    seed: int | None
    device: th.device | str


class TargetNetworkKwargs(CommonSACKwargs, total=False):
    """:class:`CommonSACKwargs` and the target networks' arguments (TCL's SAC arguments)."""

    learning_rate: float | Schedule
    tau: float
    target_update_interval: int


class SACKwargs(TargetNetworkKwargs, total=False):
    """Every keyword argument of SACBase (those of SACLag and TQCLag)."""

    demonstrations: Demonstrations | None
    ent_coef: str | float
    _init_setup_model: bool


class CrossQKwargs(CommonSACKwargs, total=False):
    """SACBase's keyword arguments that CrossQ takes with SACBase's default."""

    demonstrations: Demonstrations | None
    ent_coef: str | float
    _init_setup_model: bool


__all__ = ["CommonSACKwargs", "CrossQKwargs", "SACKwargs", "TargetNetworkKwargs"]
