"""Policies of SACLag and TCL: SAC's actor and reward critics, with optional cost critics."""

from __future__ import annotations

from typing import Any, ClassVar

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import BaseModel, BasePolicy, ContinuousCritic
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor, NatureCNN
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import Actor, SACPolicy
from torch import nn

from tcl_sb3.common.checks import is_integer
from tcl_sb3.sac_lag.actor import SquashedGaussianActor
from tcl_sb3.sac_lag.critics import EnsembleCritic
from tcl_sb3.sac_lag.optim import FusedAdam


def fused_optimizer_kwargs(kwargs: dict[str, Any], **defaults: Any) -> dict[str, Any]:
    """A policy's keyword arguments with fused Adam's ``optimizer_kwargs`` by default.

    Where ``optimizer_kwargs`` is absent or ``None`` and ``optimizer_class`` (absent: SB3's
    default Adam) is Adam or AdamW, it becomes ``{**defaults, "fused": True}``: the one-kernel
    update of :class:`~tcl_sb3.sac_lag.optim.FusedAdam` through Adam's own ``step``.

    Args:
        kwargs: The policy's keyword arguments (not modified).
        defaults: Optimiser arguments of the policy's own default (e.g. CrossQ's ``betas``).

    Returns:
        A new dict of the keyword arguments.
    """
    kwargs = dict(kwargs)
    optimizer_class = kwargs.get("optimizer_class", th.optim.Adam)
    if kwargs.get("optimizer_kwargs") is None and optimizer_class in (
        th.optim.Adam,
        th.optim.AdamW,
    ):
        kwargs["optimizer_kwargs"] = {**defaults, "fused": True}
    return kwargs


