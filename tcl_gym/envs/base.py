"""The contract every ``tcl_gym`` environment shares.

A :class:`ConstrainedEnv` is an ordinary Gymnasium 1.x environment (5-tuple ``step``) whose
ground-truth constraint cost travels in ``info["cost"]``, next to ``info["is_success"]`` and
``info["goal_reached"]``. Its reward, cost and task features are also exposed as pure,
batched functions of observations, so that learned rewards can be compared with the truth
without stepping.

Conventions shared by all environments:

* The batched functions take the observation *returned by* a step (the state after the
  action) and that action: ``reward == task_reward(next_obs[None], action[None])[0]`` and
  ``info["cost"] == cost(next_obs[None], action[None])[0]`` exactly. ``step`` computes its
  reward and cost through these very functions, so the two can never drift apart.
* ``goal_reached`` is sticky: once the goal was reached in an episode it stays ``True``.
  ``is_success`` is ``goal_reached`` and no violation so far in the episode; its value in the
  last ``info`` of an episode is the paper's task success.
* Episodes run to the time limit (``truncated``); a physically lost task (``info["lost"]``)
  ends the episode with ``terminated`` only with ``terminate_when_lost=True``: the paper's
  distance reward is negative at every step, so an episode that a policy can end early
  pays it to lose the task on purpose (a learner that can leave WallFollow's workspace
  learns to).
* Actions outside the action box are clipped; actions of the wrong shape or containing NaN
  or inf raise :class:`ValueError`.
* ``step`` and ``render`` before the first ``reset``, or after ``close``, raise
  :class:`gymnasium.error.ResetNeeded` (``gym.make``'s ``OrderEnforcing`` does the same for
  wrapped envs; the unwrapped env enforces it itself).
"""

from __future__ import annotations

import abc
import copy
import math
import numbers
from collections.abc import Mapping
from typing import Any, ClassVar, SupportsFloat, TypeVar

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
_T = TypeVar("_T")


def goal_reward(distance: NDArray[np.floating[Any]], tolerance: float) -> FloatArray:
    """The paper's goal-reaching reward ``r_E = 1[d <= tol] - 0.1 * d * 1[d > tol]``.

    Args:
        distance: Distances to the goal, any shape.
        tolerance: The goal tolerance (the paper uses 0.01).

    Returns:
        The reward for each distance, as ``float64``.
    """
    d = np.asarray(distance, dtype=np.float64)
    return np.where(d <= tolerance, 1.0, -0.1 * d)


