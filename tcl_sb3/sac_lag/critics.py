"""EnsembleCritic: ``n_critics`` Q-networks evaluated as one batched network.

SB3's :class:`~stable_baselines3.common.policies.ContinuousCritic` runs its heads one after
the other (one ``nn.Sequential`` each, then a ``cat``). At SAC's network sizes on a CPU, a
gradient step costs per PyTorch op, not per flop, so :class:`EnsembleCritic` stores each
layer's weights of all heads as one ``(n_critics, in, out)`` tensor and evaluates every head
with one batched matrix product per layer (``torch.baddbmm``), forward and backward. Each
head is the same function as a ``ContinuousCritic`` head with the same weights
(``tests/test_ensemble_critic.py``), and is initialised as ``nn.Linear`` initialises its
layers.

:func:`fused_q_values` evaluates several compatible ensembles (a constrained learner's reward
and cost critics) as one: their layers concatenated along the head axis, one batched product
per layer for all of them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.preprocessing import get_action_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from torch import nn
from torch.nn import functional as F


class EnsembleCritic(BaseModel):
    """``n_critics`` MLP Q-networks ``Q_i(s, a)`` with their layers batched across heads.

    A drop-in for SB3's ``ContinuousCritic`` (same constructor, ``forward`` returns one
    ``(batch, 1)`` tensor per head, ``q1_forward`` the first head's), plus
    :meth:`q_values`, every head as one ``(n_critics, batch, 1)`` tensor, which the
    learners' updates read.

    Args:
        observation_space: Observation space.
        action_space: Action space (a ``Box``).
        net_arch: Hidden layer sizes of each head.
        features_extractor: The features extractor of the observations.
        features_dim: Its number of features.
        activation_fn: Activation between layers (an elementwise module).
        normalize_images: Whether to divide image observations by 255.
        n_critics: Number of heads, >= 1.
        share_features_extractor: Whether the features extractor is the actor's (then it
            gets no gradient from the critic losses, as in SB3).

    Raises:
        ValueError: If ``n_critics`` < 1 or a layer size is < 1.
    """

    features_extractor: BaseFeaturesExtractor

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        net_arch: list[int],
        features_extractor: BaseFeaturesExtractor,
        features_dim: int,
        activation_fn: type[nn.Module] = nn.ReLU,
        normalize_images: bool = True,
        n_critics: int = 2,
        share_features_extractor: bool = True,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            features_extractor=features_extractor,
            normalize_images=normalize_images,
        )
        if n_critics < 1:
            raise ValueError(f"`n_critics` must be >= 1, got {n_critics}.")
        if any(size < 1 for size in net_arch):
            raise ValueError(f"Every layer size of `net_arch` must be >= 1, got {net_arch}.")
        self.share_features_extractor = share_features_extractor
        self.n_critics = n_critics
        sizes = [features_dim + get_action_dim(action_space), *net_arch, 1]
        #: Parameter names of each layer: ``weight{j}`` ``(n_critics, in, out)`` and
        #: ``bias{j}`` ``(n_critics, 1, out)``.
        self.layer_names: tuple[tuple[str, str], ...] = tuple(
            (f"weight{j}", f"bias{j}") for j in range(len(sizes) - 1)
        )
        for (weight_name, bias_name), fan_in, fan_out in zip(
            self.layer_names, sizes[:-1], sizes[1:], strict=True
        ):
            # nn.Linear's default initialisation, U(-1/sqrt(fan_in), 1/sqrt(fan_in)), per head
            bound = 1.0 / math.sqrt(fan_in)
            weight = th.empty(n_critics, fan_in, fan_out).uniform_(-bound, bound)
            bias = th.empty(n_critics, 1, fan_out).uniform_(-bound, bound)
            self.register_parameter(weight_name, nn.Parameter(weight))
            self.register_parameter(bias_name, nn.Parameter(bias))
        self.activation = activation_fn()

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        weights = [self._parameters[name] for name, _ in self.layer_names]
        assert all(weight is not None for weight in weights)
        data.update(
            net_arch=[int(w.shape[2]) for w in weights[:-1]],  # type: ignore[union-attr]
            features_dim=int(weights[0].shape[1])  # type: ignore[union-attr]
            - get_action_dim(self.action_space),
            activation_fn=type(self.activation),
            n_critics=self.n_critics,
            share_features_extractor=self.share_features_extractor,
        )
        return data

    def q_values(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """Every head's ``Q_i(s, a)``.

        Args:
            obs: Observations, ``(batch, *obs_shape)``.
            actions: Actions scaled to ``[-1, 1]``, ``(batch, action_dim)``.

        Returns:
            ``(n_critics, batch, 1)``.
        """
        return _ensemble_forward(
            self._inputs(obs, actions, self.n_critics), self.layers(), self.activation
        )

    def _inputs(self, obs: th.Tensor, actions: th.Tensor, n_heads: int) -> th.Tensor:
        """``[features(s), a]``, broadcast to ``(n_heads, batch, features_dim + action_dim)``."""
        # As SB3: a shared features extractor is trained by the actor only
        with th.set_grad_enabled(not self.share_features_extractor):
            features = self.extract_features(obs, self.features_extractor)
        return th.cat([features, actions], dim=1).expand(n_heads, -1, -1)

    def layers(self) -> list[tuple[th.Tensor, th.Tensor]]:
        """Each layer's ``(weight, bias)``: ``(n_critics, in, out)`` and ``(n_critics, 1, out)``."""
        params = self._parameters  # a dict lookup: nn.Module.__getattr__ costs per call
        return [(params[w], params[b]) for w, b in self.layer_names]  # type: ignore[misc]

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, ...]:
        """Every head's ``Q_i(s, a)``, one ``(batch, 1)`` tensor each (SB3's interface)."""
        return tuple(self.q_values(obs, actions).unbind(0))

    def q1_forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The first head's ``Q_1(s, a)``, ``(batch, 1)`` (SB3's interface, for TD3/DDPG)."""
        return self.q_values(obs, actions)[0]

    def load_sb3_state_dict(self, state_dict: dict[str, th.Tensor]) -> None:
        """Load the weights of an SB3 ``ContinuousCritic`` with the same architecture.

        Args:
            state_dict: ``ContinuousCritic.state_dict()``: ``qf{i}.{j}.weight`` and
                ``.bias`` per head ``i`` and linear layer ``j``, and the features extractor.

        Raises:
            ValueError: If the heads, layers or shapes do not match this critic's.
        """
        layers = sorted({int(key.split(".")[1]) for key in state_dict if key.startswith("qf0.")})
        if len(layers) != len(self.layer_names):
            raise ValueError(
                f"The SB3 critic has {len(layers)} linear layers per head, this one "
                f"{len(self.layer_names)}."
            )
        converted = {
            key: value for key, value in state_dict.items() if key.startswith("features_extractor")
        }
        for (weight_name, bias_name), layer in zip(self.layer_names, layers, strict=True):
            heads = [f"qf{i}.{layer}" for i in range(self.n_critics)]
            missing = [head for head in heads if f"{head}.weight" not in state_dict]
            if missing or f"qf{self.n_critics}.{layer}.weight" in state_dict:
                raise ValueError(
                    f"The SB3 critic's heads do not match this critic's {self.n_critics}."
                )
            converted[weight_name] = th.stack([state_dict[f"{head}.weight"].T for head in heads])
            converted[bias_name] = th.stack(
                [state_dict[f"{head}.bias"].reshape(1, -1) for head in heads]
            )
        own = self.state_dict()
        for key, value in converted.items():
            expected = own[key].shape
            if value.shape != expected:
                raise ValueError(f"{key}: shape {tuple(value.shape)}, expected {tuple(expected)}.")
        self.load_state_dict(converted)


QValues = th.Tensor | tuple[th.Tensor, ...]
"""A critic's heads: one ``(n_heads, batch, 1)`` tensor, or one ``(batch, 1)`` per head."""


