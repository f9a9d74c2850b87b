"""TQCLag: the Lagrangian layer over TQC (Kuznetsov et al. 2020), from sb3-contrib's networks.

sb3-contrib's :class:`~sb3_contrib.TQC` writes its update as one ``train()`` loop. Its
difference from SAC is two pieces, which :class:`TQCBase` re-expresses through
:class:`~tcl_sb3.sac_lag.base.SACBase`'s overridable update:

* :meth:`TQCBase.critic_loss`: the quantile Huber loss of every critic's quantiles
  against the target quantiles, pooled over the critics, sorted and truncated by
  ``top_quantiles_to_drop_per_net`` per critic (TQC's overestimation control);
* :meth:`TQCBase.actor_q_value`: the mean of all quantiles of all critics.

The policy is sb3-contrib's TQC policy with cost critics
(:class:`~tcl_sb3.tqc_lag.policies.TQCLagPolicy`), and :class:`TQCLag` is
:class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin` over :class:`TQCBase`, the same
layer as :class:`~tcl_sb3.sac_lag.SACLag`'s over SAC.
"""

from __future__ import annotations

from typing import ClassVar

import torch as th
from sb3_contrib.common.utils import quantile_huber_loss
from sb3_contrib.tqc.policies import Actor, Critic
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv
from typing_extensions import Unpack

from tcl_sb3.common.checks import is_integer
from tcl_sb3.sac_lag.arguments import SACKwargs
from tcl_sb3.sac_lag.base import SACBase
from tcl_sb3.sac_lag.buffers import CostReplayBufferSamples
from tcl_sb3.sac_lag.lagrangian import LagrangianKwargs, LagrangianMixin
from tcl_sb3.tqc_lag.policies import MlpPolicy, TQCLagPolicy


class TQCLagKwargs(LagrangianKwargs, SACKwargs, total=False):
    """The keyword arguments of :class:`TQCLag`: TQC's, the constraint's and SAC's."""

    top_quantiles_to_drop_per_net: int


