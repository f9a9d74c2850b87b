"""The Lagrangian layer: what makes a :class:`~tcl_sb3.sac_lag.base.SACBase` learner constrained.

The paper's constrained RL step (Preliminaries, Eq. crl; Sec. "Generalization of Learned
Constraints") is the Lagrangian dual

    min_{lambda >= 0} max_pi  E_pi[ r(s, a) - lambda * (c(s, a) - xi) ].          (Eq. crl)

:class:`LagrangianMixin` adds to the learner it is mixed into (placed before it in the
bases, ``class SACLag(LagrangianMixin, SACBase)``) exactly the constrained parts, each as
a piece of the base's update loop rather than a copy of it:

* twin cost critics ``Q_c`` (the policy's, ``n_cost_critics``) trained on the cost by
  :meth:`LagrangianMixin.cost_critic_loss` (through the base's auxiliary-critic hook);
* the actor's Lagrangian objective, :meth:`LagrangianMixin.actor_loss`, built on the base's
  :meth:`~tcl_sb3.sac_lag.base.SACBase.actor_q_value`;
* the multiplier ``lambda`` (gradient or PID rule, :mod:`tcl_sb3.common.lagrange`) stepped
  once per ``train`` call from the measured constraint value
  (:meth:`LagrangianMixin.measured_cost`, :meth:`LagrangianMixin.update_lagrange_multiplier`),
  against a per-step or per-episode ``cost_limit``;
* the logs ``train/lagrange_multiplier``, ``train/cost_value`` and
  ``train/cost_critic_loss``, and the cost critics' optimiser in the saved model.

Where the reward and cost critics are compatible ensembles (SACLag's, see
:func:`~tcl_sb3.sac_lag.critics.can_fuse`), each pair of their evaluations on the same
inputs (at ``(s, a)``, their targets at ``(s', a')``, at ``(s, pi(s))`` in the actor loss)
runs as one batched forward (:func:`~tcl_sb3.sac_lag.critics.fused_q_values`): the same
values, fewer ops per gradient step.

A learner whose update keeps the base's pieces (``critic_loss``, ``actor_q_value``) gets
the same layer by the same mixing.
"""

from __future__ import annotations

from collections import deque
from typing import Any, ClassVar, Literal, TypedDict, TypeVar

import torch as th
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.type_aliases import GymEnv, MaybeCallback

from tcl_sb3.common.checks import (
    check_choice,
    check_fraction,
    check_positive_ints,
    is_finite_number,
)
from tcl_sb3.common.lagrange import LagrangeMultiplier, LagrangeUpdate
from tcl_sb3.sac_lag.base import QValues, SACBase, min_over_heads, twin_td_loss
from tcl_sb3.sac_lag.buffers import CostReplayBufferSamples
from tcl_sb3.sac_lag.critics import (
    CriticPair,
    EnsembleCritic,
    ParameterPairs,
    can_fuse,
    fused_q_values,
    parameter_pairs,
    polyak_update_pairs,
    stacked_q_values,
)

CostLimitType = Literal["per_step", "per_episode"]
COST_LIMIT_TYPES: tuple[CostLimitType, ...] = ("per_step", "per_episode")
CostCriticReduction = Literal["max", "mean"]
COST_CRITIC_REDUCTIONS: tuple[CostCriticReduction, ...] = ("max", "mean")
SelfLagrangianMixin = TypeVar("SelfLagrangianMixin", bound="LagrangianMixin")


def check_cost_limit(cost_limit: float | None) -> float | None:
    """``cost_limit`` as a float (``None`` kept: unconstrained), or a ``ValueError``.

    Args:
        cost_limit: The threshold ``xi``, a finite number >= 0, or ``None``.

    Returns:
        ``float(cost_limit)`` or ``None``.
    """
    if cost_limit is None:
        return None
    if not (is_finite_number(cost_limit) and cost_limit >= 0.0):
        raise ValueError(
            f"`cost_limit` must be a finite number >= 0, got {cost_limit}; "
            "pass `cost_limit=None` to train without a constraint."
        )
    return float(cost_limit)


class ConstraintSettingsKwargs(TypedDict, total=False):
    """:class:`LagrangianKwargs` but ``cost_limit``, for a learner with a limit of its own."""

    cost_limit_type: CostLimitType
    lagrange_update: LagrangeUpdate
    lagrange_lr: float
    initial_lagrange_multiplier: float
    lambda_max: float | None
    pid_kp: float
    pid_ki: float
    pid_kd: float
    cost_gamma: float | None
    cost_critic_reduction: CostCriticReduction
    cost_window_steps: int
    cost_window_episodes: int


