"""SquashedGaussianActor: SB3's SAC actor with its sampling written as plain tensor ops.

SB3's :class:`~stable_baselines3.sac.policies.Actor` samples through
``SquashedDiagGaussianDistribution``, a ``torch.distributions.Normal`` built per call; at
SAC's network sizes on a CPU its Python costs about as much as the actor's layers. This
subclass has the same networks and parameters (checkpoints load in either class) and draws
the same distribution, without the distribution objects:

* ``u = mu(s) + sigma(s) * eps``, ``eps ~ N(0, I)``, ``a = tanh(u)``;
* ``log pi(a|s) = sum_k [-eps_k^2 / 2 - log sigma_k(s) - log(2 pi) / 2
  - log(1 - a_k^2 + 1e-6)]`` (SAC's change of variables, Haarnoja et al. 2018, Appendix C,
  with SB3's ``1e-6``).

With gSDE (``use_sde=True``) it is SB3's actor unchanged.

:meth:`SquashedGaussianActor.joint_action_log_prob` samples at ``s`` and ``s'`` from one
forward over both batches, the noise drawn per batch as two calls draw it.
"""

from __future__ import annotations

import math
from typing import Any, TypeGuard

import torch as th
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor
from torch import nn

#: SB3's ``SquashedDiagGaussianDistribution.epsilon``: keeps ``log(1 - tanh(u)^2)`` finite.
TANH_LOG_EPSILON = 1e-6
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


class SquashedGaussianActor(Actor):
    """SB3's SAC ``Actor`` (same constructor and parameters) with lean sampling."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        #: Whether every layer treats the samples of a batch independently (no batch
        #: norm), so that one forward over two batches computes two forwards' values.
        self.samples_independently = not any(
            isinstance(module, nn.modules.batchnorm._BatchNorm) for module in self.modules()
        )

    def _mean_and_log_std(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        features = self.extract_features(obs, self.features_extractor)
        latent_pi = self.latent_pi(features)
        log_std = th.clamp(self.log_std(latent_pi), LOG_STD_MIN, LOG_STD_MAX)  # type: ignore[operator]
        return self.mu(latent_pi), log_std

    def forward(self, obs: PyTorchObs, deterministic: bool = False) -> th.Tensor:
        """Actions in ``[-1, 1]``: ``tanh(mu(s))``, or a sample ``tanh(mu + sigma * eps)``."""
        if self.use_sde:
            return super().forward(obs, deterministic)
        mean, log_std = self._mean_and_log_std(obs)
        if deterministic:
            return th.tanh(mean)
        return th.tanh(th.addcmul(mean, log_std.exp(), th.randn_like(mean)))

    def action_log_prob(self, obs: PyTorchObs) -> tuple[th.Tensor, th.Tensor]:
        """A reparameterised sample ``a ~ pi(.|s)`` and ``log pi(a|s)``, shape ``(batch,)``."""
        if self.use_sde:
            return super().action_log_prob(obs)
        mean, log_std = self._mean_and_log_std(obs)
        return _squash(mean, log_std, th.randn_like(mean))

    def joint_action_log_prob(
        self, obs: th.Tensor, next_obs: th.Tensor
    ) -> tuple[th.Tensor, th.Tensor, th.Tensor, th.Tensor]:
        """:meth:`action_log_prob` at ``obs`` and, without gradient, at ``next_obs``.

        One forward of the networks over both batches (half the ops of two) and the noise
        drawn per batch, in the order two calls draw it. For an actor whose layers treat
        samples independently (:attr:`samples_independently`) and without gSDE.

        Args:
            obs: Observations ``s``, ``(batch, obs_dim)``.
            next_obs: Observations ``s'``, ``(batch', obs_dim)``.

        Returns:
            ``(actions, log_prob, next_actions, next_log_prob)``, the log-probabilities of
            shape ``(batch, 1)``; the last two detached.
        """
        batch_size = len(obs)
        mean, log_std = self._mean_and_log_std(th.cat([obs, next_obs]))
        noise = th.cat([th.randn_like(mean[:batch_size]), th.randn_like(mean[batch_size:])])
        actions, log_prob = _squash(mean, log_std, noise)
        log_prob = log_prob.reshape(-1, 1)
        return (
            actions[:batch_size],
            log_prob[:batch_size],
            actions[batch_size:].detach(),
            log_prob[batch_size:].detach(),
        )


def _squash(mean: th.Tensor, log_std: th.Tensor, noise: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
    """``a = tanh(mean + std * noise)`` and ``log pi(a|s)``, shape ``(batch,)``."""
    actions = th.tanh(th.addcmul(mean, log_std.exp(), noise))
    # Gaussian density of u = mean + std * noise, then the tanh change of variables
    log_prob = -0.5 * noise.square() - log_std - th.log1p(TANH_LOG_EPSILON - actions.square())
    return actions, log_prob.sum(dim=1) - _HALF_LOG_2PI * mean.shape[1]


def samples_jointly(actor: nn.Module) -> TypeGuard[SquashedGaussianActor]:
    """Whether :meth:`SquashedGaussianActor.joint_action_log_prob` may sample for ``actor``.

    True for a :class:`SquashedGaussianActor` without gSDE whose layers treat samples
    independently and whose ``action_log_prob`` is this class's (an override keeps its
    own sampling).
    """
    return (
        isinstance(actor, SquashedGaussianActor)
        and not actor.use_sde
        and actor.samples_independently
        and type(actor).action_log_prob is SquashedGaussianActor.action_log_prob
    )


__all__ = ["TANH_LOG_EPSILON", "SquashedGaussianActor", "samples_jointly"]