class CostCriticsMixin(BasePolicy):
    """Cost critics for an off-policy actor-critic policy: ``cost_critic`` and its target.

    Mixed in before the policy class (``class SACLagPolicy(CostCriticsMixin, SACPolicy)``):
    its constructor keeps ``n_cost_critics`` and calls the policy's with
    :func:`fused_optimizer_kwargs`, and its ``_build`` calls :meth:`_build_cost_critics`
    after the policy's own networks. The cost critics are SB3
    :class:`~stable_baselines3.common.policies.ContinuousCritic` networks (the class of
    :attr:`cost_critic_class`) with the reward critics' architecture and an optimiser of
    their own, all attributes of the policy so that ``save``/``load`` keep them. They are
    built from a forked RNG: adding them does not shift the random stream of the networks
    of the policy they are mixed into.

    Args:
        observation_space: Observation space.
        action_space: Action space.
        lr_schedule: Learning-rate schedule of the networks.
        n_cost_critics: Number of cost critics (twin by default; 0: none).
        kwargs: The arguments of the policy class mixed into; ``optimizer_kwargs=None``
            is :attr:`default_optimizer_kwargs` with ``"fused": True`` for Adam and AdamW
            (:func:`fused_optimizer_kwargs`).
    """

    #: The cost critics' class (a critic with ``n_critics`` heads, ``forward(obs, actions)``
    #: returning one ``(batch, 1)`` tensor per head).
    cost_critic_class: ClassVar[type[BaseModel]] = ContinuousCritic
    #: Whether the cost critics have a Polyak-averaged target copy.
    cost_critic_has_target: ClassVar[bool] = True
    #: Keys of ``critic_kwargs`` the cost critics do not take (e.g. TQC's ``n_quantiles``).
    cost_critic_ignored_kwargs: ClassVar[tuple[str, ...]] = ()
    #: The optimiser arguments of the policy's own default, beside ``fused`` (see
    #: :func:`fused_optimizer_kwargs`; e.g. CrossQ's ``betas``).
    default_optimizer_kwargs: ClassVar[dict[str, Any]] = {}

    n_cost_critics: int
    share_features_extractor: bool
    critic_kwargs: dict[str, Any]
    cost_critic: Any
    cost_critic_target: Any

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        *,
        n_cost_critics: int = 2,
        **kwargs: Any,
    ) -> None:
        self._set_n_cost_critics(n_cost_critics)  # read by _build
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            **fused_optimizer_kwargs(kwargs, **self.default_optimizer_kwargs),
        )

    def _set_n_cost_critics(self, n_cost_critics: int) -> None:
        """Check and keep ``n_cost_critics`` before the policy's ``__init__`` (``_build`` reads it).

        Raises:
            ValueError: If it is not an integer >= 0.
        """
        if not (is_integer(n_cost_critics) and n_cost_critics >= 0):
            raise ValueError(f"`n_cost_critics` must be an integer >= 0, got {n_cost_critics!r}.")
        self.n_cost_critics = int(n_cost_critics)

    def _build(self, lr_schedule: Schedule) -> None:
        """The policy's networks (its own ``_build``), then the cost critics."""
        # The policy class this is mixed into (SACPolicy, TQCPolicy, CrossQPolicy) builds first
        super()._build(lr_schedule)  # type: ignore[misc]
        self._build_cost_critics(lr_schedule)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            n_cost_critics=self.n_cost_critics,
            share_features_extractor=self.share_features_extractor,
        )
        return data

    def _build_cost_critics(self, lr_schedule: Schedule) -> None:
        """Build ``cost_critic``, its optimiser and ``cost_critic_target`` (or ``None``)."""
        self._training_mode_modules: tuple[nn.Module, ...] | None = None
        if self.n_cost_critics == 0:
            self.cost_critic = self.cost_critic_target = None
            return
        # A forked RNG: SACLag(cost_limit=None) with SB3's modules reproduces SB3's SAC bit
        # for bit under the same seed (tests/test_sac_lag_run.py checks it)
        shared = self.share_features_extractor
        with th.random.fork_rng(devices=[]):
            actor_features = self.get_submodule("actor.features_extractor")
            assert isinstance(actor_features, BaseFeaturesExtractor)
            cost_critic = self.make_cost_critic(actor_features if shared else None)
            cost_critic_target = (
                self.make_cost_critic(None) if self.cost_critic_has_target else None
            )
        if cost_critic_target is not None:
            cost_critic_target.load_state_dict(cost_critic.state_dict())
            cost_critic_target.set_training_mode(False)
        # As for the reward critics: a shared features extractor is trained by the actor only
        cost_critic_parameters = [
            param
            for name, param in cost_critic.named_parameters()
            if not (shared and "features_extractor" in name)
        ]
        cost_critic.optimizer = self.optimizer_class(
            cost_critic_parameters,
            lr=lr_schedule(1),  # type: ignore[call-arg]
            **self.optimizer_kwargs,
        )
        self.cost_critic, self.cost_critic_target = cost_critic, cost_critic_target

    def _cost_critic_class(self) -> type[BaseModel]:
        """The class of the cost critics (:attr:`cost_critic_class` unless overridden)."""
        return self.cost_critic_class

    def make_cost_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> Any:
        """Create a cost critic: the critics' architecture with ``n_cost_critics`` heads.

        Args:
            features_extractor: A features extractor to share (``None``: a new one).

        Returns:
            The cost critic (a :attr:`cost_critic_class`), on the policy's device.
        """
        kwargs = {
            key: value
            for key, value in self.critic_kwargs.items()
            if key not in self.cost_critic_ignored_kwargs
        }
        kwargs = self._update_features_extractor(
            {**kwargs, "n_critics": self.n_cost_critics}, features_extractor
        )
        return self._cost_critic_class()(**kwargs).to(self.device)

    def set_training_mode(self, mode: bool) -> None:
        """Put the actor, critics and cost critics in training or evaluation mode.

        The modules SB3's policy switches (actor and critics, not their targets) and the
        cost critics, with the same effect as ``nn.Module.train``. SB3 calls this two or
        three times per env step (rollout, ``predict``, ``train``), and ``Module.train``
        walks every submodule through ``nn.Module.__setattr__``, which costs more than a
        cost critic's forward pass at SAC's network sizes: the modules are gathered once
        and, when none overrides ``train``, their flags are set directly.

        Args:
            mode: ``True`` for training mode (batch norm, dropout), ``False`` for evaluation.
        """
        modules = self._training_mode_modules
        if modules is None:
            roots: list[nn.Module] = [self.get_submodule("actor"), self.get_submodule("critic")]
            if self.cost_critic is not None:
                roots.append(self.cost_critic)
            gathered = {id(m): m for root in roots for m in root.modules()}
            if all(type(m).train is nn.Module.train for m in gathered.values()):
                modules = self._training_mode_modules = tuple(gathered.values())
        if modules is None:  # a module overrides train(): take the slow, general path
            super().set_training_mode(mode)
            if self.cost_critic is not None:
                self.cost_critic.set_training_mode(mode)
            return
        for module in modules:
            module.__dict__["training"] = mode
        self.__dict__["training"] = mode


