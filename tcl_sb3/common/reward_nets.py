"""Reward networks: a differentiable ``forward`` on tensors and a numpy ``predict``.

In the shape of imitation's ``RewardNet``: ``forward`` takes batched tensors and returns
one reward per transition; ``predict`` is the numpy, no-gradient view of the same function.
Every net is described by a small JSON-serialisable :meth:`RewardNet.config`, so that its
weights can be saved as plain arrays and rebuilt without executing code
(:mod:`tcl_sb3.common.constraint`).

Input convention (the one of ``tcl_gym``'s batched ``task_reward(obs, action)`` and
``cost(obs, action)``): a reward is a function of the observation *returned by* a step
(the state after the action) and of the action that led to it. In a replay-buffer
transition ``(s, a, s')`` that is ``r(s', a)``; the critics still score ``Q(s, a)``.
Actions are the *normalised* actions in ``[-1, 1]`` that SB3's policies output and store
(:meth:`stable_baselines3.common.policies.BasePolicy.scale_action`); the user-facing
objects of :mod:`tcl_sb3.common.constraint` take env actions and normalise them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
import torch as th
from torch import nn

from tcl_sb3.common.safe_load import json_int_list, mlp_parameter_shapes

#: Activation names accepted by :class:`MlpRewardNet` (names keep the config JSON-only).
#: What a learned net reads: ``(s', a)`` or ``s'`` only (its ``use_action``).
NetInputs = Literal["state", "state_action"]
NET_INPUTS: tuple[NetInputs, ...] = ("state", "state_action")

ACTIVATIONS: dict[str, type[nn.Module]] = {
    "relu": nn.ReLU,
    "tanh": nn.Tanh,
    "elu": nn.ELU,
    "leaky_relu": nn.LeakyReLU,
    "silu": nn.SiLU,
}

FeatureTransform = Literal["none", "norm"]
FEATURE_TRANSFORMS: tuple[FeatureTransform, ...] = ("none", "norm")


class RewardNet(nn.Module):
    """Base class: a reward ``r(obs, action)`` on batched tensors.

    Args:
        observation_dim: Size of a (flat) observation.
        action_dim: Size of a (flat, normalised) action.
    """

    def __init__(self, observation_dim: int, action_dim: int) -> None:
        super().__init__()
        if observation_dim < 1 or action_dim < 1:
            raise ValueError(
                f"observation_dim and action_dim must be >= 1, got {observation_dim}, {action_dim}."
            )
        self.observation_dim = int(observation_dim)
        self.action_dim = int(action_dim)

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The reward of each transition.

        Args:
            obs: Observations after the step, shape ``(batch, observation_dim)``.
            actions: Normalised actions, shape ``(batch, action_dim)``.

        Returns:
            Rewards, shape ``(batch,)``.
        """
        raise NotImplementedError

    def config(self) -> dict[str, Any]:
        """A JSON-serialisable description of the net (weights excluded).

        :func:`reward_net_from_config` rebuilds the net from it.
        """
        raise NotImplementedError

    def _check_inputs(self, obs: th.Tensor, actions: th.Tensor) -> None:
        assert obs.ndim == 2 and obs.shape[1] == self.observation_dim, (
            f"obs must have shape (batch, {self.observation_dim}), got {tuple(obs.shape)}"
        )
        assert actions.ndim == 2 and actions.shape[1] == self.action_dim, (
            f"actions must have shape (batch, {self.action_dim}), got {tuple(actions.shape)}"
        )
        assert obs.shape[0] == actions.shape[0], "obs and actions have different batch sizes"

    @property
    def device(self) -> th.device:
        """The device of the net's parameters (CPU for a net without parameters)."""
        for param in self.parameters():
            return param.device
        return th.device("cpu")

    def predict(self, obs: Any, actions: Any) -> np.ndarray:
        """``forward`` on numpy arrays of any batch shape, without gradient.

        Args:
            obs: Observations after the step, shape ``(..., observation_dim)``.
            actions: Normalised actions, shape ``(..., action_dim)``.

        Returns:
            Rewards, shape ``(...)``, ``float64``.
        """
        obs_arr = np.asarray(obs, dtype=np.float32)
        act_arr = np.asarray(actions, dtype=np.float32)
        if obs_arr.shape[-1:] != (self.observation_dim,) or act_arr.shape[-1:] != (
            self.action_dim,
        ):
            raise ValueError(
                f"Expected observations of shape (..., {self.observation_dim}) and actions of "
                f"shape (..., {self.action_dim}), got {obs_arr.shape} and {act_arr.shape}."
            )
        batch_shape = np.broadcast_shapes(obs_arr.shape[:-1], act_arr.shape[:-1])
        obs_flat = np.broadcast_to(obs_arr, (*batch_shape, self.observation_dim)).reshape(
            -1, self.observation_dim
        )
        act_flat = np.broadcast_to(act_arr, (*batch_shape, self.action_dim)).reshape(
            -1, self.action_dim
        )
        device = self.device
        with th.no_grad():  # np.array copies the read-only broadcast views
            out = self(
                th.as_tensor(np.array(obs_flat), device=device),
                th.as_tensor(np.array(act_flat), device=device),
            )
        return out.cpu().numpy().astype(np.float64).reshape(batch_shape)


