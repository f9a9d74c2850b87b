"""Policy of TQCLag: sb3-contrib's TQC policy (actor, quantile critics) with cost critics."""

from __future__ import annotations

from typing import ClassVar

from sb3_contrib.tqc.policies import TQCPolicy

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
        n_cost_critics: Number of cost critics (twin by default; 0: none).
        kwargs: :class:`~sb3_contrib.tqc.policies.TQCPolicy`'s arguments, with its defaults
            (``net_arch=None`` is TQC's ``[256, 256]``, the cost critics use the critics'
            architecture; ``n_quantiles=25``, ``n_critics=2``, ...), but
            ``optimizer_kwargs=None`` is ``{"fused": True}`` for Adam and AdamW, as in
            :class:`~tcl_sb3.sac_lag.SACLagPolicy`.
    """

    cost_critic_ignored_kwargs: ClassVar[tuple[str, ...]] = ("n_quantiles",)


MlpPolicy = TQCLagPolicy
