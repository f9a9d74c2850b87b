"""ICL-Soft: soft constraints from constrained demonstrations (Gaurav et al. 2023).

Gaurav, A., Rezaee, K., Liu, G. and Poupart, P. "Learning Soft Constraints From
Constrained Expert Demonstrations", ICLR 2023 (the TCL paper calls it ICL-Soft). With the
reward ``r`` known and the expert optimal under an unknown *soft* constraint
``J_c(pi) = E_pi[sum_t gamma^t c(s_t, a_t)] <= beta``, ICL alternates, as IRL alternates
policy optimisation and reward adjustment,

    policy optimisation:   pi_i = argmax_pi J_r(pi)  s.t.  J_c(pi) <= beta       (constrained RL)
    constraint adjustment: c_{i+1} = argmax_c J_c(pi_mix)  s.t.  J_c(pi_E) <= beta

with ``pi_mix`` a mixture of the past policies ``pi_1..pi_i``: the cost is raised where
the agent goes while the expert keeps within the budget. The adjustment is solved with a
penalty, ``min_c -J_c(pi_mix) + alpha ReLU(J_c(pi_E) - beta)``.

The off-policy reading implemented here, with the per-step constraint of the project's
transfer step: costs ``c_theta(s', a) = sigmoid(.) in (0, 1)``; ``J_c`` is the mean
per-step cost, so ``beta`` is a per-step budget (a cumulative budget over a fixed horizon
``T`` divided by ``T``); the policy optimisation is SACLag on the env's reward (the
ground-truth task reward, which ICL-Soft is given) under ``E_pi[c_theta] <= beta``
(:class:`~tcl_sb3.baselines.common.learned_cost.LearnedCostSACLag`), interleaved with the
adjustment instead of run to convergence; ``pi_mix`` is the uniform mixture of every
policy so far, i.e. the whole replay buffer (``constraint_agent_window`` narrows it). The
expert term uses the expectation, as the paper's constraint ``J_c(pi_E) <= beta`` is
written. The learned constraint is ``c_theta`` with the paper's transfer threshold
``xi = max_{D_E} c``.
"""

from __future__ import annotations

from typing import ClassVar

import torch as th
from stable_baselines3.common.type_aliases import GymEnv
from torch.nn import functional as F
from typing_extensions import Unpack

from tcl_sb3.baselines.common.learned_cost import LearnedCostKwargs, LearnedCostSACLag
from tcl_sb3.common.checks import check_positive, is_finite_number
from tcl_sb3.common.reward_nets import MlpRewardNet, RewardNet, TransformedRewardNet
from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag import SACLagPolicy