def twin_td_loss(current_q_values: QValues, target: th.Tensor) -> th.Tensor:
    """SAC's critic loss ``0.5 * sum_i MSE(Q_i, target)`` over a critic's heads.

    Args:
        current_q_values: ``Q_i(s, a)`` of each head: ``(n_heads, batch, 1)``, or a tuple
            of ``(batch, 1)`` tensors.
        target: The Bellman target, shape ``(batch, 1)``, without gradient.

    Returns:
        The scalar loss.
    """
    if isinstance(current_q_values, th.Tensor):
        # sum_i mean_b = n_heads * (mean over heads and batch): one op for every head
        n_heads = current_q_values.shape[0]
        return 0.5 * n_heads * F.mse_loss(current_q_values, target.expand_as(current_q_values))
    loss = 0.5 * sum(F.mse_loss(current_q, target) for current_q in current_q_values)
    assert isinstance(loss, th.Tensor)
    return loss


def min_over_heads(q_values: QValues) -> th.Tensor:
    """``min_i Q_i``, shape ``(batch, 1)`` (SAC's clipped double Q)."""
    if isinstance(q_values, th.Tensor):
        return q_values.amin(dim=0)
    return th.min(th.cat(q_values, dim=1), dim=1, keepdim=True)[0]


def twin_critic_loss(
    critic: th.nn.Module, observations: th.Tensor, actions: th.Tensor, target: th.Tensor
) -> th.Tensor:
    """:func:`twin_td_loss` of ``critic``'s heads at ``(observations, actions)``.

    Args:
        critic: The (reward, cost or other) critic.
        observations: Observations ``s``, shape ``(batch, *obs_shape)``.
        actions: Actions ``a`` (scaled to [-1, 1]), shape ``(batch, action_dim)``.
        target: The Bellman target, shape ``(batch, 1)``, without gradient.

    Returns:
        The scalar loss.
    """
    return twin_td_loss(stacked_q_values(critic, observations, actions), target)


