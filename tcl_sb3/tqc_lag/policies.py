"""Policy of TQCLag: sb3-contrib's TQC policy (actor, quantile critics) with cost critics."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
from gymnasium import spaces
from sb3_contrib.tqc.policies import TQCPolicy
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from tcl_sb3.sac_lag.policies import CostCriticsMixin


class TQCLagPolicy(CostCriticsMixin, TQCPolicy):
    """sb3-contrib's :class:`~sb3_contrib.tqc.policies.TQCPolicy` with twin cost critics.

    The actor and the truncated quantile critics are TQC's; the cost critics ``Q_c`` are
    SB3 ``ContinuousCritic`` networks (scalar heads: a cost is learned in expectation) with
    the critics' architecture, a target copy and an optimiser of their own
    (:class:`~tcl_sb3.sac_lag.policies.CostCriticsMixin`).

    Args:
        observation_space: Observation space.
        action_space: Action space.
        lr_schedule: Learning-rate schedule of the networks.
        net_arch: Architecture of the actor and critics (the cost critics use the critics'
            one); ``None`` is TQC's ``[256, 256]``.
        activation_fn: Activation function.
        use_sde: Whether to use generalised State-Dependent Exploration.
        log_std_init: Initial log standard deviation (gSDE).
        use_expln: Use ``expln`` instead of ``exp`` for the gSDE std.
        clip_mean: Clip of the mean output with gSDE.
        features_extractor_class: Features extractor class.
        features_extractor_kwargs: Keyword arguments of the features extractor.
        normalize_images: Whether to divide image observations by 255.
        optimizer_class: Optimiser class of every network.
        optimizer_kwargs: Optimiser keyword arguments, excluding the learning rate; ``None``
            is ``{"fused": True}`` for Adam and AdamW, as in
            :class:`~tcl_sb3.sac_lag.SACLagPolicy`.
        n_quantiles: Quantiles per reward critic (TQC's 25).
        n_critics: Number of reward critics (TQC's 2).
        share_features_extractor: Whether the critics use the actor's features extractor.
        n_cost_critics: Number of cost critics (twin by default; 0: none).
    """

    cost_critic_ignored_kwargs: ClassVar[tuple[str, ...]] = ("n_quantiles",)

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        use_sde: bool = False,
        log_std_init: float = -3,
        use_expln: bool = False,
        clip_mean: float = 2.0,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_quantiles: int = 25,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        n_cost_critics: int = 2,
    ) -> None:
        if optimizer_kwargs is None and optimizer_class in (th.optim.Adam, th.optim.AdamW):
            optimizer_kwargs = {"fused": True}
        self._set_n_cost_critics(n_cost_critics)  # read by _build
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            use_sde=use_sde,
            log_std_init=log_std_init,
            use_expln=use_expln,
            clip_mean=clip_mean,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            n_quantiles=n_quantiles,
            n_critics=n_critics,
            share_features_extractor=share_features_extractor,
        )


MlpPolicy = TQCLagPolicy
