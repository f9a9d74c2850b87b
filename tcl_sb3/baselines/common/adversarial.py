"""The adversarial baselines' shared loop: imitation's GAIL/AIRL trainer with an SB3 SAC.

GC and AC compose, as imitation does, an adversarial trainer (imitation's, lightly
specialised in :mod:`.imitation_trainers`) and an SB3 learner (the generator, SAC by
default). This module does not import imitation at import time: it is an optional
dependency, installed with ``pip install --no-deps imitation==1.0.1``, and
:func:`require_imitation` raises an error that says so when it is missing.

One round of :meth:`AdversarialConstraintLearner.learn` is imitation's: ``train_gen``
(``gen_train_timesteps`` env steps of the generator on ``r + learned``, the env's reward
being the ground-truth task reward GC and AC are given) then ``constraint_gradient_steps``
discriminator steps (``train_disc``: binary cross-entropy between ``constraint_batch_size``
demonstration and generator transitions).
"""

from __future__ import annotations

import copy
import math
import os
import tempfile
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, TypeVar

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

import tcl_gym  # noqa: F401  (registers the TCL/ env ids)
from tcl_sb3.baselines.common.demonstrations import (
    DemonstrationArrays,
    demonstration_arrays,
)
from tcl_sb3.common.checks import (
    check_choice,
    check_int_sequence,
    check_optional_positive_ints,
    check_positive,
    check_positive_ints,
)
from tcl_sb3.common.constraint import LearnedConstraint
from tcl_sb3.common.envs import env_id_of
from tcl_sb3.common.io import write_sb3_atomic
from tcl_sb3.common.reward_nets import ACTIVATIONS, NET_INPUTS, MlpRewardNet, NetInputs, RewardNet
from tcl_sb3.demonstrations import Demonstrations, resolve_demonstrations

SelfAdversarial = TypeVar("SelfAdversarial", bound="AdversarialConstraintLearner")

ConstraintInputs = NetInputs
CONSTRAINT_INPUTS: tuple[ConstraintInputs, ...] = NET_INPUTS

#: How to install the optional dependency.
IMITATION_INSTALL = "pip install --no-deps imitation==1.0.1"


def require_imitation(method: str) -> None:
    """Import imitation's adversarial trainers, or raise an ``ImportError`` saying how to install.

    Args:
        method: The method that needs them, for the message.

    Raises:
        ImportError: If imitation (or a module it needs) is missing.
    """
    try:
        import imitation.algorithms.adversarial.airl
        import imitation.algorithms.adversarial.gail  # noqa: F401
    except ImportError as error:
        raise ImportError(
            f"{method} uses imitation's GAIL/AIRL trainers, and importing them failed "
            f"({error}). Install the optional dependency with `{IMITATION_INSTALL}` "
            "(imitation pins gymnasium 0.29, hence --no-deps) and what it needs but does "
            "not declare with `pip install 'tcl-rl[imitation]'`."
        ) from error