class TQCBase(SACBase):
    """TQC's update as :class:`~tcl_sb3.sac_lag.base.SACBase` pieces (not used on its own).

    The arguments are :class:`~tcl_sb3.sac_lag.base.SACBase`'s plus:

    Args:
        policy: ``"MlpPolicy"`` or a :class:`TQCLagPolicy` subclass.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``).
        top_quantiles_to_drop_per_net: Target quantiles dropped per critic, the largest
            (TQC's 2), an integer in ``[0, n_quantiles)``.
        kwargs: :class:`~tcl_sb3.sac_lag.base.SACBase`'s arguments.

    Raises:
        ValueError: If ``top_quantiles_to_drop_per_net`` is not such an integer.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MlpPolicy}
    policy: TQCLagPolicy  # type: ignore[assignment]
    actor: Actor  # type: ignore[assignment]
    critic: Critic  # type: ignore[assignment]
    critic_target: Critic  # type: ignore[assignment]

    def __init__(
        self,
        policy: str | type[TQCLagPolicy],
        env: GymEnv | str,
        *,
        top_quantiles_to_drop_per_net: int = 2,
        **kwargs: Unpack[SACKwargs],
    ) -> None:
        if not (is_integer(top_quantiles_to_drop_per_net) and top_quantiles_to_drop_per_net >= 0):
            raise ValueError(
                "`top_quantiles_to_drop_per_net` must be an integer >= 0, "
                f"got {top_quantiles_to_drop_per_net!r}."
            )
        # TQC's policy is no SACPolicy: SACBase reads only its actor and critics
        super().__init__(policy, env, **kwargs)  # type: ignore[arg-type]
        self.top_quantiles_to_drop_per_net = int(top_quantiles_to_drop_per_net)

    def _setup_model(self) -> None:
        super()._setup_model()
        n_quantiles = self.critic.n_quantiles
        if self.top_quantiles_to_drop_per_net >= n_quantiles:
            raise ValueError(
                f"`top_quantiles_to_drop_per_net` ({self.top_quantiles_to_drop_per_net}) must "
                f"be smaller than the critics' `n_quantiles` ({n_quantiles})."
            )

    def critic_loss(
        self,
        replay_data: CostReplayBufferSamples,
        rewards: th.Tensor,
        next_actions: th.Tensor,
        next_log_prob: th.Tensor,
        ent_coef: th.Tensor,
    ) -> th.Tensor:
        """TQC's distributional critic loss over truncated target quantiles.

        The target critics' quantiles at ``(s', a')`` are pooled over the critics, sorted,
        and the top ``top_quantiles_to_drop_per_net * n_critics`` dropped; each remaining
        ``z`` gives the target ``r + gamma * (1 - d) * (z - alpha log pi(a'|s'))``, and every
        current quantile regresses on all of them (quantile Huber loss, not summed over
        quantiles, as sb3-contrib).

        Args:
            replay_data: The minibatch.
            rewards: The rewards to learn, shape ``(batch, 1)``.
            next_actions: ``a' ~ pi(.|s')``, without gradient.
            next_log_prob: ``log pi(a'|s')``, shape ``(batch, 1)``.
            ent_coef: The temperature ``alpha``.

        Returns:
            The scalar loss.
        """
        n_critics = self.critic.n_critics
        n_target_quantiles = (
            self.critic.quantiles_total - self.top_quantiles_to_drop_per_net * n_critics
        )
        with th.no_grad():
            # (batch, n_critics, n_quantiles) -> (batch, n_critics * n_quantiles), sorted
            next_quantiles = self.critic_target(replay_data.next_observations, next_actions)
            next_quantiles, _ = th.sort(next_quantiles.reshape(len(next_actions), -1))
            next_quantiles = next_quantiles[:, :n_target_quantiles] - ent_coef * next_log_prob
            target = rewards + (1 - replay_data.dones) * self.gamma * next_quantiles
            # Broadcast over the critics: (batch, 1, n_target_quantiles)
            target = target.unsqueeze(dim=1)
        current_quantiles = self.critic(replay_data.observations, replay_data.actions)
        return quantile_huber_loss(current_quantiles, target, sum_over_quantiles=False)

    def actor_q_value(self, observations: th.Tensor, actions_pi: th.Tensor) -> th.Tensor:
        """TQC's value for the actor: the mean of every critic's quantiles at ``(s, a)``.

        Arguments and shape as :meth:`~tcl_sb3.sac_lag.base.SACBase.actor_q_value`.
        """
        quantiles = self.critic(observations, actions_pi)
        return quantiles.mean(dim=2).mean(dim=1, keepdim=True)


class TQCLag(LagrangianMixin, TQCBase):
    """Lagrangian TQC: TQC's truncated quantile critics with a constraint ``J_c <= cost_limit``.

    :class:`~tcl_sb3.sac_lag.SACLag`'s constrained layer (cost critics, multiplier,
    per-step or per-episode limits, Lagrangian actor loss) over TQC's update: the actor
    minimises ``E[alpha log pi(a|s) - (mean_k Z_k(s, a) - lambda * Q_c(s, a))] / (1 + lambda)``.
    ``cost_limit=None`` trains TQC itself (with a cost replay buffer).

    Args:
        policy: ``"MlpPolicy"`` or a :class:`TQCLagPolicy` subclass.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``), with the per-step
            cost in ``info["cost"]`` (not needed with ``cost_limit=None``).
        kwargs: ``top_quantiles_to_drop_per_net`` (see :class:`TQCBase`), the
            constraint's arguments (see :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`)
            and SAC's (see :class:`~tcl_sb3.sac_lag.base.SACBase`); ``policy_kwargs`` are
            those of :class:`TQCLagPolicy` (``net_arch``, ``n_quantiles``, ``n_critics``,
            ``n_cost_critics``, ...).

    Raises:
        ValueError: On an invalid hyperparameter, a Dict observation space, or a replay
            buffer class that does not store costs.
    """

    default_tb_log_name: ClassVar[str] = "TQCLag"

    def __init__(
        self,
        policy: str | type[TQCLagPolicy],
        env: GymEnv | str,
        **kwargs: Unpack[TQCLagKwargs],
    ) -> None:
        super().__init__(policy, env, **kwargs)


__all__ = ["TQCBase", "TQCLag", "TQCLagPolicy"]
