"""Every method of the comparison, declared once: TCL, the five baselines, the two references.

:data:`METHODS` maps a short name to a :class:`MethodSpec`: its label in tables, what it is
given, how it learns. The benchmark (:mod:`tcl_sb3.benchmark`: its protocols, jobs and
report) and ``tcl bench`` read these declarations; adding a method is one
:class:`MethodSpec` here beside its learner.

Every constraint learner is called through :meth:`MethodSpec.learn`, one signature::

    constraint = METHODS["gc"].learn(
        env,                       # str | gymnasium.Env: the demonstrations' env, or its id
        demonstrations=None,       # D_E, or None: the demonstrations shipped for env's id
        *,
        seed,                      # int | None: seed of the method (envs, nets, RL)
        total_timesteps,           # int >= 0: env steps of the method's own learning
        env_kwargs=None,           # Mapping | None: gym.make kwargs when env is an id
        **kwargs,                  # the learner's own keyword arguments
    )

* ``env``: an env id (e.g. ``"TCL/WallFollow-v0"``) or a Gymnasium env. With an id,
  ``env_kwargs`` configure it (the training scenario; the shipped demonstrations are those
  of the default one).
* ``demonstrations``: anything :func:`tcl_sb3.demonstrations.as_transitions` reads (a
  directory in imitation's format, a list of imitation ``Trajectory`` objects,
  ``Transitions``); ``None`` loads the ones shipped for the env's id.
* ``total_timesteps`` counts env steps: SAC steps of TCL, ICRL and ICL-Soft; generator
  steps of GC and AC (rounded down to whole rounds of ``gen_train_timesteps``, whose
  default here is ``min(1000, total_timesteps)``); FC takes no env step (it reads the
  demonstrations only; ``total_timesteps`` must be >= 0 and ``seed`` is unused).
* ``**kwargs``: the keyword arguments of the method's learner (:attr:`MethodSpec.learner`),
  e.g. ``policy_kwargs``, ``learning_starts``, ``verbose``.
* Returns the learned constraint, a :class:`~tcl_sb3.common.constraint.Constraint`: a
  :class:`~tcl_sb3.common.constraint.LearnedConstraint` (every learner but FC) or a
  :class:`~tcl_sb3.common.feature_constraint.FeatureConstraint` (FC), which
  :func:`tcl_sb3.transfer.transfer` takes and :func:`tcl_sb3.transfer.load_constraint`
  reads back from its file.

Worker processes import a learner's entry point by its path, :attr:`MethodSpec.entry_point`
(``"tcl_sb3.baselines.registry:METHODS.gc.learn"``). Importing this module is light: each
learner is imported by its path when it learns (GC and AC need the optional dependency
imitation, ``pip install --no-deps imitation==1.0.1``, and raise ``ImportError`` saying so
without it).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from tcl_sb3.common.constraint import Constraint

#: How :meth:`MethodSpec.learn` calls a method's learner:
#:
#: * ``"sb3"``: an SB3 algorithm, ``learner("MlpPolicy", env, demonstrations=D_E, seed=seed,
#:   **kwargs).learn(total_timesteps).constraint`` (TCL, ICL-Soft, ICRL);
#: * ``"adversarial"``: an adversarial trainer that makes its env from the id,
#:   ``learner(env, D_E, env_kwargs=..., seed=seed, **kwargs)``, learning in whole generator
#:   rounds of ``gen_train_timesteps`` env steps (GC, AC);
#: * ``"offline"``: a function of the demonstrations, ``learner(env, D_E, **kwargs)``, that
#:   takes no env step (FC);
#: * ``"reference"``: no learner; a reference row the benchmark runs itself.
Interface = Literal["sb3", "adversarial", "offline", "reference"]
INTERFACES: tuple[Interface, ...] = ("sb3", "adversarial", "offline", "reference")

#: The scripted expert that recorded the demonstrations, evaluated unchanged (a reference).
EXPERT = "expert"
#: SACLag trained on the env's ground-truth cost: the upper bound of transfer (a reference).
TRUE_COST = "saclag_true_cost"


@dataclass(frozen=True)
class MethodSpec:
    """One method of the comparison (see the module docstring).

    Attributes:
        name: Short name, used in result file names and ``tcl bench --methods`` (letters,
            digits, ``_``, ``.``, ``-``).
        label: The method's name in tables and figures.
        interface: How :meth:`learn` calls the learner (:data:`Interface`).
        learner: ``"module:attribute"`` of the learner (class or function), imported when
            it learns; ``None`` for a reference.
        uses_task_reward: Whether the method is given the env's reward, the ground-truth
            task reward (as in the paper: GC, AC, ICL-Soft and ICRL are; TCL learns its
            task reward in ``R_p`` and FC needs none).
        needs_imitation: Whether the learner needs the optional dependency imitation.
        inputs: What the method is given, in words (for docs and listings).
        doc: The method in one sentence, with its reference.
        round_kwarg: The learner's argument for the env steps of one round of policy
            learning between two constraint updates, for the methods that learn in rounds
            (``None``: TCL, which updates its reward every step, FC and the references). A
            protocol with a small budget sets it, so that the constraint is updated within
            the budget.
    """

    name: str
    label: str
    interface: Interface
    learner: str | None
    uses_task_reward: bool
    needs_imitation: bool
    inputs: str
    doc: str
    round_kwarg: str | None = None

    def __post_init__(self) -> None:
        if self.interface not in INTERFACES:
            raise ValueError(
                f"Method {self.name!r}: unknown interface {self.interface!r}; choose from "
                f"{INTERFACES}."
            )
        if (self.learner is None) != (self.interface == "reference") or (
            self.learner is not None and ":" not in self.learner
        ):
            raise ValueError(
                f"Method {self.name!r}: a reference has no learner, and every other method "
                f"names one as 'module:attribute', got {self.learner!r}."
            )

    @property
    def is_reference(self) -> bool:
        """Whether this is a reference row (no constraint is learned)."""
        return self.interface == "reference"

    @property
    def entry_point(self) -> str:
        """``"module:attribute"`` of :meth:`learn`, for worker processes.

        Raises:
            ValueError: For a reference, or a method that is not in :data:`METHODS`.
        """
        if self.is_reference or METHODS.get(self.name) is not self:
            raise ValueError(
                f"Method {self.name!r} has no entry point here: only the constraint learners "
                f"of {__name__}.METHODS do; give a registry a module-level function instead."
            )
        return f"{__name__}:METHODS.{self.name}.learn"

    def learn(
        self,
        env: Any,
        demonstrations: Any = None,
        *,
        seed: int | None,
        total_timesteps: int,
        env_kwargs: Mapping[str, Any] | None = None,
        **kwargs: Any,
    ) -> Constraint:
        """Learn a constraint with this method (see the module docstring).

        Args:
            env: The env or its id.
            demonstrations: ``D_E`` (``None``: the ones shipped for the env's id).
            seed: Seed of the method (unused by FC).
            total_timesteps: Env steps of the method's own learning (FC: none, >= 0).
            env_kwargs: ``gym.make`` kwargs when ``env`` is an id.
            **kwargs: The learner's keyword arguments.

        Returns:
            The learned constraint.

        Raises:
            ValueError: For a reference, or a budget that is not an integer (>= 1 for the
                methods that take env steps).
        """
        if self.learner is None:
            raise ValueError(
                f"{self.name!r} is a reference of the benchmark and learns no constraint; "
                f"the learners are {[n for n, s in METHODS.items() if not s.is_reference]}."
            )
        if isinstance(total_timesteps, bool) or int(total_timesteps) != total_timesteps:
            raise ValueError(f"`total_timesteps` must be an integer, got {total_timesteps!r}.")
        if total_timesteps < 0:
            raise ValueError(f"`total_timesteps` must be >= 0, got {total_timesteps}.")
        budget = int(total_timesteps)
        if budget < 1 and self.interface != "offline":
            raise ValueError(f"{self.label} learns by interacting: `total_timesteps` must be >= 1.")
        module, _, attribute = self.learner.partition(":")
        learner = getattr(importlib.import_module(module), attribute)
        if self.interface == "offline":  # reads the demonstrations only
            from tcl_sb3.baselines.common.demonstrations import make_env

            env_obj = make_env(env, dict(env_kwargs or {}))
            try:
                constraint: Constraint = learner(env_obj, demonstrations, **kwargs)
            finally:
                if isinstance(env, str):
                    env_obj.close()
            return constraint
        if self.interface == "adversarial":
            kwargs.setdefault("gen_train_timesteps", min(1000, budget))
            model = learner(env, demonstrations, env_kwargs=env_kwargs, seed=seed, **kwargs)
        else:
            model = learner(
                "MlpPolicy",
                _sb3_env(env, env_kwargs),
                demonstrations=demonstrations,
                seed=seed,
                **kwargs,
            )
        return model.learn(budget).constraint


def _sb3_env(env: Any, env_kwargs: Mapping[str, Any] | None) -> Any:
    """What an SB3 algorithm takes: the id itself without kwargs, else the made env."""
    if isinstance(env, str) and not env_kwargs:
        return env
    from tcl_sb3.baselines.common.demonstrations import make_env

    return make_env(env, dict(env_kwargs or {}))


def _adversarial(name: str, label: str, learner: str, doc: str) -> MethodSpec:
    """An adversarial trainer of imitation's (GC, AC): rounds of ``gen_train_timesteps``."""
    return MethodSpec(
        name=name,
        label=label,
        interface="adversarial",
        learner=learner,
        uses_task_reward=True,
        needs_imitation=True,
        inputs="D_E, and env steps with the task reward",
        doc=doc,
        round_kwarg="gen_train_timesteps",
    )


def _learned_cost(name: str, label: str, learner: str, doc: str) -> MethodSpec:
    """A SACLag on a learned cost (ICL-Soft, ICRL): rounds of ``constraint_update_interval``."""
    return MethodSpec(
        name=name,
        label=label,
        interface="sb3",
        learner=learner,
        uses_task_reward=True,
        needs_imitation=False,
        inputs="D_E, and env steps with the task reward (SACLag on the learned cost)",
        doc=doc,
        round_kwarg="constraint_update_interval",
    )


def _reference(
    name: str, label: str, *, uses_task_reward: bool, inputs: str, doc: str
) -> MethodSpec:
    """A reference row that the benchmark runs itself (no learner)."""
    return MethodSpec(
        name=name,
        label=label,
        interface="reference",
        learner=None,
        uses_task_reward=uses_task_reward,
        needs_imitation=False,
        inputs=inputs,
        doc=doc,
    )


#: Every method, in the order of the paper's tables: the five baselines, TCL, the references.
METHODS: dict[str, MethodSpec] = {
    spec.name: spec
    for spec in (
        _adversarial(
            "gc",
            "GC",
            "tcl_sb3.baselines.gail_constraint:GAILConstraint",
            "GAIL-Constraint (Ho and Ermon 2016; Malik et al. 2021): c = -log D.",
        ),
        _adversarial(
            "ac",
            "AC",
            "tcl_sb3.baselines.airl_constraint:AIRLConstraint",
            "AIRL-Constraint (Fu et al. 2018): c = -g_theta, AIRL's reward term.",
        ),
        _learned_cost(
            "icl_soft",
            "ICL-Soft",
            "tcl_sb3.baselines.icl_soft:ICLSoft",
            "ICL-Soft (Gaurav et al. 2023): a soft constraint c in (0, 1) under a budget.",
        ),
        MethodSpec(
            name="fc",
            label="FC",
            interface="offline",
            learner="tcl_sb3.baselines.feature_constraint:learn_feature_constraint",
            uses_task_reward=False,
            needs_imitation=False,
            inputs="D_E and the env's constraint_feature_indices, the features the true "
            "constraint is defined on (no env step)",
            doc="Feature-Constraint, CBN-IRL's (Park et al. 2020): the demonstrated ranges.",
        ),
        _learned_cost(
            "icrl",
            "ICRL",
            "tcl_sb3.baselines.icrl:ICRL",
            "ICRL (Malik et al. 2021): c = 1 - zeta_theta, the learned feasibility.",
        ),
        MethodSpec(
            name="tcl",
            label="TCL",
            interface="sb3",
            learner="tcl_sb3.tcl:TCL",
            uses_task_reward=False,
            needs_imitation=False,
            inputs="D_E, the task features spanning R_p, and env steps without the task reward "
            "(r_c reads every other observation component)",
            doc="TCL, the paper's method: c = r_p - r, the residual of r = r_p + r_c.",
        ),
        _reference(
            EXPERT,
            "Demonstration expert (reference)",
            uses_task_reward=False,
            inputs="the policy that recorded D_E, evaluated unchanged",
            doc="The demonstration expert in each test scenario (no constraint learned).",
        ),
        _reference(
            TRUE_COST,
            "SACLag on true cost (reference)",
            uses_task_reward=True,
            inputs="env steps with the task reward and the env's ground-truth cost",
            doc="SACLag on the true cost in each test scenario: the upper bound of transfer.",
        ),
    )
}

__all__ = ["EXPERT", "INTERFACES", "METHODS", "TRUE_COST", "Interface", "MethodSpec"]
