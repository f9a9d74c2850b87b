"""The KL term of TCL's approximated ``J_RD`` (Eq. approx) for continuous actions.

``KL(exp(Q_p(s,.)/T)/Z_p || exp(Q(s,.)/T)/Z)`` needs the normalisers ``Z_p`` and ``Z``,
integrals over the action box. Both energy-based policies are estimated on one shared set
of sampled actions per state, drawn from a mixture proposal ``q(a|s)`` of the uniform
density on the (normalised) action box ``[-1, 1]^d`` and the policy ``pi``:
``Z ~ mean_j exp(Q(s, a_j)/T) / q(a_j|s)`` (likewise ``Z_p``) and
``KL ~ sum_j w_j [log pi_p(a_j|s) - log pi(a_j|s)]`` with self-normalised weights
``w_j ~ exp(Q_p(s, a_j)/T) / q(a_j|s)``, a consistent estimate; with uniform samples only
it is the KL of the two softmaxes over the samples.
"""

from __future__ import annotations

import math

import torch as th
from stable_baselines3.sac.policies import Actor


def policy_log_prob(actor: Actor, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
    """``log pi(a|s)`` of given normalised actions, without gradient, shape ``(batch,)``."""
    with th.no_grad():
        mean_actions, log_std, kwargs = actor.get_action_dist_params(obs)
        distribution = actor.action_dist.proba_distribution(mean_actions, log_std, **kwargs)
        return distribution.log_prob(actions).reshape(-1)


def proposal_samples(
    actor: Actor, obs: th.Tensor, uniform_samples: int, policy_samples: int, action_dim: int
) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """Actions for each state from the mixture proposal, and their log proposal density.

    Args:
        actor: SAC's actor (``pi``).
        obs: States ``s``, ``(batch, obs_dim)``.
        uniform_samples: Actions per state drawn uniformly over ``[-1, 1]^d``.
        policy_samples: Actions per state drawn from ``pi``.
        action_dim: ``d``.

    Returns:
        The repeated states and the actions, each ``(batch * n, ...)`` with
        ``n = uniform_samples + policy_samples`` (state-major), and ``log q(a_j|s)``,
        ``(batch, n)``.
    """
    batch = obs.shape[0]
    n_samples = uniform_samples + policy_samples
    flat_obs = obs.repeat_interleave(n_samples, dim=0)
    parts = [2.0 * th.rand(batch, uniform_samples, action_dim, device=obs.device) - 1.0]
    if policy_samples > 0:
        with th.no_grad():
            pi_actions, _ = actor.action_log_prob(obs.repeat_interleave(policy_samples, dim=0))
        parts.append(pi_actions.reshape(batch, policy_samples, action_dim))
    flat_actions = th.cat(parts, dim=1).reshape(batch * n_samples, action_dim)

    # log q(a_j|s) of the mixture proposal (uniform density on [-1, 1]^d is 2^-d)
    log_uniform = -action_dim * math.log(2.0)
    if policy_samples == 0:
        return flat_obs, flat_actions, th.full((batch, n_samples), log_uniform, device=obs.device)
    log_pi = policy_log_prob(actor, flat_obs, flat_actions).reshape(batch, n_samples)
    if uniform_samples == 0:
        return flat_obs, flat_actions, log_pi
    log_proposal = th.logaddexp(
        math.log(uniform_samples / n_samples) + th.full_like(log_pi, log_uniform),
        math.log(policy_samples / n_samples) + log_pi,
    )
    return flat_obs, flat_actions, log_proposal


def sampled_kl(logits_p: th.Tensor, logits: th.Tensor, log_proposal: th.Tensor) -> th.Tensor:
    """The self-normalised estimate of ``KL(pi_p || pi)``, batch mean.

    Args:
        logits_p: ``Q_p(s, a_j) / T``, ``(batch, n)``.
        logits: ``Q(s, a_j) / T``, ``(batch, n)``.
        log_proposal: ``log q(a_j|s)``, ``(batch, n)``.

    Returns:
        The scalar estimate; its gradient reaches whatever ``logits_p`` and ``logits``
        carry.
    """
    # log pi_p(a_j|s) = Q_p/T - log Z_p and log pi(a_j|s) = Q/T - log Z, with the
    # importance-sampled normalisers (their common log(n_samples) cancels)
    log_weights_p = logits_p - log_proposal
    log_pi_p = logits_p - th.logsumexp(log_weights_p, dim=1, keepdim=True)
    log_pi_total = logits - th.logsumexp(logits - log_proposal, dim=1, keepdim=True)
    weights_p = th.softmax(log_weights_p, dim=1)
    return (weights_p * (log_pi_p - log_pi_total)).sum(dim=1).mean()


__all__ = ["policy_log_prob", "proposal_samples", "sampled_kl"]
