"""TCL's reward-learning and reward-decomposition settings, as two typed configurations.

:class:`RewardLearningConfig` sets the learned reward ``r_theta = r_p + r_c`` and its IRL
step (the outer ``max_r`` of Eq. j_irl); :class:`DecompositionConfig` sets the
approximated ``J_RD`` of Sec. "Approximation of TCL" and its step. Both are frozen
dataclasses whose fields are checked on construction (a ``ValueError`` names the field);
:class:`~tcl_sb3.tcl.TCL` takes either object or a mapping of its fields (what JSON
configurations give).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from typing import Any, Literal, TypeVar

from tcl_sb3.common.checks import (
    check_choice,
    check_int_sequence,
    check_non_negative,
    check_positive,
    check_positive_ints,
    is_integer,
)
from tcl_sb3.common.reward_nets import FEATURE_TRANSFORMS, NET_INPUTS, FeatureTransform, NetInputs

RewardInputs = NetInputs
REWARD_INPUTS: tuple[RewardInputs, ...] = NET_INPUTS

RewardStructure = Literal["additive", "residual"]
REWARD_STRUCTURES: tuple[RewardStructure, ...] = ("additive", "residual")


def _layers(owner: str, name: str, value: Any) -> tuple[int, ...]:
    return tuple(check_int_sequence(f"{owner}.{name}", value, minimum=1))


@dataclasses.dataclass(frozen=True)
class RewardLearningConfig:
    """The learned reward ``r_theta = r_p + r_c`` and its IRL step (Eq. j_irl).

    The reward step is gradient ascent on ``E_{D_E}[r_theta] - E_pi[r_theta]`` with the
    regulariser ``c_2 (E_D[r^2] + E_pi[r^2]) + c_gp E[||grad_x r(x)||^2]`` (see
    :meth:`~tcl_sb3.tcl.TCL.irl_loss`), one Adam step every ``update_interval``
    :meth:`~tcl_sb3.tcl.TCL.train` calls on ``batch_size`` demonstration and agent
    transitions each.

    Attributes:
        structure: How ``r_theta`` is built. ``"additive"``: ``r_theta = r_p + r_c`` with
            ``r_c`` its own MLP on TCL's ``constraint_obs_indices`` (the constraint
            ``r = r_p + r_c`` of Eq. problem built into the model: the IRL step trains
            both terms, the decomposition step ``r_p``), so that ``c = -r_c`` reads only
            task-agnostic inputs. ``"residual"``: ``r_theta`` is one MLP on the whole
            observation and ``r_c = r_theta - r_p`` (the paper's literal construction;
            ``c`` then reads every input of ``r_theta``).
        inputs: Inputs of ``r_c`` (additive) or ``r_theta`` (residual): ``"state"``
            (``r(s')``) or ``"state_action"`` (``r(s', a)``).
        net_arch: Hidden layers of the ``r_c`` (additive) or ``r_theta`` (residual) MLP.
        task_net_arch: Hidden layers of the ``r_p`` MLP on the task features; ``()`` makes
            ``r_p`` linear in them (the linear family of ``R_p``).
        task_feature_transform: ``"none"``: ``r_p`` reads the task features as they are;
            ``"norm"``: their Euclidean norm only (the paper's distance ``d`` to the goal
            when the features are the displacement from it). ``None``: the env's declared
            ``task_feature_transform``, else ``"none"``.
        lr: Adam learning rate of the reward step, > 0.
        update_interval: Run the reward step every this many ``train`` calls (every env
            step with ``train_freq=1``), >= 1.
        batch_size: Demonstration and agent transitions per reward step (each), >= 1.
        l2_coef: ``c_2`` of the L2 penalty on reward values, >= 0; it bounds the
            maximiser to ``[-1/(2 c_2), 1/(2 c_2)]``, which keeps the step well posed.
        grad_penalty_coef: ``c_gp`` of the zero-centred gradient penalty on interpolates
            of demonstration and agent inputs (as in DAC), >= 0 (0: off).

    Raises:
        ValueError: Naming the field that is of the wrong kind, out of range or unknown.
    """

    structure: RewardStructure = "additive"
    inputs: RewardInputs = "state"
    net_arch: Sequence[int] = (64, 64)
    task_net_arch: Sequence[int] = (64, 64)
    task_feature_transform: FeatureTransform | None = None
    lr: float = 3e-4
    update_interval: int = 1
    batch_size: int = 256
    l2_coef: float = 0.5
    grad_penalty_coef: float = 1.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        check_choice(f"{owner}.structure", self.structure, REWARD_STRUCTURES)
        check_choice(f"{owner}.inputs", self.inputs, REWARD_INPUTS)
        if self.task_feature_transform is not None:
            check_choice(
                f"{owner}.task_feature_transform", self.task_feature_transform, FEATURE_TRANSFORMS
            )
        object.__setattr__(self, "net_arch", _layers(owner, "net_arch", self.net_arch))
        object.__setattr__(
            self, "task_net_arch", _layers(owner, "task_net_arch", self.task_net_arch)
        )
        check_positive(**{f"{owner}.lr": self.lr})
        check_positive_ints(
            **{
                f"{owner}.update_interval": self.update_interval,
                f"{owner}.batch_size": self.batch_size,
            }
        )
        check_non_negative(
            **{
                f"{owner}.l2_coef": self.l2_coef,
                f"{owner}.grad_penalty_coef": self.grad_penalty_coef,
            }
        )


@dataclasses.dataclass(frozen=True)
class DecompositionConfig:
    """The reward decomposition: the approximated ``J_RD`` of Sec. "Approximation of TCL".

    ``J_RD = kl_coef * KL(exp(Q_p(s,.)/alpha)/Z_p || exp(Q(s,.)/alpha)/Z)
    + bellman_coef * ||Q_p(s,a) - (r_p(s,a) + gamma V_p(s'))||^2``, minimised over ``r_p``
    and the task critic ``Q_p`` with SAC's ``Q`` fixed and ``alpha`` SAC's temperature (see
    :meth:`~tcl_sb3.tcl.TCL.decomposition_loss`); one Adam step every ``update_interval``
    :meth:`~tcl_sb3.tcl.TCL.train` calls on ``batch_size`` agent states.

    Attributes:
        kl_coef: Weight of the KL term, >= 0 (1 in the paper; 0 is an ablation).
        bellman_coef: Weight of the Bellman term, the paper's ``alpha`` (1 in the paper;
            0 is an ablation), >= 0.
        lr: Adam learning rate of ``r_p`` and ``Q_p``, > 0.
        update_interval: Run the decomposition step every this many ``train`` calls, >= 1.
        batch_size: States per decomposition step, >= 1.
        uniform_samples: Actions per state drawn uniformly over the action box to estimate
            the normalisers ``Z_p`` and ``Z`` of the KL term, >= 0.
        policy_samples: Actions per state drawn from ``pi`` (importance-weighted against
            the mixture proposal), which put samples where ``Q`` peaks, >= 0. With
            ``kl_coef > 0`` the two counts sum to at least 2.
        task_critic_net_arch: Hidden layers of ``Q_p``; ``None``: the critics'.

    Raises:
        ValueError: Naming the field that is of the wrong kind or out of range.
    """

    kl_coef: float = 1.0
    bellman_coef: float = 1.0
    lr: float = 3e-4
    update_interval: int = 1
    batch_size: int = 64
    uniform_samples: int = 16
    policy_samples: int = 16
    task_critic_net_arch: Sequence[int] | None = None

    def __post_init__(self) -> None:
        owner = type(self).__name__
        check_non_negative(
            **{f"{owner}.kl_coef": self.kl_coef, f"{owner}.bellman_coef": self.bellman_coef}
        )
        check_positive(**{f"{owner}.lr": self.lr})
        check_positive_ints(
            **{
                f"{owner}.update_interval": self.update_interval,
                f"{owner}.batch_size": self.batch_size,
            }
        )
        for name in ("uniform_samples", "policy_samples"):
            value = getattr(self, name)
            if not (is_integer(value) and value >= 0):
                raise ValueError(f"`{owner}.{name}` must be an integer >= 0, got {value!r}.")
        if self.kl_coef > 0.0 and self.uniform_samples + self.policy_samples < 2:
            raise ValueError(
                f"The KL term needs at least 2 sampled actions per state: raise "
                f"`{owner}.uniform_samples` ({self.uniform_samples}) or "
                f"`{owner}.policy_samples` ({self.policy_samples})."
            )
        if self.task_critic_net_arch is not None:
            object.__setattr__(
                self,
                "task_critic_net_arch",
                _layers(owner, "task_critic_net_arch", self.task_critic_net_arch),
            )


ConfigT = TypeVar("ConfigT", RewardLearningConfig, DecompositionConfig)


def as_config(
    cls: type[ConfigT], value: ConfigT | Mapping[str, Any] | None, argument: str
) -> ConfigT:
    """``value`` as a ``cls``: the object itself, built from a mapping, or the defaults.

    Args:
        cls: :class:`RewardLearningConfig` or :class:`DecompositionConfig`.
        value: An instance, a mapping of its fields, or ``None`` (every default).
        argument: The constructor argument, for the error message.

    Returns:
        The configuration.

    Raises:
        ValueError: On a mapping with a key that is no field, a value of another type, or
            a bad field value.
    """
    if value is None:
        return cls()
    if isinstance(value, cls):
        return value
    if not isinstance(value, Mapping):
        raise ValueError(
            f"`{argument}` must be a {cls.__name__} or a mapping of its fields, got {value!r}."
        )
    fields = [field.name for field in dataclasses.fields(cls)]
    unknown = sorted(set(value) - set(fields))
    if unknown:
        raise ValueError(
            f"`{argument}` has no field {', '.join(map(repr, unknown))}; "
            f"{cls.__name__}'s fields are {fields}."
        )
    return cls(**value)


__all__ = [
    "REWARD_INPUTS",
    "REWARD_STRUCTURES",
    "DecompositionConfig",
    "RewardInputs",
    "RewardLearningConfig",
    "RewardStructure",
    "as_config",
]
