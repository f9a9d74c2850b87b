"""ICRL: inverse constrained reinforcement learning (Malik et al. 2021), on SACLag's pieces.

Malik, S., Anwar, U., Aghasi, A. and Ahmed, A. "Inverse Constrained Reinforcement
Learning", ICML 2021. Given the nominal (task) reward ``r`` and demonstrations ``D`` of
an expert that maximises it under unknown hard constraints, ICRL learns a feasibility
classifier ``zeta_theta(s, a) in (0, 1)`` (1: allowed) by maximum likelihood under the
maximum-entropy model ``pi(tau) ~ exp(beta r(tau)) prod_t zeta_theta(s_t, a_t)``:

    L(theta) = 1/N sum_{tau in D} [beta r(tau) + log zeta_theta(tau)]
               - log int exp(beta r(tau)) zeta_theta(tau) dtau                  (Eq. ll)

    grad L ~= 1/N sum_{D} sum_t grad log zeta_theta(s_t, a_t)
              - 1/M sum_{S} sum_t w(s_t, a_t) grad log zeta_theta(s_t, a_t)     (Eq. grad_theta_is)

with ``S`` sampled from the policy ``pi_theta_bar`` trained under an older ``zeta``, and
the importance weights ``w = zeta_theta / zeta_theta_bar`` (Eq. is_weights), plus the
regulariser ``R(theta) = -delta sum_{D, S} |1 - zeta_theta|`` (Eq. reg) that prefers the
fewest constraints. The policy is the forward step, constrained RL with the cost
``1 - zeta_theta`` (Eq. min_max):

    min_{lambda >= 0} max_pi  J_r(pi) + H(pi)/beta - lambda (E_pi[1 - zeta_theta] - alpha)

and each backward phase stops early when the forward or reverse KL between the old and
new policies, bounded through the weights (Eq. trust_kl), exceeds its limit.

The off-policy reading implemented here: the forward step is SACLag on the env's reward
(the ground-truth task reward, which ICRL is given) with the learned cost
``c = 1 - zeta_theta(s', a)`` (:class:`~tcl_sb3.baselines.common.learned_cost.LearnedCostSACLag`);
every ``constraint_update_interval`` env steps a backward phase of at most
``constraint_gradient_steps`` gradient steps runs on demonstration minibatches and on agent
minibatches from the last ``constraint_agent_window`` steps of the replay buffer (the
samples of the policy trained under the phase's starting ``zeta_theta_bar``). The weights
are per step (the paper's per-step gradient) and self-normalised over the minibatch; the
KL bounds use the per-step weights too (trajectory products of 100 steps would make them
meaningless). The learned constraint is ``c = 1 - zeta_theta`` with the paper's threshold
``xi = max_{D_E} c`` for transfer.
"""

from __future__ import annotations

import copy
import math
from typing import ClassVar

import torch as th
from stable_baselines3.common.type_aliases import GymEnv
from torch.nn import functional as F
from typing_extensions import Unpack

from tcl_sb3.baselines.common.learned_cost import LearnedCostKwargs, LearnedCostSACLag
from tcl_sb3.common.checks import check_finite, check_fraction, check_positive_or_inf
from tcl_sb3.common.reward_nets import MlpRewardNet, RewardNet, TransformedRewardNet
from tcl_sb3.demonstrations import Demonstrations
from tcl_sb3.sac_lag import SACLagPolicy