class MlpRewardNet(RewardNet):
    """An MLP reward on a subset of the observation, and optionally on the action.

    With ``hidden_sizes=()`` the net is linear in its inputs (the "linear family on given
    basis features" of the task-reward space).

    Args:
        observation_dim: Size of an observation.
        action_dim: Size of an action.
        obs_indices: The observation components the reward reads (``None``: all of them),
            e.g. the env's ``task_feature_indices`` for the task reward ``r_p``.
        use_action: Whether the reward also reads the (normalised) action.
        feature_transform: ``"none"``: the selected components as they are. ``"norm"``:
            their Euclidean norm only, one input (the distance to the goal when the
            components are a displacement from it: the paper's feature ``d``).
        hidden_sizes: Widths of the hidden layers (``()``: linear).
        activation: Name of the hidden activation, one of :data:`ACTIVATIONS`.

    Raises:
        ValueError: On an out-of-range index, an unknown transform or activation.
    """

    def __init__(
        self,
        observation_dim: int,
        action_dim: int,
        *,
        obs_indices: Sequence[int] | None = None,
        use_action: bool = True,
        feature_transform: FeatureTransform = "none",
        hidden_sizes: Sequence[int] = (64, 64),
        activation: str = "relu",
    ) -> None:
        super().__init__(observation_dim, action_dim)
        indices = list(range(observation_dim)) if obs_indices is None else list(obs_indices)
        if not indices:
            raise ValueError("obs_indices must select at least one observation component.")
        for index in indices:
            if not isinstance(index, int | np.integer) or not 0 <= int(index) < observation_dim:
                raise ValueError(
                    f"obs_indices must be integers in [0, {observation_dim}), got {obs_indices}."
                )
        if feature_transform not in FEATURE_TRANSFORMS:
            raise ValueError(
                f"Unknown feature_transform {feature_transform!r}; valid ones are "
                f"{FEATURE_TRANSFORMS}."
            )
        if activation not in ACTIVATIONS:
            raise ValueError(
                f"Unknown activation {activation!r}; valid ones are {sorted(ACTIVATIONS)}."
            )
        sizes = [int(size) for size in hidden_sizes]
        if any(size < 1 for size in sizes):
            raise ValueError(f"hidden_sizes must be positive integers, got {hidden_sizes}.")
        self.obs_indices = [int(i) for i in indices]
        self.use_action = bool(use_action)
        self.feature_transform: FeatureTransform = feature_transform
        self.hidden_sizes = sizes
        self.activation = activation
        self._index: th.Tensor
        self.register_buffer(
            "_index", th.as_tensor(self.obs_indices, dtype=th.long), persistent=False
        )

        in_dim = 1 if feature_transform == "norm" else len(self.obs_indices)
        if self.use_action:
            in_dim += action_dim
        layers: list[nn.Module] = []
        for size in sizes:
            layers += [nn.Linear(in_dim, size), ACTIVATIONS[activation]()]
            in_dim = size
        layers.append(nn.Linear(in_dim, 1))
        self.mlp = nn.Sequential(*layers)

    def features(self, obs: th.Tensor) -> th.Tensor:
        """The observation part of the net's input, shape ``(batch, n_features)``."""
        selected = obs.index_select(-1, self._index)
        if self.feature_transform == "norm":
            # sqrt(sum x^2 + eps): the norm, with a finite gradient at 0
            return th.sqrt(selected.square().sum(dim=-1, keepdim=True) + 1e-12)
        return selected

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The reward of each transition (see :meth:`RewardNet.forward`)."""
        self._check_inputs(obs, actions)
        inputs = self.features(obs)
        if self.use_action:
            inputs = th.cat([inputs, actions], dim=-1)
        return self.mlp(inputs).squeeze(-1)

    def config(self) -> dict[str, Any]:
        """The constructor arguments, JSON-serialisable."""
        return {
            "class": "MlpRewardNet",
            "observation_dim": self.observation_dim,
            "action_dim": self.action_dim,
            "obs_indices": list(self.obs_indices),
            "use_action": self.use_action,
            "feature_transform": self.feature_transform,
            "hidden_sizes": list(self.hidden_sizes),
            "activation": self.activation,
        }


class SumRewardNet(RewardNet):
    """The sum of reward nets, ``sum_k net_k(obs, action)``, trained as one reward.

    TCL's additive reward structure, ``r = r_p + r_c`` (paper Eq. problem's constraint
    ``r = r_p + r_c``), with ``r_p`` and ``r_c`` as separate nets on their own inputs. Its
    parameters are its terms'. It is saved term by term (as a
    :class:`tcl_sb3.common.constraint.LearnedReward` of several terms), not as one net.

    Args:
        terms: The nets, all of the same observation and action sizes.

    Raises:
        ValueError: On no terms or nets of different sizes.
    """

    def __init__(self, *terms: RewardNet) -> None:
        if not terms:
            raise ValueError("A SumRewardNet needs at least one term.")
        sizes = {(net.observation_dim, net.action_dim) for net in terms}
        if len(sizes) != 1:
            raise ValueError(f"The terms of a sum must share their sizes, got {sorted(sizes)}.")
        super().__init__(terms[0].observation_dim, terms[0].action_dim)
        self.terms = nn.ModuleList(terms)

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The sum of the terms' rewards (see :meth:`RewardNet.forward`)."""
        total = self.terms[0](obs, actions)
        for net in self.terms[1:]:
            total = total + net(obs, actions)
        return total

    def config(self) -> dict[str, Any]:
        """Refuses: a sum is saved term by term (see the class docstring)."""
        raise ValueError("A SumRewardNet is saved term by term: save a LearnedReward of its terms.")