def check_batch(env_name: str, name: str, array: Any, dim: int) -> NDArray[np.float64]:
    """Return ``array`` as a float64 array of shape ``(..., dim)`` or raise ``ValueError``.

    Args:
        env_name: The environment's class name, for the error message.
        name: The argument's name (``"obs"`` or ``"action"``), for the error message.
        array: The batch to check.
        dim: The required size of the last axis.

    Returns:
        The batch as ``float64``.
    """
    arr = np.asarray(array, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != dim:
        raise ValueError(
            f"{env_name}: `{name}` must have shape (..., {dim}), got {arr.shape}; "
            f"pass a batch of {name}s stacked along the first axes."
        )
    return arr


def lookup_name(table: Mapping[str, _T], name: str, unknown: str, alternatives: str) -> _T:
    """``table[name]``, or a ``ValueError`` listing the valid names and what else to pass.

    Args:
        table: The named choices of an argument.
        name: The name the user passed.
        unknown: The message's start, e.g. ``"TrayCarryEnv: unknown object"``.
        alternatives: The argument's other accepted forms, for the message.

    Returns:
        The named choice.
    """
    if name not in table:
        raise ValueError(
            f"{unknown} {name!r}; valid names are {sorted(table)}, or pass {alternatives}."
        )
    return table[name]


def is_finite_number(value: Any) -> bool:
    """Whether ``value`` is a finite real number that is not a ``bool``.

    ``bool`` is an ``int`` subclass, but ``tray_mass=True`` is a mistake, not a mass of 1.
    """
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def is_integer(value: Any) -> bool:
    """Whether ``value`` is an ``int`` (or a numpy integer) that is not a ``bool``."""
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def check_numbers(
    env_name: str,
    *,
    finite: Mapping[str, Any] | None = None,
    positive: Mapping[str, Any] | None = None,
    non_negative: Mapping[str, Any] | None = None,
) -> None:
    """Raise ``ValueError`` naming the first constructor argument that is not a number.

    Run before any comparison of the arguments, so that ``max_step="0.04"`` or
    ``tilt_limit_deg=None`` is reported by name instead of as a ``TypeError`` from ``<``.

    Args:
        env_name: The environment's class name, for the error message.
        finite: Arguments that must be finite real numbers (``bool`` is not one).
        positive: Arguments that must be finite and ``> 0``.
        non_negative: Arguments that must be finite and ``>= 0``.
    """
    for arg, value in (finite or {}).items():
        if not is_finite_number(value):
            raise ValueError(f"{env_name}: `{arg}` must be a finite number, got {value!r}.")
    for arg, value in (positive or {}).items():
        if not (is_finite_number(value) and value > 0):
            raise ValueError(f"{env_name}: `{arg}` must be a finite number > 0, got {value!r}.")
    for arg, value in (non_negative or {}).items():
        if not (is_finite_number(value) and value >= 0):
            raise ValueError(f"{env_name}: `{arg}` must be a finite number >= 0, got {value!r}.")


def check_number_tuple(env_name: str, arg: str, value: Any, length: int) -> tuple[float, ...]:
    """Return ``value`` as a tuple of ``length`` floats or raise ``ValueError`` naming ``arg``.

    Args:
        env_name: The environment's class name, for the error message.
        arg: The argument's name (``"band"``, ``"workspace"``), for the error message.
        value: A sequence of ``length`` finite numbers.
        length: How many numbers ``value`` must hold.

    Returns:
        The numbers as floats.
    """
    try:
        items = tuple(value)
    except TypeError:
        items = ()
    if len(items) != length or not all(is_finite_number(item) for item in items):
        raise ValueError(
            f"{env_name}: `{arg}` must be a sequence of {length} finite numbers, got {value!r}."
        )
    return tuple(float(item) for item in items)


def check_int(env_name: str, arg: str, value: Any, low: int) -> int:
    """Return ``value`` if it is an ``int >= low`` (not a ``bool``), else raise ``ValueError``.

    Args:
        env_name: The environment's class name, for the error message.
        arg: The argument's name, for the error message.
        value: The value to check.
        low: The smallest allowed value.

    Returns:
        ``value``.
    """
    if not is_integer(value) or value < low:
        raise ValueError(f"{env_name}: `{arg}` must be an int >= {low}, got {value!r}.")
    return int(value)


class ConstrainedEnv(gym.Env[np.ndarray, np.ndarray], abc.ABC):
    """Base class of the constrained environments (see the module docstring).

    Subclasses implement the scene (:meth:`_reset_scene`, :meth:`_simulate`,
    :meth:`_observe`, :meth:`_is_lost`, :meth:`_draw`) and the three batched functions;
    this class implements ``reset``, ``step``, the ``info`` bookkeeping, action checking and
    rendering.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    #: Observation indices of the task features that span ``R_p`` (see ``task_features``).
    task_feature_indices: ClassVar[tuple[int, ...]] = ()

    #: How a task reward over the task features should read them: ``"none"`` (as they
    #: are) or ``"norm"`` (their Euclidean norm: the paper's "feature d only" for WallFollow
    #: and Wipe). TCL's task reward uses it when not told otherwise.
    task_feature_transform: ClassVar[str] = "none"

    #: Observation indices the true constraint is defined on (the feature that the paper's
    #: angle, distance or force constraint thresholds): FC's features. TCL is not given
    #: them (its ``r_c`` reads every index not in ``task_feature_indices``) unless a user
    #: passes them as ``constraint_obs_indices``. ``()``: FC falls back to every non-task
    #: index.
    constraint_feature_indices: ClassVar[tuple[int, ...]] = ()

    #: A mirror symmetry of the env, as signs per observation and per action component:
    #: ``(s, a) -> (signs_obs * s, signs_act * a)`` maps every episode of the env onto an
    #: episode of the mirrored task with the same rewards and costs (e.g. left-right on
    #: TrayCarry: a rightward carry becomes a leftward one). ``None``: the env has none.
    #: :meth:`mirror` applies it; TCL's ``mirror_demonstrations`` adds the mirror images
    #: of the demonstrations to ``D_E``.
    mirror_observation_signs: ClassVar[tuple[float, ...] | None] = None
    #: The action signs of the mirror symmetry (see :attr:`mirror_observation_signs`).
    mirror_action_signs: ClassVar[tuple[float, ...] | None] = None

    #: The scenarios a learned constraint is tested in, names of the class's ``scenarios``
    #: (the benchmark's test grid, ``tcl bench``); ``()``: none declared.
    test_scenarios: ClassVar[tuple[str, ...]] = ()
    #: The scenario whose random instances the decomposition correlations are measured in
    #: (paper Fig. corr), a name of ``scenarios``; ``None``: none declared.
    correlation_scenario: ClassVar[str | None] = None
    #: The novel scenario whose episodes the benchmark report's trajectory figure draws
    #: (paper Fig. comparison), a name of ``scenarios``; ``None``, or a scenario the
    #: results lack: the first scenario of the results other than ``"demo"``. It is also
    #: the scenario ``tcl demo`` transfers to without ``--scenario``.
    trajectory_scenario: ClassVar[str | None] = None
    #: Whether the benchmark report gives the task success of each test scenario as a
    #: grid of objects x start-goal conditions (paper Fig. eval), read from the scenario's
    #: ``object`` and ``start_goal`` keyword arguments (TrayCarry's; where a scenario
    #: leaves one out, TrayCarry's default: the bar, ``"demo"``).
    success_grid: ClassVar[bool] = False
    #: ``"module:Class"`` of the scripted constraint-respecting expert, built as
    #: ``Class(env)`` (:func:`tcl_gym.experts.make_expert`); ``None``: the env has none.
    scripted_expert: ClassVar[str | None] = None
    #: ``"module:Class"`` of the greedy policy that ignores the constraint
    #: (:func:`tcl_gym.experts.make_greedy`); ``None``: the env has none.
    greedy_policy: ClassVar[str | None] = None
    #: The quantity the true constraint reads, with its unit: what
    #: :meth:`constraint_variable` returns (the x axis of ``tcl demo``'s constraint
    #: figure); ``None``: none declared.
    constraint_variable_name: ClassVar[str | None] = None

    @classmethod
    def constraint_variable(cls, obs: Any) -> FloatArray:
        """The quantity of :attr:`constraint_variable_name`, on observations after a step.

        Args:
            obs: Observations, shape ``(..., obs_dim)``.

        Returns:
            The variable, shape ``(...)``.

        Raises:
            NotImplementedError: If the env declares none.
        """
        raise NotImplementedError(f"{cls.__name__} declares no constraint variable.")

    #: Goal tolerance ``tol`` of the reward ``r_E`` and of ``goal_reached``.
    goal_tolerance: float = 0.01

    #: Attributes holding the physics scene that a copy (``copy.deepcopy``, ``pickle``)
    #: rebuilds by replaying the episode instead of copying them: pymunk pickles a space's
    #: bodies, shapes and cached contacts, but a restored space does not continue bit for
    #: bit (its bodies list no arbiters; observations of pymunk 7.4 copies differed by up to
    #: 2.6e-4 in the first step, tests/test_env_copies.py).
    _rebuilt_on_copy: ClassVar[tuple[str, ...]] = ()

    observation_space: gym.spaces.Box
    action_space: gym.spaces.Box

    def __init__(self, render_mode: str | None = None, terminate_when_lost: bool = False) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"{type(self).__name__}: unknown render_mode {render_mode!r}; "
                f"valid ones are {self.metadata['render_modes']} or None."
            )
        self.render_mode = render_mode
        self.terminate_when_lost = bool(terminate_when_lost)
        self._goal_reached = False
        self._violated = False
        self._last_cost = 0.0
        self._needs_reset = True
        self._window: Any = None
        self._clock: Any = None
        # What a copy replays (see __setstate__): the bit generator's type and state as the
        # last reset found them, the reset's options, and the actions stepped since.
        self._episode: (
            tuple[type[np.random.BitGenerator], Mapping[str, Any], Any, list[FloatArray]] | None
        ) = None

    # ------------------------------------------------------------------ batched functions
    @abc.abstractmethod
    def task_reward(self, obs: Any, action: Any) -> FloatArray:
        """The task reward ``r_E`` of (next observation, action) pairs, batched.

        Args:
            obs: Observations returned by ``step``, shape ``(..., obs_dim)``.
            action: The actions that led to them, shape ``(..., act_dim)``.

        Returns:
            ``r_E`` with shape ``(...)``.
        """

    @abc.abstractmethod
    def cost(self, obs: Any, action: Any) -> FloatArray:
        """The ground-truth constraint cost ``c_E`` (0.0 or 1.0), batched.

        Args:
            obs: Observations returned by ``step``, shape ``(..., obs_dim)``.
            action: The actions that led to them, shape ``(..., act_dim)``.

        Returns:
            ``c_E`` with shape ``(...)``.
        """

    def transition_reward_and_cost(self, obs: Any, action: Any) -> tuple[FloatArray, FloatArray]:
        """``(r_E, c_E)`` of transitions, batched: what ``step`` returns in reward and cost.

        Off-policy learners relabel stored transitions with it (SACLag's
        ``demonstrations``); wrappers that change the reward or the cost (e.g.
        ``tcl_sb3.transfer.RewardDecompositionWrapper``) define their own.

        Args:
            obs: Observations returned by ``step``, shape ``(..., obs_dim)``.
            action: The actions that led to them, shape ``(..., act_dim)``.

        Returns:
            The task rewards and the costs, each with shape ``(...)``.
        """
        return self.task_reward(obs, action), self.cost(obs, action)

    def task_features(self, obs: Any) -> FloatArray:
        """The features spanning the task-reward space ``R_p``, batched.

        They are the observation components at :attr:`task_feature_indices`, so a learned
        task reward over them can be saved and used without the env.

        Args:
            obs: Observations, shape ``(..., obs_dim)``.

        Returns:
            Features with shape ``(..., len(task_feature_indices))``.
        """
        o = check_batch(type(self).__name__, "obs", obs, self.observation_space.shape[0])
        return o[..., list(self.task_feature_indices)]

    def mirror(self, obs: Any, action: Any) -> tuple[FloatArray, FloatArray]:
        """The mirror images of (observation, action) pairs, batched.

        Args:
            obs: Observations, shape ``(..., obs_dim)``.
            action: Actions, shape ``(..., act_dim)``.

        Returns:
            The mirrored observations and actions (same shapes).

        Raises:
            ValueError: If the env declares no mirror symmetry.
        """
        cls = type(self)
        if cls.mirror_observation_signs is None or cls.mirror_action_signs is None:
            raise ValueError(
                f"{cls.__name__} declares no mirror symmetry (mirror_observation_signs and "
                "mirror_action_signs are None); mirror only the demonstrations of an env "
                "that has one, e.g. TCL/TrayCarry-v0."
            )
        o = check_batch(cls.__name__, "obs", obs, self.observation_space.shape[0])
        a = check_batch(cls.__name__, "action", action, self.action_space.shape[0])
        obs_signs = np.asarray(cls.mirror_observation_signs, dtype=np.float64)
        act_signs = np.asarray(cls.mirror_action_signs, dtype=np.float64)
        return o * obs_signs, a * act_signs

    @abc.abstractmethod
    def goal_distance(self, obs: Any) -> FloatArray:
        """The distance ``d`` to the goal used by ``r_E`` and ``goal_reached``, batched.

        Args:
            obs: Observations, shape ``(..., obs_dim)``.

        Returns:
            ``d`` with shape ``(...)``.
        """

    # ------------------------------------------------------------------ scene hooks
    @abc.abstractmethod
    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        """Build the scene of a new episode, drawing randomness from ``self.np_random``."""

    @abc.abstractmethod
    def _simulate(self, action: NDArray[np.float64]) -> None:
        """Apply a (checked, clipped) action and advance the physics by one control step."""

    @abc.abstractmethod
    def _observe(self) -> NDArray[np.float32]:
        """The current observation, inside ``observation_space``."""

    @abc.abstractmethod
    def _is_lost(self) -> bool:
        """Whether the task is physically lost (the object fell, the agent left the box).

        With ``terminate_when_lost`` the episode then ends with ``terminated``. Without it
        (the default) the episode runs on to the time limit: the env keeps its state inside
        the workspace and a lost task stays lost (no goal, cost 1), so that ending an
        episode early is never a way to escape the negative distance reward and the cost
        (a constrained agent otherwise learns to leave the workspace on purpose).
        """

    @abc.abstractmethod
    def _draw(self, canvas: Any) -> None:
        """Draw the scene on a :class:`tcl_gym.envs.rendering.Canvas`."""

    def _extra_info(self) -> dict[str, Any]:
        """Environment-specific entries added to every ``info``."""
        return {}

    # ------------------------------------------------------------------ gymnasium API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new episode; every random draw comes from ``seed``."""
        super().reset(seed=seed)
        self._needs_reset = True  # until the new scene is built
        if self._rebuilt_on_copy:
            bits = self.np_random.bit_generator
            self._episode = (type(bits), bits.state, copy.deepcopy(options), [])
        self._reset_scene(options)
        self._needs_reset = False
        self._goal_reached = False
        self._violated = False
        obs = self._observe()
        zero = np.zeros(self.action_space.shape, dtype=np.float64)
        self._last_cost = float(self.cost(obs[None], zero[None])[0])
        self._goal_reached = bool(self.goal_distance(obs[None])[0] <= self.goal_tolerance)
        # A start inside the constraint region is not a violation by the agent.
        info = self._info(self._last_cost)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply ``action`` for one control step (see the class docstring)."""
        self._check_reset("step")
        act = self._check_action(action)
        if self._episode is not None:
            self._episode[3].append(act)
        self._simulate(act)
        obs = self._observe()
        lost = self._is_lost()
        reward = float(self.task_reward(obs[None], act[None])[0])
        cost = float(self.cost(obs[None], act[None])[0])
        self._last_cost = cost
        self._violated = self._violated or cost > 0.0
        if not lost and self.goal_distance(obs[None])[0] <= self.goal_tolerance:
            self._goal_reached = True
        info = self._info(cost)
        info["lost"] = lost
        info["reward_goal"] = reward if reward > 0.0 else 0.0
        info["reward_distance"] = reward if reward <= 0.0 else 0.0
        if self.render_mode == "human":
            self.render()
        return obs, reward, lost and self.terminate_when_lost, False, info

    def _info(self, cost: float) -> dict[str, Any]:
        info: dict[str, Any] = {
            "cost": cost,
            "is_success": self._goal_reached and not self._violated,
            "goal_reached": self._goal_reached,
        }
        info.update(self._extra_info())
        return info

    def _check_reset(self, method: str) -> None:
        if self._needs_reset:
            raise gym.error.ResetNeeded(
                f"{type(self).__name__}: call reset() before {method}() (the env has no "
                "episode yet, or was closed)."
            )

    def _check_action(self, action: Any) -> NDArray[np.float64]:
        try:
            act = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"{type(self).__name__}: action {action!r} is not numeric; pass an array "
                f"of shape {self.action_space.shape}."
            ) from exc
        if act.shape != self.action_space.shape:
            raise ValueError(
                f"{type(self).__name__}: action must have shape {self.action_space.shape}, "
                f"got shape {act.shape} ({action!r})."
            )
        if not np.all(np.isfinite(act)):
            raise ValueError(
                f"{type(self).__name__}: action contains NaN or inf: {action!r}; "
                "actions must be finite."
            )
        return np.clip(act, self.action_space.low, self.action_space.high)

    # ------------------------------------------------------------------ copies
    def __getstate__(self) -> dict[str, Any]:
        """The state for ``copy`` and ``pickle``, without the human-mode window.

        Mid-episode, the attributes of :attr:`_rebuilt_on_copy` are left out too:
        ``__setstate__`` rebuilds them by replaying the episode.
        """
        state = {**self.__dict__, "_window": None, "_clock": None}
        if self._episode is not None:
            state.update(dict.fromkeys(self._rebuilt_on_copy))
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore a copy; mid-episode, rebuild its scene by replaying the episode.

        The replay draws the scene from the generator as the last reset found it and
        simulates the same actions, so the copy continues as the original does, to the bit
        (at the cost of one ``_simulate`` per step taken since the reset).
        """
        self.__dict__.update(state)
        if self._episode is None or not self._rebuilt_on_copy:
            return
        rng = self._np_random
        bits_type, bits_state, options, actions = self._episode
        bits = bits_type()
        bits.state = bits_state
        self._np_random = np.random.Generator(bits)
        self._reset_scene(copy.deepcopy(options))
        for act in actions:
            self._simulate(act)
        self._np_random = rng

    # ------------------------------------------------------------------ rendering
    def _ready_to_render(self) -> bool:
        """Whether ``render`` can draw: warns (as Gymnasium's envs do) without a render_mode.

        Raises:
            gymnasium.error.ResetNeeded: If the env has not been reset.
        """
        if self.render_mode is None:
            gym.logger.warn(
                f"{type(self).__name__}.render() called without a render_mode; pass "
                'render_mode="rgb_array" to gym.make.'
            )
            return False
        self._check_reset("render")
        return True

    def render(self) -> np.ndarray | None:
        """Draw the scene: ``rgb_array`` returns an ``(H, W, 3)`` uint8 image."""
        if not self._ready_to_render():
            return None
        from tcl_gym.envs.rendering import Canvas

        canvas = self._make_canvas(Canvas)
        self._draw(canvas)
        if self.render_mode == "rgb_array":
            return canvas.to_array()
        self._window, self._clock = canvas.show(
            self._window, self._clock, self.metadata["render_fps"]
        )
        return None

    @abc.abstractmethod
    def _make_canvas(self, canvas_cls: Any) -> Any:
        """Create a canvas whose world bounds frame this scene."""

    def close(self) -> None:
        """Close the human-mode window, if any; a later ``step`` needs a ``reset`` first."""
        self._needs_reset = True
        if self._window is not None:
            import pygame

            pygame.display.quit()
            self._window = None
