"""Policy of CrossQLag: sb3-contrib's CrossQ policy (batch-renorm networks) with cost critics."""

from __future__ import annotations

from typing import Any, ClassVar

from sb3_contrib.crossq.policies import CrossQCritic, CrossQPolicy
from stable_baselines3.common.policies import BaseModel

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
        n_cost_critics: Number of cost critics (twin by default; 0: none).
        kwargs: :class:`~sb3_contrib.crossq.policies.CrossQPolicy`'s arguments, with its
            defaults (``net_arch=None`` is CrossQ's ``{"pi": [256, 256], "qf": [1024,
            1024]}``, the cost critics use the critics' architecture and batch-norm
            settings; ``batch_norm_momentum=0.01``, ``renorm_warmup_steps=100_000``, ...),
            but ``optimizer_kwargs=None`` is CrossQ's Adam ``betas=(0.5, 0.999)``, fused
            (``{"fused": True}``) as in :class:`~tcl_sb3.sac_lag.SACLagPolicy`.
    """

    cost_critic_class: ClassVar[type[BaseModel]] = CrossQCritic
    cost_critic_has_target: ClassVar[bool] = False
    default_optimizer_kwargs: ClassVar[dict[str, Any]] = {"betas": (0.5, 0.999)}


MlpPolicy = CrossQLagPolicy