CriticPair = tuple[EnsembleCritic, EnsembleCritic]
"""A critic and its target copy."""


def _ensemble_forward(
    x: th.Tensor, layers: Sequence[tuple[th.Tensor, th.Tensor]], activation: nn.Module
) -> th.Tensor:
    """The heads' MLP on ``x``.

    A hidden layer is one ``baddbmm`` for all heads; a ReLU runs in place on its fresh output
    (one tensor fewer per layer). A last layer of width 1 (a Q-value) is an element-wise
    product and a sum over its inputs: the same function as its ``(batch, in) x (in, 1)``
    product, whose backward would otherwise be an outer product through ``bmm``.

    Args:
        x: Inputs, ``(n_heads, batch, in)``.
        layers: Each layer's ``(weight, bias)``, ``(n_heads, in, out)`` and
            ``(n_heads, 1, out)``.
        activation: The activation between layers.

    Returns:
        ``(n_heads, batch, out)``.
    """
    in_place_relu = type(activation) is nn.ReLU
    last = len(layers) - 1
    for layer, (weight, bias) in enumerate(layers):
        if layer == last and weight.shape[2] == 1:
            return (x * weight.transpose(1, 2)).sum(dim=2, keepdim=True) + bias
        x = th.baddbmm(bias, x, weight)
        if layer < last:
            x = x.relu_() if in_place_relu else activation(x)
    return x


def can_fuse(critics: Sequence[nn.Module]) -> bool:
    """Whether :func:`fused_q_values` can evaluate ``critics`` as one ensemble.

    True for :class:`EnsembleCritic` instances with the same layer sizes, dtype and device
    (their head counts may differ), the same activation and the same features: one shared
    features extractor, or parameter-free flatten extractors of the same observations.

    Args:
        critics: The critics.

    Returns:
        Whether they fuse.
    """
    if not critics or not all(type(critic) is EnsembleCritic for critic in critics):
        return False
    first = critics[0]
    assert isinstance(first, EnsembleCritic)
    layout = [(param.shape[1:], param.dtype, param.device) for param, _ in first.layers()]
    for critic in critics[1:]:
        assert isinstance(critic, EnsembleCritic)
        same_features = critic.features_extractor is first.features_extractor or (
            type(critic.features_extractor) is FlattenExtractor
            and type(first.features_extractor) is FlattenExtractor
            and critic.observation_space == first.observation_space
        )
        if not (
            same_features
            and critic.share_features_extractor == first.share_features_extractor
            and critic.normalize_images == first.normalize_images
            and type(critic.activation) is type(first.activation)
            and [(param.shape[1:], param.dtype, param.device) for param, _ in critic.layers()]
            == layout
        ):
            return False
    return True