OutputTransform = Literal["sigmoid", "log_sigmoid"]
OUTPUT_TRANSFORMS: tuple[OutputTransform, ...] = ("sigmoid", "log_sigmoid")


class TransformedRewardNet(RewardNet):
    """A squashed :class:`MlpRewardNet`: ``transform(base(obs, action))``.

    The learned function of a classifier-based constraint learner is a probability read
    through its logit ``L = base(obs, action)``: ``"sigmoid"`` gives ``sigmoid(L)`` (e.g.
    ICRL's feasibility ``zeta``, ICL-Soft's bounded cost), ``"log_sigmoid"`` gives
    ``log sigmoid(L)`` (e.g. the log-probability ``log D`` of a GAIL discriminator). The
    baselines of :mod:`tcl_sb3.baselines` store their constraints with it, so that the
    files stay plain weights plus JSON.

    Args:
        base: The logit net.
        transform: ``"sigmoid"`` or ``"log_sigmoid"``.

    Raises:
        ValueError: On an unknown transform or a base that is not an ``MlpRewardNet``.
    """

    def __init__(self, base: MlpRewardNet, transform: OutputTransform) -> None:
        if not isinstance(base, MlpRewardNet):
            raise ValueError(f"The base must be an MlpRewardNet, got {type(base).__name__}.")
        if transform not in OUTPUT_TRANSFORMS:
            raise ValueError(
                f"Unknown transform {transform!r}; valid ones are {OUTPUT_TRANSFORMS}."
            )
        super().__init__(base.observation_dim, base.action_dim)
        self.base = base
        self.transform: OutputTransform = transform

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """``transform(base(obs, actions))`` (see :meth:`RewardNet.forward`)."""
        logits = self.base(obs, actions)
        if self.transform == "sigmoid":
            return th.sigmoid(logits)
        return nn.functional.logsigmoid(logits)

    def config(self) -> dict[str, Any]:
        """The transform and the base net's config, JSON-serialisable."""
        return {
            "class": "TransformedRewardNet",
            "transform": self.transform,
            "base": self.base.config(),
        }


