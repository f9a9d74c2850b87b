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
"""

from __future__ import annotations

import math

import torch as th
from stable_baselines3.common.type_aliases import PyTorchObs
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor

#: SB3's ``SquashedDiagGaussianDistribution.epsilon``: keeps ``log(1 - tanh(u)^2)`` finite.
TANH_LOG_EPSILON = 1e-6
_HALF_LOG_2PI = 0.5 * math.log(2.0 * math.pi)


class SquashedGaussianActor(Actor):
    """SB3's SAC ``Actor`` (same constructor and parameters) with lean sampling."""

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
        noise = th.randn_like(mean)
        actions = th.tanh(th.addcmul(mean, log_std.exp(), noise))
        # Gaussian density of u = mean + std * noise, then the tanh change of variables
        log_prob = -0.5 * noise.square() - log_std - th.log1p(TANH_LOG_EPSILON - actions.square())
        return actions, log_prob.sum(dim=1) - _HALF_LOG_2PI * mean.shape[1]


__all__ = ["TANH_LOG_EPSILON", "SquashedGaussianActor"]