def fused_q_values(
    critics: Sequence[EnsembleCritic], obs: th.Tensor, actions: th.Tensor
) -> list[th.Tensor]:
    """Every head of each critic, all of them in one batched forward.

    The critics' layers are concatenated along the head axis (a copy of the weights, small
    next to the activations), so the forward and backward passes run one product per layer
    instead of one per critic and layer. Each critic's result is what its
    :meth:`EnsembleCritic.q_values` returns, and gradients reach each critic's own
    parameters.

    Args:
        critics: Critics for which :func:`can_fuse` holds.
        obs: Observations, ``(batch, *obs_shape)``.
        actions: Actions scaled to ``[-1, 1]``, ``(batch, action_dim)``.

    Returns:
        One ``(n_critics, batch, 1)`` tensor per critic, in order.
    """
    first = critics[0]
    head_counts = [critic.n_critics for critic in critics]
    layers = [
        (th.cat([w for w, _ in heads]), th.cat([b for _, b in heads]))
        for heads in zip(*(critic.layers() for critic in critics), strict=True)
    ]
    x = first._inputs(obs, actions, sum(head_counts))
    return list(_ensemble_forward(x, layers, first.activation).split(head_counts))


def stacked_q_values(critic: nn.Module, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
    """Every head of a critic as one ``(n_critics, batch, 1)`` tensor.

    Reads :meth:`EnsembleCritic.q_values` (one batched forward) where the critic has it,
    and stacks the heads of any other critic (e.g. SB3's ``ContinuousCritic``).

    Args:
        critic: A critic with ``forward(obs, actions)`` -> one ``(batch, 1)`` per head.
        obs: Observations.
        actions: Actions scaled to ``[-1, 1]``.

    Returns:
        ``(n_critics, batch, 1)``.
    """
    if isinstance(critic, EnsembleCritic):
        return critic.q_values(obs, actions)
    return th.stack(tuple(critic(obs, actions)))


ParameterPairs = tuple[list[th.Tensor], list[th.Tensor]]


def parameter_pairs(source: th.nn.Module, target: th.nn.Module) -> ParameterPairs:
    """The parameters of a network and of its target copy, in matching order."""
    sources: list[th.Tensor] = list(source.parameters())
    targets: list[th.Tensor] = list(target.parameters())
    assert len(sources) == len(targets), "a network and its target do not match"
    return sources, targets


def polyak_update_pairs(pairs: ParameterPairs, tau: float) -> None:
    """SB3's ``polyak_update`` (same arithmetic) as two multi-tensor ops.

    Args:
        pairs: Source and target parameters, in matching order.
        tau: The soft update coefficient: ``target <- (1 - tau) target + tau source``.
    """
    sources, targets = pairs
    if not targets:
        return
    with th.no_grad():
        # float32/float64 on the CPU: a 0-dim factor of that dtype is the same product as
        # the Python scalar, without one scalar conversion per tensor
        first = targets[0]
        plain = first.device.type == "cpu" and first.dtype in (th.float32, th.float64)
        factor = th.tensor(1.0 - tau, dtype=first.dtype) if plain else 1.0 - tau
        th._foreach_mul_(targets, factor)
        th._foreach_add_(targets, sources, alpha=tau)


__all__ = [
    "CriticPair",
    "EnsembleCritic",
    "ParameterPairs",
    "QValues",
    "can_fuse",
    "fused_q_values",
    "min_over_heads",
    "parameter_pairs",
    "polyak_update_pairs",
    "stacked_q_values",
    "twin_critic_loss",
    "twin_td_loss",
]
