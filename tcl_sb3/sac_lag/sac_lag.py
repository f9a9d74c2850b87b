"""SACLag: Lagrangian soft actor-critic, the constrained RL (CRL) step of the TCL paper.

The paper (Preliminaries, Eq. crl; Sec. "Generalization of Learned Constraints") solves a
constrained MDP through its Lagrangian dual

    min_{lambda >= 0} max_pi  E_pi[ r(s, a) - lambda * (c(s, a) - xi) ]          (Eq. crl)

with the per-step constraint ``E_pi[c(s, a)] <= xi`` used for transfer (the per-episode
form ``E_pi[C(tau)] <= xi_tau`` is the safe-RL convention; both are supported). The inner
``max`` is SAC on the Lagrangian reward ``r - lambda * c``, written with separate reward
and cost critics; the outer ``min`` is a projected (or PID) step on ``lambda`` from the
measured constraint value (:mod:`tcl_sb3.common.lagrange`).

:class:`SACLag` is the Lagrangian layer (:class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`)
over SAC's pieces (:class:`~tcl_sb3.sac_lag.base.SACBase`); this module holds its
constructor and documentation.
"""

from __future__ import annotations

from typing import ClassVar

from stable_baselines3.common.type_aliases import GymEnv
from typing_extensions import Unpack

from tcl_sb3.sac_lag.arguments import SACKwargs
from tcl_sb3.sac_lag.base import SACBase, twin_critic_loss
from tcl_sb3.sac_lag.lagrangian import LagrangianKwargs, LagrangianMixin
from tcl_sb3.sac_lag.policies import SACLagPolicy


class SACLagKwargs(LagrangianKwargs, SACKwargs, total=False):
    """The keyword arguments of :class:`SACLag`: the constraint's and SAC's."""


class SACLag(LagrangianMixin, SACBase):
    """Lagrangian Soft Actor-Critic: SAC with a constraint ``J_c <= cost_limit``.

    Reads the per-step cost ``c(s, a)`` from ``info["cost"]`` (a
    :class:`~tcl_sb3.sac_lag.buffers.CostReplayBuffer` stores it beside the reward), learns
    twin cost critics ``Q_c`` with targets beside SAC's reward critics, and optimises the
    actor on the Lagrangian of Eq. (crl) with a multiplier ``lambda >= 0`` updated from the
    measured constraint value. ``cost_limit=None`` disables the cost part: the same code
    path is then SB3's SAC (bit for bit under the same seed with SB3's own modules:
    ``policy_kwargs=dict(actor_class=Actor, critic_class=ContinuousCritic,
    optimizer_class=torch.optim.Adam)``), for subclasses and baselines.

    Subclasses reuse the loss pieces rather than ``train()``: override
    :meth:`_rewards` / :meth:`_costs` to train on a learned reward or cost, and
    :meth:`critic_loss`, :meth:`cost_critic_loss`, :meth:`actor_q_value`,
    :meth:`actor_loss`, :meth:`entropy_coef_loss`, :meth:`measured_cost` or
    :meth:`update_lagrange_multiplier` to change one piece.

    The arguments are the constraint's, documented (with their defaults) on
    :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`, and SAC's, documented on
    :class:`~tcl_sb3.sac_lag.base.SACBase`.

    Args:
        policy: The policy model: ``"MlpPolicy"``, ``"CnnPolicy"`` (image observations) or a
            :class:`SACLagPolicy` subclass.
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``). Its ``step`` must put
            the per-step cost in ``info["cost"]`` (not needed with ``cost_limit=None``).
        kwargs: The constraint's arguments (``cost_limit``, ``cost_limit_type``,
            ``lagrange_update``, ``lagrange_lr``, ...; see
            :class:`~tcl_sb3.sac_lag.lagrangian.LagrangianMixin`) and SAC's
            (``demonstrations``, ``learning_rate``, ``buffer_size``, ...; see
            :class:`~tcl_sb3.sac_lag.base.SACBase`).

    Raises:
        ValueError: On an invalid hyperparameter (a negative or NaN ``cost_limit``, an
            unknown mode, ...), a Dict observation space, or a replay buffer class that
            does not store costs.
    """

    default_tb_log_name: ClassVar[str] = "SACLag"

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        **kwargs: Unpack[SACLagKwargs],
    ) -> None:
        super().__init__(policy, env, **kwargs)


__all__ = ["SACLag", "SACLagPolicy", "twin_critic_loss"]
