"""The benchmark protocols as data: the small default and the paper's full protocol.

A :class:`Protocol` says which environments and test scenarios are run, for how many seeds,
with which learning, transfer and evaluation budgets, and with which SACLag settings the
learned constraints are transferred (the same for every method, paper Sec. "Baseline
methods"). :data:`FULL` is the paper's protocol (``shared/spec/evaluation.md``):

* TrayCarry: 3 objects (bar, T, L) x 2 start-goal conditions (demonstration-like,
  uniform random), 1000 episodes each;
* WallFollow: 100 random sinusoidal walls; Wipe: 100 random sinusoidal surfaces;
* decomposition correlations over 100 random scenarios x 1000 samples;
* 32 demonstrations, 3 seeds.

:data:`SMALL` runs the same grid with small budgets and few episodes, so that the whole
pipeline (learning, transfer, evaluation, report) finishes in minutes; its numbers show that
the pipeline works, not what the methods can do.

Each env is tested in the scenarios its class declares (``test_scenarios``,
``correlation_scenario``: :meth:`EnvProtocol.of`).

Change a protocol with :func:`dataclasses.replace`, e.g.
``replace(SMALL, seeds=(0, 1, 2), transfer_timesteps=5_000)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

from tcl_gym import env_class
from tcl_sb3.baselines.registry import EXPERT, METHODS, TRUE_COST

#: Reference methods (the expert, SACLag on the true cost): not constraint learners; always
#: available, whatever the registry.
REFERENCE_METHODS: tuple[str, ...] = tuple(n for n, spec in METHODS.items() if spec.is_reference)

CostMode = Literal["raw", "indicator"]


@dataclass(frozen=True)
class EnvProtocol:
    """What is evaluated in one environment.

    Attributes:
        env_id: A ``tcl_gym`` env id.
        scenarios: The test scenarios, names of the env class's ``scenarios`` dict; the
            learned constraint is transferred to each (one SACLag per scenario) and the
            policy evaluated there.
        episodes: Evaluation episodes per scenario (episode ``k`` reset with seed
            ``eval_seed + k``, so every method meets the same test set).
        correlation_scenario: The scenario family of the decomposition correlations
            (``None``: none in this env).
    """

    env_id: str
    scenarios: tuple[str, ...]
    episodes: int
    correlation_scenario: str | None = None

    def __post_init__(self) -> None:
        if not self.scenarios:
            raise ValueError(f"{self.env_id}: an EnvProtocol needs at least one scenario.")
        if self.episodes < 1:
            raise ValueError(f"{self.env_id}: episodes must be >= 1, got {self.episodes}.")

    @classmethod
    def of(cls, env_id: str, episodes: int) -> EnvProtocol:
        """The protocol of an env as its class declares it.

        Args:
            env_id: A registered env id.
            episodes: Evaluation episodes per scenario.

        Returns:
            The env's ``test_scenarios`` and ``correlation_scenario``.

        Raises:
            ValueError: If the env's class declares no test scenarios.
        """
        env = env_class(env_id)
        scenarios = tuple(getattr(env, "test_scenarios", ()))
        if not scenarios:
            raise ValueError(
                f"{env_id} declares no test scenarios: set `test_scenarios` (names of its "
                f"`scenarios`) and `correlation_scenario` on {env.__name__} "
                "(docs/environments/index.md), or give EnvProtocol its scenarios."
            )
        return cls(env_id, scenarios, episodes, getattr(env, "correlation_scenario", None))


@dataclass(frozen=True)
class Protocol:
    """A benchmark protocol (see the module docstring).

    Attributes:
        name: A short name (``"small"``, ``"full"``).
        envs: The environments and their test scenarios.
        seeds: Seeds of learning and transfer; each (method, env, seed) is one job.
        learn_timesteps: ``total_timesteps`` given to each constraint-learning method.
        transfer_timesteps: Env steps of SACLag in each transfer (and of the true-cost
            reference).
        demonstrations: Use the first this many of the demonstrations shipped for the env
            (``None``: let the method load the shipped ones, all of them).
        correlation_scenarios: Scenarios of the decomposition correlations (0: off).
        correlation_samples: (observation, action) samples per correlation scenario.
        trajectories: Episodes per scenario whose paths are saved for the trajectory
            figure (the first ones of the test set).
        eval_seed: Seed of the first evaluation episode (10 000, as ``tcl demo``: away
            from the seeds 0..31 the shipped demonstrations were recorded with).
        transfer_demonstration_ratio: Share of SACLag's minibatches drawn from the
            demonstrations, relabelled with the task reward and the learned cost, in every
            transfer and in the true-cost reference (0: none). The pipeline of ``tcl demo``
            uses 0.25: without it SACLag froze near the start of WallFollow in every run
            measured (``docs/algorithms/sac_lag.md``).
        cost_mode: How transfer presents the learned cost to SACLag
            (:class:`tcl_sb3.transfer.RewardDecompositionWrapper`).
        indicator_limit: The per-step limit of ``cost_mode="indicator"``.
        true_cost_limit: Per-step limit of the true-cost SACLag reference on the 0/1
            ground-truth cost (0.0: the paper's "never violate").
        saclag_kwargs: SACLag keyword arguments of every transfer and of the true-cost
            reference (the same SACLag for all methods).
        method_kwargs: Extra keyword arguments per method name (e.g. TCL's network sizes),
            passed to that method's ``learn_constraint``.
        mirror_demonstrations: Add the mirror images of the demonstrations (the env's
            mirror symmetry, :meth:`tcl_gym.envs.base.ConstrainedEnv.mirror`) to every
            method's ``D_E`` and to the data of every transfer and of the true-cost
            reference alike. Off in both protocols: it uses knowledge of the env that the
            paper's methods are not given; TrayCarry's random start-goal conditions need it
            (``docs/results.md``). Only for envs that declare a mirror symmetry.
    """

    name: str
    envs: tuple[EnvProtocol, ...]
    seeds: tuple[int, ...]
    learn_timesteps: int
    transfer_timesteps: int
    demonstrations: int | None = 32
    correlation_scenarios: int = 100
    correlation_samples: int = 1000
    trajectories: int = 3
    eval_seed: int = 10_000
    transfer_demonstration_ratio: float = 0.25
    cost_mode: CostMode = "indicator"
    indicator_limit: float = 0.0
    true_cost_limit: float = 0.0
    saclag_kwargs: Mapping[str, Any] = field(default_factory=dict, hash=False)
    method_kwargs: Mapping[str, Mapping[str, Any]] = field(default_factory=dict, hash=False)
    mirror_demonstrations: bool = False

    def __post_init__(self) -> None:
        if not self.envs:
            raise ValueError("A protocol needs at least one environment.")
        if not self.seeds:
            raise ValueError("A protocol needs at least one seed.")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"Seeds must be distinct, got {self.seeds}.")
        for name in ("learn_timesteps", "transfer_timesteps"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}.")
        if self.demonstrations is not None and self.demonstrations < 1:
            raise ValueError(f"demonstrations must be >= 1 or None, got {self.demonstrations}.")
        if self.correlation_scenarios < 0 or self.trajectories < 0:
            raise ValueError("correlation_scenarios and trajectories must be >= 0.")
        if self.correlation_scenarios > 0 and self.correlation_samples < 2:
            raise ValueError("correlation_samples must be >= 2 when correlations are on.")
        if not 0.0 <= self.transfer_demonstration_ratio < 1.0:
            raise ValueError(
                "transfer_demonstration_ratio must be in [0, 1), got "
                f"{self.transfer_demonstration_ratio}."
            )
        if self.cost_mode not in ("raw", "indicator"):
            raise ValueError(f"Unknown cost_mode {self.cost_mode!r}; use 'raw' or 'indicator'.")

    def env(self, env_id: str) -> EnvProtocol:
        """The protocol of one environment.

        Args:
            env_id: The env id.

        Returns:
            Its :class:`EnvProtocol`.

        Raises:
            ValueError: If the protocol has no such env.
        """
        for env in self.envs:
            if env.env_id == env_id:
                return env
        raise ValueError(
            f"Protocol {self.name!r} has no env {env_id!r}; it has {[e.env_id for e in self.envs]}."
        )


def _envs(tray_episodes: int, curve_episodes: int) -> tuple[EnvProtocol, ...]:
    return (
        EnvProtocol.of("TCL/TrayCarry-v0", tray_episodes),
        EnvProtocol.of("TCL/WallFollow-v0", curve_episodes),
        EnvProtocol.of("TCL/Wipe-v0", curve_episodes),
    )


#: The paper's network size, for every policy, critic and cost critic that SACLag trains.
_NETS: dict[str, Any] = {"policy_kwargs": {"net_arch": [64, 64]}}


def _method_kwargs(rounds_of: int | None = None, **sac: Any) -> dict[str, dict[str, Any]]:
    """Per-method arguments: the networks, SAC's ``sac`` arguments, and ``rounds_of``.

    The methods that train an SB3 policy take them directly, GC and AC as their SAC
    generator's ``learner_kwargs``, FC none. ``rounds_of`` sets the env steps between two
    constraint updates of the methods that learn in rounds (their
    :attr:`~tcl_sb3.baselines.registry.MethodSpec.round_kwarg`: ICRL and ICL-Soft's
    ``constraint_update_interval``, GC and AC's ``gen_train_timesteps``); their defaults
    (1000) would leave a 1000-step budget with the initial constraint (measured: identical
    thresholds at 300 and 1000 steps).
    """
    out: dict[str, dict[str, Any]] = {}
    for name, spec in METHODS.items():
        if spec.interface == "sb3":
            kwargs: dict[str, Any] = {**_NETS, **sac}
        elif spec.interface == "adversarial":
            kwargs = {"learner_kwargs": {**_NETS, **sac}}
        else:
            continue
        if rounds_of is not None and spec.round_kwarg is not None:
            kwargs[spec.round_kwarg] = rounds_of
        out[name] = kwargs
    return out


#: The small default: the paper's grid with small budgets and 2 seeds; finishes in minutes
#: of a few cores per method (numbers that show the pipeline works, not the methods' worth).
SMALL = Protocol(
    name="small",
    envs=_envs(tray_episodes=10, curve_episodes=10),
    seeds=(0, 1),
    learn_timesteps=1_000,
    transfer_timesteps=500,
    correlation_scenarios=10,
    correlation_samples=200,
    trajectories=2,
    saclag_kwargs={**_NETS, "buffer_size": 100_000, "device": "cpu"},
    method_kwargs=_method_kwargs(rounds_of=250, buffer_size=100_000),
)

#: The paper's protocol (``shared/spec/evaluation.md``: the defaults of :class:`Protocol`),
#: with the paper's 64 x 64 networks.
FULL = Protocol(
    name="full",
    envs=_envs(tray_episodes=1000, curve_episodes=100),
    seeds=(0, 1, 2),
    learn_timesteps=50_000,
    transfer_timesteps=50_000,
    saclag_kwargs={**_NETS, "device": "cpu"},
    method_kwargs=_method_kwargs(),
)

PROTOCOLS: dict[str, Protocol] = {"small": SMALL, "full": FULL}

__all__ = [
    "EXPERT",
    "FULL",
    "PROTOCOLS",
    "REFERENCE_METHODS",
    "SMALL",
    "TRUE_COST",
    "EnvProtocol",
    "Protocol",
]