class SACLagPolicy(CostCriticsMixin, SACPolicy):
    """SAC's policy (actor, reward critics and their targets) with optional cost critics.

    The actor is a :class:`~tcl_sb3.sac_lag.actor.SquashedGaussianActor` (SB3's actor
    with lean sampling) and the reward and cost critics ``Q_c`` are
    :class:`~tcl_sb3.sac_lag.critics.EnsembleCritic` networks (SB3's ``ContinuousCritic``
    heads, evaluated as one batched network) by default; ``actor_class=Actor``,
    ``critic_class=ContinuousCritic`` and ``optimizer_class=torch.optim.Adam`` give SB3's
    own modules. The cost critics have the reward
    critics' architecture, a target copy and an optimiser of their own,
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
        optimizer_class: Optimiser class of every network. The default,
            :class:`~tcl_sb3.sac_lag.optim.FusedAdam`, is Adam with PyTorch's fused kernel,
            called without ``Adam.step``'s Python (SB3's default is ``torch.optim.Adam``,
            whose per-tensor loop is PyTorch's default on CPU and costs more than a critic's
            forward pass at SAC's network sizes).
        optimizer_kwargs: Optimiser keyword arguments, excluding the learning rate. ``None``
            is ``{"fused": True}`` for ``torch.optim.Adam`` and ``AdamW`` (the same update
            as the per-tensor loop); pass ``{}`` for PyTorch's default implementation.
        n_critics: Number of reward critics.
        share_features_extractor: Whether the critics (reward and cost) use the actor's
            features extractor.
        n_cost_critics: Number of cost critics (twin by default; 0: none, and
            ``cost_critic`` and ``cost_critic_target`` are ``None``).
        critic_class: The class of the reward and cost critics: :class:`EnsembleCritic`
            (default) or SB3's ``ContinuousCritic`` (the same functions, one head after
            the other), or any class with ``ContinuousCritic``'s constructor and
            ``forward``.
        actor_class: The actor's class: :class:`SquashedGaussianActor` (default) or SB3's
            SAC ``Actor`` (the same networks and distribution), or a subclass of either.
    """

    cost_critic: EnsembleCritic | ContinuousCritic | None
    cost_critic_target: EnsembleCritic | ContinuousCritic | None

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
        optimizer_class: type[th.optim.Optimizer] = FusedAdam,
        optimizer_kwargs: dict[str, Any] | None = None,
        n_critics: int = 2,
        share_features_extractor: bool = False,
        n_cost_critics: int = 2,
        critic_class: type[BaseModel] = EnsembleCritic,
        actor_class: type[Actor] = SquashedGaussianActor,
    ) -> None:
        if not (isinstance(critic_class, type) and issubclass(critic_class, BaseModel)):
            raise ValueError(
                "`critic_class` must be a critic class (EnsembleCritic, SB3's "
                f"ContinuousCritic or a BaseModel subclass), got {critic_class!r}."
            )
        if not (isinstance(actor_class, type) and issubclass(actor_class, Actor)):
            raise ValueError(
                "`actor_class` must be SB3's SAC Actor or a subclass (e.g. "
                f"SquashedGaussianActor), got {actor_class!r}."
            )
        # Read by _build, which SACPolicy.__init__ calls
        self.critic_class = critic_class
        self.actor_class = actor_class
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
            n_cost_critics=n_cost_critics,
        )

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        """SB3's actor factory, with :attr:`actor_class` (``features_extractor``: to share)."""
        return self._make_network(self.actor_class, self.actor_kwargs, features_extractor)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> Any:
        """SB3's critic factory, with :attr:`critic_class` (``features_extractor``: to share)."""
        return self._make_network(self.critic_class, self.critic_kwargs, features_extractor)

    def _make_network(
        self,
        network_class: type[Any],
        kwargs: dict[str, Any],
        features_extractor: BaseFeaturesExtractor | None,
    ) -> Any:
        """``network_class(**kwargs)`` with the features extractor (``None``: a new one)."""
        kwargs = self._update_features_extractor(kwargs, features_extractor)
        return network_class(**kwargs).to(self.device)

    def _cost_critic_class(self) -> type[BaseModel]:
        return self.critic_class

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(critic_class=self.critic_class, actor_class=self.actor_class)
        return data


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