class ICRL(LearnedCostSACLag):
    """Inverse constrained RL (Malik et al. 2021): a feasibility net by max-ent likelihood.

    The constraint net outputs the logit of ``zeta_theta(s', a)``; the forward step's cost
    and the learned constraint are ``c = 1 - zeta_theta``. See the module docstring for the
    objective and ``docs/algorithms/baselines.md`` for usage.

    Args:
        policy: The policy model (``"MlpPolicy"`` or a :class:`SACLagPolicy` subclass).
        env: The env (a Gymnasium env, its id, or a ``VecEnv``); its reward is the task
            reward ICRL is given.
        demonstrations: ``D_E`` (``None``: the ones shipped for the env's id).
        cost_limit: ``alpha``, the forward step's limit on ``E_pi[1 - zeta_theta]`` (per
            step by default; the paper sets it "to a very small value" and notes that 0
            leaves an empty feasible set for a sigmoid ``zeta``).
        regularizer_coef: ``delta`` of the regulariser ``R`` (Eq. reg), in ``[0, 1)``,
            applied to the mean of ``1 - zeta`` over both minibatches.
        importance_sampling: Weight the agent term by ``zeta_theta / zeta_theta_bar``
            (Eq. is_weights); ``False`` is the paper's "no IS" ablation.
        max_forward_kl: ``epsilon_F``: stop the backward phase once the bound
            ``2 log mean(w)`` on ``KL(pi_theta_bar || pi_theta)`` reaches it (``inf``: off).
        max_reverse_kl: ``epsilon_R``: likewise for the bound
            ``E[(w - mean(w)) log w] / mean(w)`` on ``KL(pi_theta || pi_theta_bar)``.
        constraint_agent_window: Agent samples come from the last this many steps of the
            replay buffer (default: those of the last forward step); ``None``: all of it.
        kwargs: The arguments of ``zeta``'s net and updates, documented with their
            defaults on :class:`~tcl_sb3.baselines.common.learned_cost.LearnedCostSACLag`
            (``constraint_inputs``: ``"state_action"`` for ``zeta(s', a)``, the paper's;
            ``constraint_update_interval``: env steps of the forward step between two
            backward phases; ``constraint_gradient_steps``: ``B``, the most gradient steps
            of one backward phase; ``constraint_net_arch``, ``constraint_lr``, ...), and
            further :class:`~tcl_sb3.sac_lag.SACLag` arguments (``learning_rate``,
            ``batch_size``, ``buffer_size``, ``cost_limit_type``, ``lagrange_lr``,
            ``policy_kwargs``, ``seed``, ...), with SACLag's defaults.

    Raises:
        ValueError: On an invalid hyperparameter, or no demonstrations (and none shipped).
    """

    method_name: ClassVar[str] = "ICRL"
    default_tb_log_name: ClassVar[str] = method_name

    def __init__(
        self,
        policy: str | type[SACLagPolicy],
        env: GymEnv | str,
        demonstrations: Demonstrations | None = None,
        *,
        cost_limit: float = 0.1,
        regularizer_coef: float = 0.1,
        importance_sampling: bool = True,
        max_forward_kl: float = 1.0,
        max_reverse_kl: float = 1.0,
        constraint_agent_window: int | None = 1000,
        **kwargs: Unpack[LearnedCostKwargs],
    ) -> None:
        check_finite(cost_limit=cost_limit)
        # delta of the regulariser R (Eq. reg), in [0, 1)
        self.regularizer_coef = check_fraction("regularizer_coef", regularizer_coef)
        check_positive_or_inf(max_forward_kl=max_forward_kl, max_reverse_kl=max_reverse_kl)
        self.importance_sampling = bool(importance_sampling)
        self.max_forward_kl = float(max_forward_kl)
        self.max_reverse_kl = float(max_reverse_kl)
        super().__init__(
            policy,
            env,
            demonstrations,
            cost_limit=cost_limit,
            constraint_agent_window=constraint_agent_window,
            **kwargs,
        )

    def feasibility(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """``zeta_theta(s', a)`` in ``(0, 1)`` (1: allowed), shape ``(batch,)``."""
        return th.sigmoid(self.constraint_net(obs, actions))

    def learned_cost(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        """The forward step's cost ``1 - zeta_theta(s', a)`` (footnote of Eq. ll)."""
        return 1.0 - self.feasibility(obs, actions)

    def _constraint_terms(
        self, net: MlpRewardNet
    ) -> tuple[dict[str, tuple[float, RewardNet]], float]:
        # c = 1 - zeta = 1 - sigmoid(logit): offset 1, one negative sigmoid term
        return {"feasibility": (-1.0, TransformedRewardNet(net, "sigmoid"))}, 1.0

    def icrl_loss(
        self,
        demo_obs: th.Tensor,
        demo_actions: th.Tensor,
        agent_obs: th.Tensor,
        agent_actions: th.Tensor,
        old_net: MlpRewardNet,
    ) -> tuple[th.Tensor, dict[str, th.Tensor]]:
        """Minus the regularised log-likelihood of Eq. (ll), whose gradient is Eq. (grad_theta_is).

        ``-(mean_D log zeta - mean_S w log zeta) + delta (mean_D (1 - zeta) + mean_S (1 - zeta))``
        with ``w = zeta_theta / zeta_theta_bar`` (Eq. is_weights, detached, normalised to
        mean 1 over the minibatch).

        Args:
            demo_obs: Demonstration next observations.
            demo_actions: Their normalised actions.
            agent_obs: Agent next observations (from the forward step's policy).
            agent_actions: Their normalised actions.
            old_net: ``zeta_theta_bar``'s logit net, the one the policy was trained under.

        Returns:
            The loss and detached statistics.
        """
        logit_demo = self.constraint_net(demo_obs, demo_actions)
        logit_agent = self.constraint_net(agent_obs, agent_actions)
        log_zeta_demo = F.logsigmoid(logit_demo)
        log_zeta_agent = F.logsigmoid(logit_agent)
        if self.importance_sampling:
            with th.no_grad():
                weights = th.exp(log_zeta_agent - F.logsigmoid(old_net(agent_obs, agent_actions)))
                weights = weights / weights.mean()
        else:
            weights = th.ones_like(log_zeta_agent)
        # Eq. (grad_theta_is): expert term minus importance-weighted agent term
        log_likelihood = log_zeta_demo.mean() - (weights * log_zeta_agent).mean()
        # Eq. (reg): -delta sum |1 - zeta| (zeta in (0, 1)), as a mean over both batches
        regularizer = (1.0 - th.sigmoid(logit_demo)).mean() + (1.0 - th.sigmoid(logit_agent)).mean()
        loss = -log_likelihood + self.regularizer_coef * regularizer
        return loss, {
            "constraint_loss": loss.detach(),
            "feasibility_demo_mean": th.sigmoid(logit_demo).detach().mean(),
            "feasibility_agent_mean": th.sigmoid(logit_agent).detach().mean(),
        }

    def constraint_step(self) -> dict[str, float]:
        """One backward phase of Algorithm 1: up to ``B`` steps, KL-based early stopping.

        Returns:
            Means of the statistics over the phase's steps, the KL bounds of its last step
            and the number of steps run.
        """
        # zeta_theta_bar: the constraint the forward step's policy was trained under
        old_net = copy.deepcopy(self.constraint_net).eval().requires_grad_(False)
        totals: dict[str, float] = {}
        forward_kl = reverse_kl = 0.0
        steps = 0
        for _ in range(self.constraint_gradient_steps):
            demo_obs, demo_actions = self._sample_expert(self.constraint_batch_size)
            agent = self._sample_agent_batch(self.constraint_batch_size)
            loss, info = self.icrl_loss(
                demo_obs, demo_actions, agent.next_observations, agent.actions, old_net
            )
            self._optimize_constraint(loss)
            steps += 1
            for key, value in info.items():
                totals[key] = totals.get(key, 0.0) + float(value)
            # Eq. (trust_kl): bounds on both KLs between pi_theta_bar and pi_theta
            forward_kl, reverse_kl = self._kl_bounds(
                agent.next_observations, agent.actions, old_net
            )
            if forward_kl >= self.max_forward_kl or reverse_kl >= self.max_reverse_kl:
                break
        stats = {key: value / steps for key, value in totals.items()}
        stats.update(
            {
                "forward_kl_bound": forward_kl,
                "reverse_kl_bound": reverse_kl,
                "backward_steps": steps,
            }
        )
        return stats

    def _kl_bounds(
        self, obs: th.Tensor, actions: th.Tensor, old_net: MlpRewardNet
    ) -> tuple[float, float]:
        """The KL bounds of Eq. (trust_kl) with per-step weights ``w = zeta / zeta_bar``.

        Returns:
            ``2 log mean(w)`` (forward) and ``E[(w - mean w) log w] / mean w`` (reverse).
        """
        with th.no_grad():
            log_w = F.logsigmoid(self.constraint_net(obs, actions)) - F.logsigmoid(
                old_net(obs, actions)
            )
            w = th.exp(log_w)
            w_mean = w.mean()
            forward = 2.0 * math.log(float(w_mean))
            reverse = float(((w - w_mean) * log_w).mean() / w_mean)
        return forward, reverse


__all__ = ["ICRL"]
