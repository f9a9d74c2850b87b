"""Policies of SACLag and TCL: SAC's actor and reward critics, with optional cost critics."""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor, NatureCNN
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import SACPolicy
from torch import nn

from tcl_sb3.common.checks import is_integer


class SACLagPolicy(SACPolicy):
    """SAC's policy (actor, reward critics and their targets) with optional cost critics.

    The cost critics ``Q_c`` are SB3 :class:`~stable_baselines3.common.policies.ContinuousCritic`
    networks with the critics' architecture, a target copy and an optimiser of their own,
    all attributes of the policy so that ``save``/``load`` keep them. SACLag builds them
    even when a run is unconstrained (``cost_limit=None``), so that every SACLag checkpoint
    has the same structure and an unconstrained model can be fine-tuned under a
    constraint; TCL, which has no constraint to learn, builds none
    (``n_cost_critics=0``).

    Args:
        observation_space: Observation space.
        action_space: Action space.
        lr_schedule: Learning-rate schedule of the networks.
        net_arch: Architecture of the actor and critics (the cost critics use the critics'
            one); ``None`` is SAC's ``[256, 256]``.
        activation_fn: Activation function.
        use_sde: Whether to use generalised State-Dependent Exploration.
        log_std_init: Initial log standard deviation (gSDE).
        use_expln: Use ``expln`` instead of ``exp`` for the gSDE std.
        clip_mean: Clip of the mean output with gSDE.
        features_extractor_class: Features extractor class.
        features_extractor_kwargs: Keyword arguments of the features extractor.
        normalize_images: Whether to divide image observations by 255.
        optimizer_class: Optimiser class of every network.
        optimizer_kwargs: Optimiser keyword arguments, excluding the learning rate. ``None``
            is ``{"fused": True}`` for Adam and AdamW (SB3's default is ``{}``): the fused
            kernel does the same update as PyTorch's per-tensor loop, which is the default
            on CPU and costs more than a critic's forward pass at SAC's network sizes.
            Pass ``{}`` for PyTorch's default implementation.
        n_critics: Number of reward critics.
        share_features_extractor: Whether the critics (reward and cost) use the actor's
            features extractor.
        n_cost_critics: Number of cost critics (twin by default; 0: none, and
            ``cost_critic`` and ``cost_critic_target`` are ``None``).
    """

    cost_critic: ContinuousCritic | None
    cost_critic_target: ContinuousCritic | None

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        use_sde: bool = False,
        log_std_init: float = -3,
        use_expln: bool = False,
        clip_mean: float = 2.0,
        features_extractor_class: type[BaseFeaturesExtractor] = FlattenExtractor,
        features_extractor_kwargs: dict[str, Any] | None = None,
        normalize_images: bool = True,
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        n_cost_critics: int = 2,
    ) -> None:
        if not (is_integer(n_cost_critics) and n_cost_critics >= 0):
            raise ValueError(f"`n_cost_critics` must be an integer >= 0, got {n_cost_critics!r}.")
        if optimizer_kwargs is None and optimizer_class in (th.optim.Adam, th.optim.AdamW):
            optimizer_kwargs = {"fused": True}
        # Read by _build, which SACPolicy.__init__ calls
        self.n_cost_critics = n_cost_critics
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            use_sde=use_sde,
            log_std_init=log_std_init,
            use_expln=use_expln,
            clip_mean=clip_mean,
            features_extractor_class=features_extractor_class,
            features_extractor_kwargs=features_extractor_kwargs,
            normalize_images=normalize_images,
            optimizer_class=optimizer_class,
            optimizer_kwargs=optimizer_kwargs,
            n_critics=n_critics,
            share_features_extractor=share_features_extractor,
        )

    def _build(self, lr_schedule: Schedule) -> None:
        super()._build(lr_schedule)
        if self.n_cost_critics == 0:
            self.cost_critic = self.cost_critic_target = None
            return
        # Build the cost critics from a forked RNG: adding them does not shift the random
        # stream of SAC's part, so SACLag(cost_limit=None) reproduces SB3's SAC bit for bit
        # under the same seed (tests/test_sac_lag_run.py checks it).
        with th.random.fork_rng(devices=[]):
            cost_critic = self.make_cost_critic(
                self.actor.features_extractor if self.share_features_extractor else None
            )
            cost_critic_target = self.make_cost_critic(None)
        cost_critic_target.load_state_dict(cost_critic.state_dict())
        # As for SAC's critics: a shared features extractor is trained by the actor only
        cost_critic_parameters = [
            param
            for name, param in cost_critic.named_parameters()
            if not (self.share_features_extractor and "features_extractor" in name)
        ]
        cost_critic.optimizer = self.optimizer_class(
            cost_critic_parameters,
            lr=lr_schedule(1),  # type: ignore[call-arg]
            **self.optimizer_kwargs,
        )
        cost_critic_target.set_training_mode(False)
        self.cost_critic, self.cost_critic_target = cost_critic, cost_critic_target

    def make_cost_critic(
        self, features_extractor: BaseFeaturesExtractor | None = None
    ) -> ContinuousCritic:
        """Create a cost critic: the critics' architecture with ``n_cost_critics`` heads.

        Args:
            features_extractor: A features extractor to share (``None``: a new one).

        Returns:
            The cost critic, on the policy's device.
        """
        critic_kwargs = self._update_features_extractor(
            {**self.critic_kwargs, "n_critics": self.n_cost_critics}, features_extractor
        )
        return ContinuousCritic(**critic_kwargs).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            n_cost_critics=self.n_cost_critics,
            share_features_extractor=self.share_features_extractor,
        )
        return data

    def set_training_mode(self, mode: bool) -> None:
        """Put the actor, critics and cost critics in training or evaluation mode.

        SB3 calls this two or three times per env step (rollout, ``predict``, ``train``);
        walking every submodule each time costs more than a cost critic's forward pass, so
        a call that changes nothing returns at once.

        Args:
            mode: ``True`` for training mode (batch norm, dropout), ``False`` for evaluation.
        """
        modules = [self.actor, self.critic]
        if self.cost_critic is not None:
            modules.append(self.cost_critic)
        if self.training == mode and all(module.training == mode for module in modules):
            return
        super().set_training_mode(mode)
        if self.cost_critic is not None:
            self.cost_critic.set_training_mode(mode)


class CnnPolicy(SACLagPolicy):
    """:class:`SACLagPolicy` on image observations: SB3's ``NatureCNN`` features extractor.

    The counterpart of SB3's SAC ``CnnPolicy``: the actor, the reward critics and the cost
    critics each read the image through a ``NatureCNN`` (shared with the actor only with
    ``share_features_extractor=True``). The observation space must be an image ``Box``
    (``uint8`` in ``[0, 255]``, at least 36 x 36 pixels; SB3 transposes channel-last images).

    Args:
        observation_space: Observation space (an image).
        action_space: Action space.
        lr_schedule: Learning-rate schedule of the networks.
        net_arch: Architecture of the actor and critics after the features extractor.
        features_extractor_class: Features extractor class (``NatureCNN``).
        kwargs: The other arguments of :class:`SACLagPolicy`.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        *,
        features_extractor_class: type[BaseFeaturesExtractor] = NatureCNN,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch,
            features_extractor_class=features_extractor_class,
            **kwargs,
        )


MlpPolicy = SACLagPolicy