class GroundTruthRewardNet(RewardNet):
    """Not a learned net: wraps a batched numpy reward ``fn(obs, action)``.

    Used by TCL's ground-truth debugging check (``tests/test_tcl.py``) for the env's true
    ``task_reward``. It has no parameters, no gradient and cannot be saved.

    Args:
        fn: ``fn(obs, action) -> rewards`` on numpy batches (env actions).
        observation_dim: Size of an observation.
        action_dim: Size of an action.
        action_low: Lower bound of the env's action box (to unnormalise actions).
        action_high: Upper bound of the env's action box.
    """

    def __init__(
        self,
        fn: Any,
        observation_dim: int,
        action_dim: int,
        action_low: np.ndarray,
        action_high: np.ndarray,
    ) -> None:
        super().__init__(observation_dim, action_dim)
        self.fn = fn
        self.action_low = np.asarray(action_low, dtype=np.float64)
        self.action_high = np.asarray(action_high, dtype=np.float64)

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The wrapped function's rewards, as a tensor without gradient."""
        self._check_inputs(obs, actions)
        act = actions.detach().cpu().numpy().astype(np.float64)
        env_actions = self.action_low + 0.5 * (act + 1.0) * (self.action_high - self.action_low)
        out = np.asarray(self.fn(obs.detach().cpu().numpy(), env_actions), dtype=np.float32)
        return th.as_tensor(out.reshape(-1), device=obs.device)

    def config(self) -> dict[str, Any]:
        """Refuses: a ground-truth function is not a learned, saveable net."""
        raise ValueError("A ground-truth reward (debugging flag) cannot be saved.")


def _short(config: Any) -> str:
    """A config for a message, cut to 200 characters (a file's config may be huge)."""
    text = repr(config)
    return text if len(text) <= 200 else f"{text[:200]}..."