class LagrangianKwargs(ConstraintSettingsKwargs, total=False):
    """The constraint's arguments of a Lagrangian learner (documented on LagrangianMixin)."""

    cost_limit: float | None


class LagrangianMixin(SACBase):
    """The constrained parts of a :class:`~tcl_sb3.sac_lag.base.SACBase` learner.

    Mixed in before the learner's class; its constructor takes the constraint's arguments
    (below), passes the others to the learner's constructor, then sets the constraint's
    attributes and builds the networks. The policy must have
    cost critics (``n_cost_critics >= 1``). ``cost_limit=None`` switches every piece off:
    the learner is then the one it is mixed into, bit for bit under the same seed.

    Args:
        policy: The policy model (see the learner's).
        env: The environment (a Gymnasium env, its id, or a ``VecEnv``). Its ``step`` must put
            the per-step cost in ``info["cost"]`` (not needed with ``cost_limit=None``).
        cost_limit: The threshold ``xi`` of the constraint, >= 0. Its unit follows
            ``cost_limit_type``. The default 0.0 tolerates no cost at all (the paper's
            "always in a valid state" for 0/1 costs). ``None``: unconstrained (plain SAC).
        cost_limit_type: ``"per_step"``: ``E_pi[c(s, a)] <= cost_limit``, the paper's
            per-step constraint used for transfer, measured as the mean cost of the last
            ``cost_window_steps`` transitions. ``"per_episode"``: ``E_pi[C(tau)] <=
            cost_limit`` with ``C`` the undiscounted episode cost (the safe-RL
            convention), measured as the mean cost of the last ``cost_window_episodes``
            finished episodes.
        lagrange_update: ``"gradient"`` (projected gradient step with ``lagrange_lr``) or
            ``"pid"`` (PID Lagrangian of Stooke et al. 2020 with ``pid_kp/ki/kd``).
        lagrange_lr: Step size of the ``"gradient"`` multiplier update, independent of the
            networks' ``learning_rate``. One step is made per :meth:`train` call that has
            new measurements (every call for ``"per_step"``; after each finished episode
            for ``"per_episode"``); the error ``J_c - cost_limit`` it multiplies is in the
            constraint's unit, so scale it with the limit.
        initial_lagrange_multiplier: ``lambda`` before the first update, >= 0.
        lambda_max: Optional cap on ``lambda`` (``None``: no cap).
        pid_kp: Proportional gain of the ``"pid"`` update.
        pid_ki: Integral gain of the ``"pid"`` update (the ``lagrange_lr`` of its integral).
        pid_kd: Derivative gain of the ``"pid"`` update (on increases of the measured cost).
        cost_gamma: Discount of the cost critics; ``None`` uses ``gamma``, so that the actor
            maximises the discounted Lagrangian ``r - lambda * c`` of one discount.
        cost_critic_reduction: How the twin cost critics are combined, in their Bellman
            target and in the actor loss: ``"max"`` (pessimistic for a cost, the mirror of
            SAC's min over reward critics) or ``"mean"``.
        cost_window_steps: Transitions (over all envs) averaged by the ``"per_step"``
            measured cost.
        cost_window_episodes: Finished episodes averaged by the ``"per_episode"`` measured
            cost.
        _init_setup_model: Whether to build the networks at construction.
        kwargs: The learner's arguments (SAC's: see
            :class:`~tcl_sb3.sac_lag.base.SACBase`). Unconstrained runs accept envs
            without ``info["cost"]`` (``require_cost`` of the replay buffer defaults to
            ``cost_limit is not None``).

    Raises:
        ValueError: On an invalid constraint argument (a negative or NaN ``cost_limit``,
            an unknown mode, ...), or a policy without cost critics.
    """

    #: The tensorboard run of :meth:`learn` without a ``tb_log_name`` (the learner's name).
    default_tb_log_name: ClassVar[str] = "run"
    cost_critic: EnsembleCritic | ContinuousCritic
    cost_critic_target: EnsembleCritic | ContinuousCritic | None

    def __init__(
        self,
        policy: Any,
        env: GymEnv | str,
        *,
        cost_limit: float | None = 0.0,
        cost_limit_type: CostLimitType = "per_step",
        lagrange_update: LagrangeUpdate = "gradient",
        lagrange_lr: float = 0.01,
        initial_lagrange_multiplier: float = 0.0,
        lambda_max: float | None = None,
        pid_kp: float = 1.0,
        pid_ki: float = 0.01,
        pid_kd: float = 0.0,
        cost_gamma: float | None = None,
        cost_critic_reduction: CostCriticReduction = "max",
        cost_window_steps: int = 1000,
        cost_window_episodes: int = 10,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        # Unconstrained runs accept envs without info["cost"] (their costs are NaN)
        replay_buffer_kwargs = {
            "require_cost": cost_limit is not None,
            **(kwargs.pop("replay_buffer_kwargs", None) or {}),
        }
        super().__init__(
            policy,
            env,
            replay_buffer_kwargs=replay_buffer_kwargs,
            _init_setup_model=False,
            **kwargs,
        )
        # Checked before any network is built; cost_gamma=None is the learner's gamma
        self.cost_limit, self.cost_gamma = check_lagrangian_arguments(
            cost_limit=cost_limit,
            cost_limit_type=cost_limit_type,
            cost_critic_reduction=cost_critic_reduction,
            cost_gamma=cost_gamma,
            gamma=self.gamma,
            cost_window_steps=cost_window_steps,
            cost_window_episodes=cost_window_episodes,
        )
        # The multiplier checks its own arguments, and holds its hyperparameters and state
        # (saved with the model)
        self.lagrange = LagrangeMultiplier(
            initial_value=initial_lagrange_multiplier,
            update=lagrange_update,
            lr=lagrange_lr,
            kp=pid_kp,
            ki=pid_ki,
            kd=pid_kd,
            max_value=lambda_max,
        )
        self.cost_limit_type: CostLimitType = cost_limit_type
        self.cost_critic_reduction: CostCriticReduction = cost_critic_reduction
        self.cost_window_steps = cost_window_steps
        self.cost_window_episodes = cost_window_episodes
        # The measured constraint value's samples (filled by _record_costs)
        self._step_cost_window: deque[float] = deque(maxlen=cost_window_steps)
        self._episode_cost_window: deque[float] = deque(maxlen=cost_window_episodes)
        # Measurements (transitions or episodes) not yet used by a multiplier update
        self._new_cost_measurements = 0
        if _init_setup_model:
            self._setup_model()

    def learn(
        self: SelfLagrangianMixin,
        total_timesteps: int,
        callback: MaybeCallback = None,
        log_interval: int = 4,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfLagrangianMixin:
        """Train for ``total_timesteps`` env steps (SB3's ``learn``).

        Args:
            total_timesteps: Number of env steps (over all envs).
            callback: Callback(s) called at every step.
            log_interval: Episodes between two log dumps.
            tb_log_name: Name of the tensorboard run (``None``:
                :attr:`default_tb_log_name`, e.g. ``"SACLag"``).
            reset_num_timesteps: Whether to reset the timestep counter (and the rollout
                statistics).
            progress_bar: Display a progress bar (tqdm and rich).

        Returns:
            The trained model.
        """
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=self.default_tb_log_name if tb_log_name is None else tb_log_name,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    @property
    def constrained(self) -> bool:
        """Whether the cost part is on (``cost_limit`` is not ``None``)."""
        return self.cost_limit is not None

    @property
    def lagrange_multiplier(self) -> float:
        """The current multiplier ``lambda`` (0.0 when unconstrained)."""
        return self.lagrange.value if self.constrained else 0.0

    def _create_aliases(self) -> None:
        super()._create_aliases()
        cost_critic, cost_critic_target = self.policy.cost_critic, self.policy.cost_critic_target
        if cost_critic is None:
            raise ValueError(
                f"{type(self).__name__} learns cost critics: `n_cost_critics` in "
                "`policy_kwargs` must be >= 1."
            )
        self.cost_critic, self.cost_critic_target = cost_critic, cost_critic_target
        # Cost critics without a target (CrossQ's) have nothing to average
        self._cost_critic_target_pairs: ParameterPairs | None = (
            None if cost_critic_target is None else parameter_pairs(cost_critic, cost_critic_target)
        )

    # ------------------------------------------------------------------ measurements
    def _reset_cost_measurements(self) -> None:
        super()._reset_cost_measurements()
        self._step_cost_window = deque(maxlen=self.cost_window_steps)
        self._episode_cost_window = deque(maxlen=self.cost_window_episodes)
        self._new_cost_measurements = 0

    def _record_costs(self, step_costs: list[float], episode_costs: list[float]) -> None:
        super()._record_costs(step_costs, episode_costs)
        # The samples of E_pi[c(s, a)] (per-step form) and E_pi[C(tau)] of Eq. (crl)
        self._step_cost_window.extend(step_costs)
        self._episode_cost_window.extend(episode_costs)
        new = step_costs if self.cost_limit_type == "per_step" else episode_costs
        self._new_cost_measurements += len(new)

    def measured_cost(self) -> float | None:
        """The measured constraint value ``J_c`` the multiplier is updated from.

        The observed cost of the agent's own recent rollouts: the mean per-step cost of
        the last ``cost_window_steps`` transitions (``"per_step"``, a sample mean of
        ``E_pi[c(s, a)]``, the left-hand side of the paper's per-step constraint), or the
        mean cost of the last ``cost_window_episodes`` finished episodes
        (``"per_episode"``, of ``E_pi[C(tau)]`` in Eq. (crl)). It is preferred to the cost
        critic's estimate because it is unbiased for the policy that collected the data
        (the critic is a bootstrapped, overestimated-by-design discounted sum whose scale
        would have to be converted to the limit's unit) and costs no forward pass.

        Returns:
            ``J_c``, or ``None`` before there is any measurement.
        """
        window = (
            self._step_cost_window
            if self.cost_limit_type == "per_step"
            else self._episode_cost_window
        )
        if not window:
            return None
        return float(sum(window) / len(window))

    def update_lagrange_multiplier(self, measured_cost: float) -> float:
        """One step of the outer ``min_{lambda >= 0}`` of Eq. (crl).

        The gradient of the Lagrangian in ``lambda`` is ``-(J_c - xi)``, so ``lambda`` grows
        while the constraint is violated and shrinks (to exactly 0) while it is slack; see
        :class:`~tcl_sb3.common.lagrange.LagrangeMultiplier` for the two rules.

        Args:
            measured_cost: The measured constraint value ``J_c`` (see :meth:`measured_cost`).

        Returns:
            The updated ``lambda``.
        """
        assert self.cost_limit is not None, "update_lagrange_multiplier() needs a cost_limit"
        return self.lagrange.update(measured_cost - self.cost_limit)

    def dump_logs(self) -> None:
        """Record the multiplier and the measured constraint value, then the base's logs."""
        if self.constrained:
            self.logger.record("train/lagrange_multiplier", self.lagrange.value)
            measured = self.measured_cost()
            if measured is not None:
                self.logger.record("train/cost_value", measured)
        super().dump_logs()

    # ------------------------------------------------------------------ training pieces
    def _before_gradient_steps(self) -> None:
        super()._before_gradient_steps()
        # Outer min over lambda of Eq. (crl): one step per call that has new measurements
        # (every call for "per_step", after each finished episode for "per_episode")
        if self.constrained:
            measured = self.measured_cost()
            if measured is not None and self._new_cost_measurements > 0:
                self.update_lagrange_multiplier(measured)
                self._new_cost_measurements = 0

    def _critic_optimizers(self) -> list[th.optim.Optimizer]:
        optimizers = super()._critic_optimizers()
        if self.constrained:
            optimizers.append(self.cost_critic.optimizer)
        return optimizers

    def _auxiliary_critic_losses(
        self, replay_data: CostReplayBufferSamples, next_actions: th.Tensor
    ) -> dict[str, th.Tensor]:
        losses = super()._auxiliary_critic_losses(replay_data, next_actions)
        if self.constrained:
            costs = self._costs(replay_data)
            losses["cost_critic_loss"] = self.cost_critic_loss(replay_data, costs, next_actions)
        return losses

    def _costs(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
        """The cost the cost critics learn (hook): the env's ``info["cost"]`` by default.

        Args:
            replay_data: The minibatch.

        Returns:
            Costs, shape ``(batch, 1)``.
        """
        return replay_data.costs

    def _reduce_cost_q(self, cost_q_values: QValues) -> th.Tensor:
        """Combine the cost critics' heads (``cost_critic_reduction``): max or mean."""
        if isinstance(cost_q_values, th.Tensor):  # (n_heads, batch, 1)
            if self.cost_critic_reduction == "max":
                return cost_q_values.amax(dim=0)
            return cost_q_values.mean(dim=0)
        if self.cost_critic_reduction == "max":
            if len(cost_q_values) == 2:  # the twin case in one op
                return th.maximum(*cost_q_values)
            return th.max(th.cat(cost_q_values, dim=1), dim=1, keepdim=True)[0]
        return th.mean(th.cat(cost_q_values, dim=1), dim=1, keepdim=True)

    def cost_critic_loss(
        self, replay_data: CostReplayBufferSamples, costs: th.Tensor, next_actions: th.Tensor
    ) -> th.Tensor:
        """Bellman loss of the cost critics (no entropy term: the cost is not soft).

        ``Q_c(s, a) <- c + cost_gamma * (1 - d) * reduce_j Q_c,j^target(s', a')`` with the
        same ``a' ~ pi(.|s')`` as the reward target; ``reduce`` is the max over the twin
        targets by default, the pessimistic choice for a cost (it overestimates).

        Args:
            replay_data: The minibatch.
            costs: The costs to learn, shape ``(batch, 1)`` (from :meth:`_costs`).
            next_actions: ``a' ~ pi(.|s')``, without gradient.

        Returns:
            The scalar loss.
        """
        current_cost_q, next_cost_q = self._critic_predictions(
            self.cost_critic, self.cost_critic_target, replay_data, next_actions
        )
        with th.no_grad():
            next_cost = self._reduce_cost_q(next_cost_q)
            target = costs + (1 - replay_data.dones) * self.cost_gamma * next_cost
        return twin_td_loss(current_cost_q, target)

    def _fused_evaluations(self) -> tuple[bool, bool]:
        """Whether the critics' and the actor loss's evaluations run fused (module doc).

        The critics' only where the reward and cost critics and their targets are
        compatible ensembles; the actor loss's only where, besides, nothing overrides SAC's
        :meth:`actor_q_value` or this layer's :meth:`cost_q_value` and
        :meth:`_reduce_cost_q`. Cached for the current networks.

        Returns:
            ``(critics, actor)``.
        """
        # Keyed by the networks themselves (not their ids, which a new module may reuse)
        key = (self.critic, self.cost_critic, self.critic_target, self.cost_critic_target)
        cached = self._fusion.get("evaluations")
        if (
            cached is None
            or cached[1] != self.constrained
            or not all(a is b for a, b in zip(cached[0], key, strict=True))
        ):
            critics = (
                self.constrained
                and can_fuse([self.critic, self.cost_critic])
                and self.critic_target is not None
                and self.cost_critic_target is not None
                and can_fuse([self.critic_target, self.cost_critic_target])
            )
            cls = type(self)
            actor = (
                critics
                and cls.actor_q_value is SACBase.actor_q_value
                and cls.cost_q_value is LagrangianMixin.cost_q_value
                and cls._reduce_cost_q is LagrangianMixin._reduce_cost_q
            )
            cached = self._fusion["evaluations"] = (key, self.constrained, critics, actor)
        return cached[2], cached[3]

    def _fused_partner(self, critic: th.nn.Module, target: th.nn.Module) -> CriticPair | None:
        # The cost critics, with the reward critics where they fuse (module doc)
        if critic is self.critic and target is self.critic_target and self._fused_evaluations()[0]:
            return self.cost_critic, self.cost_critic_target  # type: ignore[return-value]
        return None

    def actor_loss(
        self,
        observations: th.Tensor,
        actions_pi: th.Tensor,
        log_prob: th.Tensor,
        ent_coef: th.Tensor,
        lagrange_multiplier: float | None = None,
    ) -> th.Tensor:
        """The actor loss, the inner ``max_pi`` of Eq. (crl) in SAC's form.

        ``E[alpha log pi(a|s) - (Q_r(s, a) - lambda * Q_c(s, a))] / (1 + lambda)`` with
        ``a ~ pi(.|s)`` and ``Q_r`` the base's :meth:`actor_q_value` (SAC's min over its
        critics): SAC's loss on the Lagrangian reward ``r - lambda * c`` (the constant
        ``lambda * xi`` of Eq. (crl) does not depend on ``pi``). Dividing by ``1 + lambda``
        keeps the gradient's scale bounded as ``lambda`` grows. With ``lambda == 0`` (slack
        constraint or unconstrained) the cost critics are skipped and the loss is the
        base's.

        Args:
            observations: States ``s``.
            actions_pi: ``a ~ pi(.|s)``, differentiable (reparameterised).
            log_prob: ``log pi(a|s)``, shape ``(batch, 1)``.
            ent_coef: The temperature ``alpha``.
            lagrange_multiplier: ``lambda >= 0``; ``None``: :attr:`lagrange_multiplier`.

        Returns:
            The scalar loss.
        """
        lam = self.lagrange_multiplier if lagrange_multiplier is None else lagrange_multiplier
        if lam == 0.0:
            return super().actor_loss(observations, actions_pi, log_prob, ent_coef)
        if self._fused_evaluations()[1]:
            q_values, cost_q_values = fused_q_values(
                [self.critic, self.cost_critic],  # type: ignore[list-item]
                observations,
                actions_pi,
            )
            q_pi, cost_q_pi = min_over_heads(q_values), self._reduce_cost_q(cost_q_values)
        else:
            q_pi = self.actor_q_value(observations, actions_pi)
            cost_q_pi = self.cost_q_value(observations, actions_pi)
        lagrangian = q_pi - lam * cost_q_pi
        return (ent_coef * log_prob - lagrangian).mean() / (1.0 + lam)

    def cost_q_value(self, observations: th.Tensor, actions_pi: th.Tensor) -> th.Tensor:
        """The cost value the actor's Lagrangian penalises: ``reduce_j Q_c,j(s, a)``.

        The counterpart of :meth:`actor_q_value` (same arguments, values of shape
        ``(batch, 1)``) for the cost critics.
        """
        return self._reduce_cost_q(stacked_q_values(self.cost_critic, observations, actions_pi))

    def _update_target_networks(self) -> None:
        super()._update_target_networks()
        if self.constrained and self._cost_critic_target_pairs is not None:
            polyak_update_pairs(self._cost_critic_target_pairs, self.tau)

    # ------------------------------------------------------------------ persistence
    def _excluded_save_params(self) -> list[str]:
        return [
            *super()._excluded_save_params(),
            "cost_critic",
            "cost_critic_target",
            "_cost_critic_target_pairs",
        ]

    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, saved_pytorch_variables = super()._get_torch_save_params()
        return [*state_dicts, "cost_critic.optimizer"], saved_pytorch_variables


def check_lagrangian_arguments(
    *,
    cost_limit: float | None,
    cost_limit_type: str,
    cost_critic_reduction: str,
    cost_gamma: float | None,
    gamma: float,
    cost_window_steps: int,
    cost_window_episodes: int,
) -> tuple[float | None, float]:
    """Check the constraint's arguments of a Lagrangian learner.

    Args:
        cost_limit: ``xi`` (``None``: unconstrained).
        cost_limit_type: ``"per_step"`` or ``"per_episode"``.
        cost_critic_reduction: ``"max"`` or ``"mean"``.
        cost_gamma: The cost critics' discount (``None``: ``gamma``).
        gamma: The reward's discount.
        cost_window_steps: Transitions of the per-step measurement, >= 1.
        cost_window_episodes: Episodes of the per-episode measurement, >= 1.

    Returns:
        ``cost_limit`` and ``cost_gamma`` as floats (``None`` kept for the limit).

    Raises:
        ValueError: Naming the argument that is out of range or unknown.
    """
    cost_limit = check_cost_limit(cost_limit)
    check_choice("cost_limit_type", cost_limit_type, COST_LIMIT_TYPES)
    check_choice("cost_critic_reduction", cost_critic_reduction, COST_CRITIC_REDUCTIONS)
    checked_gamma = check_fraction(
        "cost_gamma", gamma if cost_gamma is None else cost_gamma, include_one=True
    )
    check_positive_ints(
        cost_window_steps=cost_window_steps, cost_window_episodes=cost_window_episodes
    )
    return cost_limit, checked_gamma


__all__ = [
    "COST_CRITIC_REDUCTIONS",
    "COST_LIMIT_TYPES",
    "ConstraintSettingsKwargs",
    "CostCriticReduction",
    "CostLimitType",
    "LagrangeUpdate",
    "LagrangianKwargs",
    "LagrangianMixin",
    "check_lagrangian_arguments",
]