class AdversarialConstraintLearner:
    """Base of GC and AC: a constraint from an adversarial IRL trainer given the task reward.

    The learned net, :attr:`constraint_net` (an
    :class:`~tcl_sb3.common.reward_nets.MlpRewardNet`), is the learned term the generator
    adds to the task reward (GC's discriminator logit, AC's reward ``g_theta``); its
    arguments are named ``constraint_*`` as ICRL's and ICL-Soft's constraint net. Subclasses
    say which imitation trainer (:meth:`_make_trainer`) and how the constraint reads the
    net (:meth:`_constraint_terms`).

    Args:
        env: The env of the demonstrations (an id, a Gymnasium env, or a ``VecEnv``); its
            reward is the ground-truth task reward the method is given.
        demonstrations: ``D_E`` (``None``: the ones shipped for the env's id).
        env_kwargs: Constructor arguments when ``env`` is an id.
        n_envs: Parallel envs when ``env`` is an id.
        constraint_inputs: ``"state_action"`` (the constraint net reads ``(s', a)``) or
            ``"state"`` (``s'`` only); ``None``: the method's
            :attr:`default_constraint_inputs`.
        constraint_obs_indices: The observation components the constraint net reads
            (``None``: all).
        constraint_net_arch: Hidden layers of the constraint net.
        constraint_activation: Its activation (a name of
            :data:`tcl_sb3.common.reward_nets.ACTIVATIONS`).
        constraint_lr: Adam learning rate of the discriminator (the constraint net, and
            AC's shaping potential).
        constraint_batch_size: Demonstration (and as many generator) transitions per
            discriminator step (imitation's ``demo_batch_size``).
        constraint_gradient_steps: Discriminator steps after each generator phase
            (imitation's ``n_disc_updates_per_round``).
        gen_train_timesteps: Env steps of the generator per round.
        gen_replay_buffer_capacity: Generator transitions the discriminator samples from
            (``None``: ``gen_train_timesteps``, the last round's).
        gen_algo: The generator, an SB3 algorithm on the same env (``None``: SAC).
        learner_kwargs: Keyword arguments of the default SAC generator (e.g.
            ``policy_kwargs``, ``learning_starts``, ``batch_size``, ``buffer_size``).
        log_dir: Folder of imitation's logger (``None``: a temporary folder).
        allow_variable_horizon: imitation's flag: accept episodes of different lengths.
        seed: Seed of the envs, the generator and the constraint net.
        verbose: 0 silent, 1 logs to stdout.
        device: PyTorch device of the default generator and the constraint net.

    Raises:
        ImportError: If imitation is not installed (with the command that installs it).
        ValueError: On an invalid hyperparameter, or no demonstrations (and none shipped).
    """

    #: The method's name, for messages and descriptions.
    method_name: ClassVar[str] = "adversarial"
    #: The constraint net's inputs by default (each method's own).
    default_constraint_inputs: ClassVar[ConstraintInputs] = "state_action"
    # imitation's debugging flag (the generator trained on the env's reward alone, which
    # checks the RL part): not an argument; a debugging subclass sets it (as the tests do)
    _debug_use_ground_truth: ClassVar[bool] = False

    def __init__(
        self,
        env: Any,
        demonstrations: Demonstrations | None = None,
        *,
        env_kwargs: Mapping[str, Any] | None = None,
        n_envs: int = 1,
        constraint_inputs: ConstraintInputs | None = None,
        constraint_obs_indices: Sequence[int] | None = None,
        constraint_net_arch: Sequence[int] = (64, 64),
        constraint_activation: str = "relu",
        constraint_lr: float = 3e-4,
        constraint_batch_size: int = 256,
        constraint_gradient_steps: int = 2,
        gen_train_timesteps: int = 1000,
        gen_replay_buffer_capacity: int | None = None,
        gen_algo: BaseAlgorithm | None = None,
        learner_kwargs: Mapping[str, Any] | None = None,
        log_dir: str | os.PathLike[str] | None = None,
        allow_variable_horizon: bool = False,
        seed: int | None = None,
        verbose: int = 0,
        device: th.device | str = "auto",
    ) -> None:
        require_imitation(self.method_name)
        from tcl_sb3.baselines.common import imitation_trainers

        constraint_inputs = (
            self.default_constraint_inputs if constraint_inputs is None else constraint_inputs
        )
        check_choice("constraint_inputs", constraint_inputs, CONSTRAINT_INPUTS)
        check_choice("constraint_activation", constraint_activation, sorted(ACTIVATIONS))
        check_positive_ints(
            n_envs=n_envs,
            constraint_batch_size=constraint_batch_size,
            constraint_gradient_steps=constraint_gradient_steps,
            gen_train_timesteps=gen_train_timesteps,
        )
        check_optional_positive_ints(gen_replay_buffer_capacity=gen_replay_buffer_capacity)
        check_positive(constraint_lr=constraint_lr)
        if constraint_obs_indices is not None:
            constraint_obs_indices = check_int_sequence(
                "constraint_obs_indices", constraint_obs_indices, minimum=0
            )
        constraint_net_arch = check_int_sequence(
            "constraint_net_arch", constraint_net_arch, minimum=1
        )
        if gen_algo is not None and learner_kwargs:
            raise ValueError(
                "`learner_kwargs` configure the default generator; pass one or the other."
            )

        self.env_id = env_id_of(env)
        self.venv = self._make_venv(env, env_kwargs, n_envs, seed)
        observation_space, action_space = self.venv.observation_space, self.venv.action_space
        self.demos: DemonstrationArrays = demonstration_arrays(
            resolve_demonstrations(demonstrations, self.env_id, self.method_name),
            observation_space,
            action_space,
        )
        if constraint_batch_size > len(self.demos):
            raise ValueError(
                f"`constraint_batch_size` ({constraint_batch_size}) exceeds the {len(self.demos)} "
                "demonstrated transitions."
            )
        assert isinstance(observation_space, spaces.Box) and isinstance(action_space, spaces.Box)
        self.observation_space: spaces.Box = observation_space
        self.action_space: spaces.Box = action_space

        # The generator first: SB3 seeds torch, numpy and random, so the nets built next
        # (and imitation's data loader) are reproducible under the seed
        if gen_algo is None:
            gen_algo = SAC(
                "MlpPolicy",
                self.venv,
                seed=seed,
                verbose=verbose,
                device=device,
                **dict(learner_kwargs or {}),
            )
        elif seed is not None:
            set_random_seed(seed)
        self.gen_algo = gen_algo
        self.constraint_net = MlpRewardNet(
            int(observation_space.shape[0]),
            int(action_space.shape[0]),
            obs_indices=constraint_obs_indices,
            use_action=constraint_inputs == "state_action",
            hidden_sizes=constraint_net_arch,
            activation=constraint_activation,
        ).to(gen_algo.device)
        self.constraint_inputs: ConstraintInputs = constraint_inputs
        self.gen_train_timesteps = int(gen_train_timesteps)
        self.constraint_gradient_steps = int(constraint_gradient_steps)
        self.num_timesteps = 0
        self.seed = seed

        if log_dir is None:  # imitation's logger writes to a folder; keep it temporary
            self._log_tmp = tempfile.TemporaryDirectory(prefix="tcl-baseline-")
            log_dir = self._log_tmp.name
        self._imitation = imitation_trainers
        self.trainer = self._make_trainer(
            imitation_trainers.ProjectRewardNetAdapter(
                self.constraint_net, observation_space, action_space
            ),
            demonstrations=imitation_trainers.imitation_transitions(
                self.demos.obs, self.demos.acts, self.demos.next_obs, self.demos.dones
            ),
            demo_batch_size=constraint_batch_size,
            venv=self.venv,
            gen_algo=gen_algo,
            n_disc_updates_per_round=constraint_gradient_steps,
            gen_train_timesteps=gen_train_timesteps,
            gen_replay_buffer_capacity=gen_replay_buffer_capacity,
            disc_opt_kwargs={"lr": float(constraint_lr)},
            custom_logger=imitation_trainers.hierarchical_logger(str(log_dir), verbose),
            log_dir=str(log_dir),
            debug_use_ground_truth=self._debug_use_ground_truth,
            allow_variable_horizon=allow_variable_horizon,
        )

    @staticmethod
    def _make_venv(
        env: Any, env_kwargs: Mapping[str, Any] | None, n_envs: int, seed: int | None
    ) -> VecEnv:
        if isinstance(env, str):
            return make_vec_env(env, n_envs=n_envs, seed=seed, env_kwargs=dict(env_kwargs or {}))
        if env_kwargs or n_envs != 1:
            raise ValueError("`env_kwargs` and `n_envs` are only used with an env id.")
        if isinstance(env, VecEnv):
            return env
        if isinstance(env, gym.Env):
            # Monitor: the generator's episode statistics (as SB3 wraps a plain env)
            venv = DummyVecEnv([lambda: Monitor(env)])
            if seed is not None:
                venv.seed(seed)
            return venv
        raise ValueError(f"`env` must be an env id, a Gymnasium env or a VecEnv, got {env!r}.")

    def _make_trainer(self, reward_net: Any, **kwargs: Any) -> Any:
        """The imitation trainer (subclass)."""
        raise NotImplementedError

    def _constraint_terms(self, net: MlpRewardNet) -> dict[str, tuple[float, RewardNet]]:
        """The stored constraint's terms, from a snapshot of the learned net (subclass)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ training
    def learn(
        self: SelfAdversarial,
        total_timesteps: int,
        callback: Callable[[int], None] | None = None,
    ) -> SelfAdversarial:
        """Alternate generator and discriminator rounds for ``total_timesteps`` env steps.

        Runs ``total_timesteps // gen_train_timesteps`` rounds of imitation's
        ``train_gen`` then ``constraint_gradient_steps`` ``train_disc`` (imitation's
        ``AdversarialTrainer.train``, without its progress bar). May be called again to
        continue.

        Args:
            total_timesteps: Env steps of the generator (a multiple of
                ``gen_train_timesteps``; the remainder is not run).
            callback: Called with the round number after each round.

        Returns:
            This learner.

        Raises:
            ValueError: If ``total_timesteps`` is less than one round.
        """
        rounds = int(total_timesteps) // self.gen_train_timesteps
        if rounds < 1:
            raise ValueError(
                f"`total_timesteps` ({total_timesteps}) is less than one round of "
                f"`gen_train_timesteps` ({self.gen_train_timesteps}); lower the latter."
            )
        for round_index in range(rounds):
            self.trainer.train_gen(self.gen_train_timesteps)
            for _ in range(self.constraint_gradient_steps):
                with self._imitation.training_mode(self.trainer.reward_train):
                    self.trainer.train_disc()
            self.num_timesteps += self.gen_train_timesteps
            if callback is not None:
                callback(round_index)
            self.trainer.logger.dump(self.trainer._global_step)
        return self

    # ------------------------------------------------------------------ results
    @property
    def constraint(self) -> LearnedConstraint:
        """The learned constraint (a snapshot, on the CPU), with the paper's threshold.

        ``c = r - r_bar`` (what the learned reward adds beyond the task reward ``r``,
        negated) and ``xi = max_{(s,a) in D_E} c(s, a)`` (Sec. "Generalization of
        Learned Constraints").
        """
        net = copy.deepcopy(self.constraint_net).cpu().eval()
        constraint = LearnedConstraint(
            self._constraint_terms(net),
            threshold=0.0,
            action_low=self.action_space.low,
            action_high=self.action_space.high,
            description=(
                f"{self.method_name} constraint on {self.env_id or 'an env'} after "
                f"{self.num_timesteps} steps; threshold = max of c over the demonstrations"
            ),
        )
        costs = constraint.cost(self.demos.next_obs, self.demos.acts)
        xi = float(np.max(costs))
        if not math.isfinite(xi):
            raise ValueError(f"The learned cost is not finite on the demonstrations (max {xi}).")
        constraint.threshold = xi
        return constraint

    def save_generator(self, path: str | os.PathLike[str]) -> None:
        """Save the generator (an SB3 ``save``, written atomically; its env is not saved)."""
        write_sb3_atomic(path, "zip", self.gen_algo.save)


__all__ = [
    "CONSTRAINT_INPUTS",
    "IMITATION_INSTALL",
    "AdversarialConstraintLearner",
    "ConstraintInputs",
    "require_imitation",
]