class ICLSoft(LearnedCostSACLag):
    """ICL-Soft (Gaurav et al. 2023): alternate constrained RL and constraint adjustment.

    The constraint net outputs the logit of the cost ``c_theta(s', a) in (0, 1)``. See the
    module docstring for the objective and ``docs/algorithms/baselines.md`` for usage.

    Args:
        policy: The policy model (``"MlpPolicy"`` or a :class:`SACLagPolicy` subclass).
        env: The env (a Gymnasium env, its id, or a ``VecEnv``); its reward is the task
            reward ICL-Soft is given.
        demonstrations: ``D_E`` (``None``: the ones shipped for the env's id).
        cost_limit: ``beta``, the budget of both steps: the policy's ``E_pi[c] <= beta``
            and the expert's ``E_{D_E}[c] <= beta``, per step (the only
            ``cost_limit_type`` allowed is ``"per_step"``).
        penalty_coef: ``alpha`` of the adjustment's penalty ``alpha ReLU(J_c(pi_E) - beta)``.
        constraint_agent_window: ``pi_mix``'s samples come from the last this many steps
            of the replay buffer; ``None`` (default): all of it, every past policy.
        kwargs: The arguments of the cost's net and adjustments, documented with their
            defaults on :class:`~tcl_sb3.baselines.common.learned_cost.LearnedCostSACLag`
            (``constraint_inputs``: ``"state_action"`` for ``c(s', a)``, ``"state"`` for
            ``c(s')``; ``constraint_update_interval``: env steps of policy optimisation
            between two constraint adjustments; ``constraint_gradient_steps``: gradient
            steps of one adjustment; ``constraint_net_arch``, ``constraint_lr``, ...), and
            further :class:`~tcl_sb3.sac_lag.SACLag` arguments (``learning_rate``,
            ``batch_size``, ``buffer_size``, ``lagrange_lr``, ``policy_kwargs``, ``seed``,
            ...), with SACLag's defaults.

    Raises:
        ValueError: On an invalid hyperparameter, a per-episode ``cost_limit_type``, or no
            demonstrations (and none shipped).
    """

    method_name: ClassVar[str] = "ICL-Soft"
    default_tb_log_name: ClassVar[str] = method_name

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        demonstrations: Demonstrations | None = None,
        *,
        cost_limit: float = 0.1,
        penalty_coef: float = 10.0,
        constraint_agent_window: int | None = None,
        **kwargs: Unpack[LearnedCostKwargs],
    ) -> None:
        if kwargs.get("cost_limit_type", "per_step") != "per_step":
            raise ValueError(
                "ICL-Soft's budget beta is per step here (both steps read the mean per-step "
                f"cost); got cost_limit_type={kwargs['cost_limit_type']!r}. Divide a "
                "per-episode budget by the episode length."
            )
        if cost_limit is not None and not (is_finite_number(cost_limit) and 0 < cost_limit < 1):
            raise ValueError(
                f"`cost_limit` (beta) must be in (0, 1) for a cost in (0, 1), got {cost_limit}."
            )
        check_positive(penalty_coef=penalty_coef)
        self.penalty_coef = float(penalty_coef)
        super().__init__(
            policy,
            env,
            demonstrations,
            cost_limit=cost_limit,
            constraint_agent_window=constraint_agent_window,
            **kwargs,
        )

    def learned_cost(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The soft constraint's cost ``c_theta(s', a) = sigmoid(logit) in (0, 1)``."""
        return th.sigmoid(self.constraint_net(obs, actions))

    def _constraint_terms(
        self, net: MlpRewardNet
    ) -> tuple[dict[str, tuple[float, RewardNet]], float]:
        return {"cost": (1.0, TransformedRewardNet(net, "sigmoid"))}, 0.0

    def adjustment_loss(
        self,
        demo_obs: th.Tensor,
        demo_actions: th.Tensor,
        agent_obs: th.Tensor,
        agent_actions: th.Tensor,
    ) -> tuple[th.Tensor, dict[str, th.Tensor]]:
        """The constraint adjustment's penalised objective.

        ``-E_{pi_mix}[c] + alpha * ReLU(E_{D_E}[c] - beta)``: raise the cost of the
        agent's samples while the expert's mean cost stays within the budget.

        Args:
            demo_obs: Demonstration next observations.
            demo_actions: Their normalised actions.
            agent_obs: Agent next observations (the past policies' samples).
            agent_actions: Their normalised actions.

        Returns:
            The loss and detached statistics.
        """
        assert self.cost_limit is not None
        cost_demo = self.learned_cost(demo_obs, demo_actions).mean()
        cost_agent = self.learned_cost(agent_obs, agent_actions).mean()
        # max_c J_c(pi_mix) s.t. J_c(pi_E) <= beta, by penalty
        violation = F.relu(cost_demo - self.cost_limit)
        loss = -cost_agent + self.penalty_coef * violation
        return loss, {
            "constraint_loss": loss.detach(),
            "cost_demo_mean": cost_demo.detach(),
            "cost_agent_mean": cost_agent.detach(),
        }

    def constraint_step(self) -> dict[str, float]:
        """One constraint adjustment: ``constraint_gradient_steps`` penalised steps.

        Returns:
            Means of the statistics over the steps.
        """
        totals: dict[str, float] = {}
        for _ in range(self.constraint_gradient_steps):
            demo_obs, demo_actions = self._sample_expert(self.constraint_batch_size)
            agent = self._sample_agent_batch(self.constraint_batch_size)
            loss, info = self.adjustment_loss(
                demo_obs, demo_actions, agent.next_observations, agent.actions
            )
            self._optimize_constraint(loss)
            for key, value in info.items():
                totals[key] = totals.get(key, 0.0) + float(value)
        return {key: value / self.constraint_gradient_steps for key, value in totals.items()}


__all__ = ["ICLSoft"]
