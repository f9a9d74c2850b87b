"""Policy of CrossQLag: sb3-contrib's CrossQ policy (batch-renorm networks) with cost critics."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
from gymnasium import spaces
from sb3_contrib.crossq.policies import CrossQCritic, CrossQPolicy
from stable_baselines3.common.policies import BaseModel
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from stable_baselines3.common.type_aliases import Schedule
from torch import nn

from tcl_sb3.sac_lag.policies import CostCriticsMixin


class CrossQLagPolicy(CostCriticsMixin, CrossQPolicy):
    """sb3-contrib's :class:`~sb3_contrib.crossq.policies.CrossQPolicy` with twin cost critics.

    The actor and critics are CrossQ's (Batch Renormalization layers, no target networks);
    the cost critics are :class:`~sb3_contrib.crossq.policies.CrossQCritic` networks too,
    with the critics' architecture and batch-norm settings, an optimiser of their own and
    no target (:class:`~tcl_sb3.sac_lag.policies.CostCriticsMixin`): CrossQLag bootstraps
    them, like the reward critics, from one joint forward pass of ``(s, a)`` and
    ``(s', a')``.

    Args:
        observation_space: Observation space.
        action_space: Action space.
        lr_schedule: Learning-rate schedule of the networks.
        net_arch: Architecture of the actor and critics; ``None`` is CrossQ's
            ``{"pi": [256, 256], "qf": [1024, 1024]}``.
        activation_fn: Activation function.
        batch_norm: Whether to use Batch Renorm layers.
        batch_norm_momentum: Rate of convergence of the batch renorm statistics.
        batch_norm_eps: Added to the variance in the batch renorm layers.
        renorm_warmup_steps: Steps before the running statistics normalise.
        use_sde: Whether to use generalised State-Dependent Exploration.
        log_std_init: Initial log standard deviation (gSDE).
        use_expln: Use ``expln`` instead of ``exp`` for the gSDE std.
        clip_mean: Clip of the mean output with gSDE.
        features_extractor_class: Features extractor class.
        features_extractor_kwargs: Keyword arguments of the features extractor.
        normalize_images: Whether to divide image observations by 255.
        optimizer_class: Optimiser class of every network.
        optimizer_kwargs: Optimiser keyword arguments, excluding the learning rate; ``None``
            is CrossQ's Adam ``betas=(0.5, 0.999)``, fused (``{"fused": True}``) as in
            :class:`~tcl_sb3.sac_lag.SACLagPolicy`.
        n_critics: Number of reward critics.
        share_features_extractor: Whether the critics use the actor's features extractor.
        n_cost_critics: Number of cost critics (twin by default; 0: none).
    """

    cost_critic_class: ClassVar[type[BaseModel]] = CrossQCritic
    cost_critic_has_target: ClassVar[bool] = False

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        batch_norm: bool = True,
        batch_norm_momentum: float = 0.01,
        batch_norm_eps: float = 0.001,
        renorm_warmup_steps: int = 100_000,
        use_sde: bool = False,
        log_std_init: float = -3,
        use_expln: bool = False,
        clip_mean: float = 2.0,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        n_cost_critics: int = 2,
    ) -> None:
        if optimizer_kwargs is None and optimizer_class in (th.optim.Adam, th.optim.AdamW):
            optimizer_kwargs = {"betas": (0.5, 0.999), "fused": True}
        self._set_n_cost_critics(n_cost_critics)  # read by _build
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            batch_norm=batch_norm,
            batch_norm_momentum=batch_norm_momentum,
            batch_norm_eps=batch_norm_eps,
            renorm_warmup_steps=renorm_warmup_steps,
            use_sde=use_sde,
            log_std_init=log_std_init,
            use_expln=use_expln,
            clip_mean=clip_mean,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            n_critics=n_critics,
            share_features_extractor=share_features_extractor,
        )


MlpPolicy = CrossQLagPolicy