def reward_net_parameter_shapes(config: Any) -> dict[str, tuple[int, ...]]:
    """The ``state_dict`` shapes of the net :func:`reward_net_from_config` builds, unbuilt.

    A loader compares them with a file's stored weights before building anything. The net
    must be within the caps of :mod:`tcl_sb3.common.safe_load`
    (:data:`~tcl_sb3.common.safe_load.MAX_HIDDEN_LAYERS`,
    :data:`~tcl_sb3.common.safe_load.MAX_NET_PARAMETERS`).

    Args:
        config: A description from :meth:`RewardNet.config`.

    Returns:
        Parameter name -> shape (``mlp.0.weight``, ...; ``base.`` first for a
        :class:`TransformedRewardNet`).

    Raises:
        ValueError: On an unknown class, a malformed config, or a net over the caps.
    """
    if not isinstance(config, dict):
        raise ValueError(f"A reward-net config must be a dict, got {type(config).__name__}.")
    kind = config.get("class")
    if kind == "TransformedRewardNet":
        base = config.get("base")
        # One level only: the base is a plain MlpRewardNet (no recursion on file input)
        if not isinstance(base, dict) or base.get("class") != "MlpRewardNet":
            raise ValueError(
                f"Malformed TransformedRewardNet config {_short(config)}: its 'base' must be "
                "an MlpRewardNet config."
            )
        transform = config.get("transform")
        if transform not in OUTPUT_TRANSFORMS:
            raise ValueError(
                f"Unknown transform {transform!r} in {_short(config)}; valid ones are "
                f"{OUTPUT_TRANSFORMS}."
            )
        return {f"base.{k}": v for k, v in reward_net_parameter_shapes(base).items()}
    if kind != "MlpRewardNet":
        raise ValueError(
            f"Unknown reward-net class {kind!r}; valid ones are ['MlpRewardNet', "
            "'TransformedRewardNet']."
        )
    missing = [
        key
        for key in ("action_dim", "obs_indices", "use_action", "feature_transform", "hidden_sizes")
        if key not in config
    ]
    if missing:
        raise ValueError(f"Malformed MlpRewardNet config {_short(config)}: no {missing}.")
    obs_indices = json_int_list(config["obs_indices"], name="obs_indices", minimum=0)
    hidden_sizes = json_int_list(config["hidden_sizes"], name="hidden_sizes", minimum=1)
    action_dim = json_int_list([config["action_dim"]], name="action_dim", minimum=1)[0]
    if not isinstance(config["use_action"], bool):
        raise ValueError(f"`use_action` must be true or false, got {config['use_action']!r}.")
    if config["feature_transform"] not in FEATURE_TRANSFORMS:
        raise ValueError(
            f"Unknown feature_transform {config['feature_transform']!r}; valid ones are "
            f"{FEATURE_TRANSFORMS}."
        )
    in_dim = 1 if config["feature_transform"] == "norm" else len(obs_indices)
    if config["use_action"]:
        in_dim += action_dim
    layers = mlp_parameter_shapes(in_dim, hidden_sizes, 1, what="MlpRewardNet config")
    shapes: dict[str, tuple[int, ...]] = {}
    for k, (weight, bias) in enumerate(layers):
        # nn.Sequential numbers the Linear layers 0, 2, 4, ... (activations in between)
        shapes[f"mlp.{2 * k}.weight"] = weight
        shapes[f"mlp.{2 * k}.bias"] = bias
    return shapes


def reward_net_from_config(config: dict[str, Any]) -> RewardNet:
    """Rebuild a reward net (random weights) from :meth:`RewardNet.config`.

    The config is checked first, caps included (:func:`reward_net_parameter_shapes`), so a
    config from a file never builds a net larger than the caps allow.

    Args:
        config: The description.

    Returns:
        The net.

    Raises:
        ValueError: On an unknown class, bad arguments, or a net over the caps.
    """
    reward_net_parameter_shapes(config)
    if config["class"] == "TransformedRewardNet":
        base_net = reward_net_from_config(config["base"])
        assert isinstance(base_net, MlpRewardNet)
        return TransformedRewardNet(base_net, config["transform"])
    try:
        return MlpRewardNet(
            int(config["observation_dim"]),
            int(config["action_dim"]),
            obs_indices=[int(i) for i in config["obs_indices"]],
            use_action=bool(config["use_action"]),
            feature_transform=config["feature_transform"],
            hidden_sizes=[int(s) for s in config["hidden_sizes"]],
            activation=str(config["activation"]),
        )
    except (KeyError, TypeError) as error:
        raise ValueError(f"Malformed MlpRewardNet config {_short(config)}: {error!r}.") from None


def n_parameters(net: nn.Module) -> int:
    """Number of scalar parameters of ``net``."""
    return sum(math.prod(p.shape) for p in net.parameters())


__all__ = [
    "ACTIVATIONS",
    "FEATURE_TRANSFORMS",
    "NET_INPUTS",
    "OUTPUT_TRANSFORMS",
    "FeatureTransform",
    "GroundTruthRewardNet",
    "MlpRewardNet",
    "NetInputs",
    "OutputTransform",
    "RewardNet",
    "SumRewardNet",
    "TransformedRewardNet",
    "n_parameters",
    "reward_net_from_config",
    "reward_net_parameter_shapes",
]
