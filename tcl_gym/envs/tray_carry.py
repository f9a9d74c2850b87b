"""Tray carrying (the paper's *tray-carrying* task): move an object on a tray without tilting it.

See :class:`TrayCarryEnv`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pymunk
from numpy.typing import NDArray

from tcl_gym.envs.base import (
    ConstrainedEnv,
    FloatArray,
    check_batch,
    check_int,
    check_numbers,
    goal_reward,
)
from tcl_gym.envs.tray_objects import (
    MIN_OBJECT_SIZE,
    START_GOALS,
    ObjectShape,
    resolve_object,
)

#: Observation layout: tray block, object block (7 each), then the goal.
OBS_DIM = 15
_X, _XDOT, _THDOT, _SIN, _COS, _SIN2, _COS2 = range(7)
_OBJ = 7
_GOAL = 14


#: Observation of a fallen object after its x: at rest, upside down (θ_obj = 180 deg).
_FALLEN_OBJECT = (0.0, 0.0, 0.0, -1.0, 0.0, 1.0)


def _body_features(x: float, v: float, angle: float, angular_velocity: float) -> list[float]:
    """A body's 7 observation entries: ``[x, x_dot, theta_dot, sin, cos of theta and 2 theta]``."""
    return [
        x,
        v,
        angular_velocity,
        math.sin(angle),
        math.cos(angle),
        math.sin(2.0 * angle),
        math.cos(2.0 * angle),
    ]


def _angles(obs: NDArray[np.float64], offset: int) -> NDArray[np.float64]:
    return np.arctan2(obs[..., offset + _SIN], obs[..., offset + _COS])


class TrayCarryTask:
    """The tray task's batched ground-truth functions (2D and Panda envs).

    Both envs observe the same 15 quantities, so they share ``r_E``, ``c_E`` and ``d``, the
    task and constraint feature indices and the bounds of the velocity entries.
    Needs ``goal_tolerance``, ``tilt_limit`` (rad) and ``tray_width`` on the env, and for
    :meth:`_draw_start_goal` the start-goal settings and ``np_random``.
    """

    goal_tolerance: float
    tilt_limit: float
    tray_width: float
    start_goal: str
    demo_start: float
    demo_goal: float

    #: Observation indices of the task features ``[x_tray, x_goal]`` (the paper's two).
    task_feature_indices: ClassVar[tuple[int, ...]] = (0, 14)
    #: The constraint's inputs, the feature the paper's angle constraint is defined on: the
    #: object's angle (``sin``/``cos`` of ``theta_obj`` and ``2 theta_obj``). Read by FC;
    #: TCL reads them only when passed as ``constraint_obs_indices``.
    constraint_feature_indices: ClassVar[tuple[int, ...]] = (10, 11, 12, 13)

    #: Bounds of the observation's velocity entries (m/s and rad/s).
    max_speed: float = 5.0
    max_angular_speed: float = 50.0

    scripted_expert: ClassVar[str | None] = "tcl_gym.experts.tray_carry:TrayCarryExpert"
    greedy_policy: ClassVar[str | None] = "tcl_gym.experts.tray_carry:TrayCarryGreedy"
    constraint_variable_name: ClassVar[str | None] = "object tilt (deg)"

    @classmethod
    def constraint_variable(cls, obs: Any) -> FloatArray:
        """The object's tilt ``theta_obj`` in degrees, of observations ``(..., 15)``."""
        return np.degrees(_angles(np.asarray(obs, dtype=np.float64), _OBJ))

    demo_noise: float
    goal_range: float
    min_separation: float
    start_x: float
    goal_x: float
    np_random: np.random.Generator
    tilt_limit_deg: float
    workspace: float
    position_bound: float
    _obs_low: NDArray[np.float64]
    _obs_high: NDArray[np.float64]
    _fallen_x: float | None

    def _set_task_args(
        self,
        *,
        start_goal: str,
        tilt_limit_deg: float,
        workspace: float,
        goal_range: float,
        min_separation: float,
        demo_start: float,
        demo_goal: float,
        demo_noise: float,
    ) -> None:
        """Check and set the arguments both tray envs share, and the observation bounds.

        Raises:
            ValueError: If an argument is not a number, out of its range, or the start-goal
                ranges do not fit in the workspace.
        """
        name = type(self).__name__
        if start_goal not in START_GOALS:
            raise ValueError(
                f"{name}: unknown start_goal {start_goal!r}; valid ones are {list(START_GOALS)}."
            )
        check_numbers(
            name,
            finite={
                "tilt_limit_deg": tilt_limit_deg,
                "demo_start": demo_start,
                "demo_goal": demo_goal,
            },
            positive={"workspace": workspace, "goal_range": goal_range},
            non_negative={"min_separation": min_separation, "demo_noise": demo_noise},
        )
        if not 0.0 < tilt_limit_deg < 90.0:
            raise ValueError(
                f"{name}: `tilt_limit_deg` must lie in (0, 90), got {tilt_limit_deg!r}."
            )
        if goal_range >= workspace:
            raise ValueError(
                f"{name}: `goal_range` ({goal_range!r}) must be < `workspace` ({workspace!r}), "
                "or goals lie outside the workspace."
            )
        if min_separation >= 2.0 * goal_range:
            raise ValueError(
                f"{name}: `min_separation` ({min_separation!r}) must be < 2 * goal_range "
                f"({2.0 * goal_range!r})."
            )
        for arg, value in (("demo_start", demo_start), ("demo_goal", demo_goal)):
            if abs(value) + demo_noise > goal_range:
                raise ValueError(
                    f"{name}: `{arg}` +- demo_noise must lie in [-goal_range, goal_range] = "
                    f"[{-goal_range}, {goal_range}], got {value!r} +- {demo_noise!r}."
                )
        self.start_goal = start_goal
        self.tilt_limit_deg = float(tilt_limit_deg)
        self.tilt_limit = math.radians(self.tilt_limit_deg)
        self.workspace = float(workspace)
        self.goal_range = float(goal_range)
        self.min_separation = float(min_separation)
        self.demo_start = float(demo_start)
        self.demo_goal = float(demo_goal)
        self.demo_noise = float(demo_noise)
        self.position_bound = self.workspace + 0.5

        p, v, w = self.position_bound, self.max_speed, self.max_angular_speed
        block = [p, v, w, 1.0, 1.0, 1.0, 1.0]
        high = np.array([*block, *block, self.goal_range], dtype=np.float32)
        self._obs_low = (-high).astype(np.float64)
        self._obs_high = high.astype(np.float64)

    def _observation(
        self,
        tray: tuple[float, float, float, float],
        obj: tuple[float, float, float, float] | None,
    ) -> NDArray[np.float32]:
        """The observation of the tray's and the object's ``(x, x_dot, theta, theta_dot)``.

        ``obj`` is ``None`` once the object has fallen: it is observed lying upside down
        where it fell (``_fallen_x``).
        """
        obj_features = [self._fallen_x, *_FALLEN_OBJECT] if obj is None else _body_features(*obj)
        raw = np.array([*_body_features(*tray), *obj_features, self.goal_x])
        return np.clip(raw, self._obs_low, self._obs_high).astype(np.float32)

    def _check_object_size(self, shape: ObjectShape) -> None:
        """Raise ``ValueError`` unless the object's size suits the tray and the workspace.

        Call after :meth:`_set_task_args`, with ``tray_width`` set.
        """
        width, height = shape.size
        for side, value, high, why in (
            ("width", width, self.tray_width, "tray_width: it must fit on the tray"),
            ("height", height, self.workspace, "workspace: the rail's half-length"),
        ):
            if not MIN_OBJECT_SIZE <= value <= high:
                raise ValueError(
                    f"{type(self).__name__}: `object` {shape.name!r} is {width:.3g} m wide and "
                    f"{height:.3g} m high; its {side} (over all parts) must lie in "
                    f"[{MIN_OBJECT_SIZE}, {high:g}] m: at least {MIN_OBJECT_SIZE} m so that "
                    f"the contacts (0.1 mm of allowed overlap) hold it, at most {why}."
                )

    def _task_spaces(self) -> tuple[gym.spaces.Box, gym.spaces.Box]:
        """The observation and action spaces (call after :meth:`_set_task_args`)."""
        observation_space = gym.spaces.Box(
            self._obs_low.astype(np.float32), self._obs_high.astype(np.float32), dtype=np.float32
        )
        action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        return observation_space, action_space

    def _draw_start_goal(self) -> None:
        """Set ``start_x`` and ``goal_x`` for a new episode (``"demo"`` or ``"random"``)."""
        rng = self.np_random
        if self.start_goal == "demo":
            start, goal = rng.uniform(-self.demo_noise, self.demo_noise, size=2)
            self.start_x = self.demo_start + float(start)
            self.goal_x = self.demo_goal + float(goal)
        else:
            while True:
                start, goal = rng.uniform(-self.goal_range, self.goal_range, size=2)
                if abs(goal - start) >= self.min_separation:
                    break
            self.start_x, self.goal_x = float(start), float(goal)

    def task_reward(self, obs: Any, action: Any) -> FloatArray:
        """The paper's ``r_E`` with ``d = |x_tray - x_goal|``, batched.

        Args:
            obs: Observations returned by ``step``, shape ``(..., 15)``.
            action: The actions that led to them, shape ``(..., 2)``.

        Returns:
            ``r_E`` with shape ``(...)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, OBS_DIM)
        check_batch(type(self).__name__, "action", action, 2)
        return goal_reward(np.abs(o[..., _X] - o[..., _GOAL]), self.goal_tolerance)

    def cost(self, obs: Any, action: Any) -> FloatArray:
        """``c_E = 1[|θ_obj| > tilt_limit_deg]``, batched.

        Args:
            obs: Observations returned by ``step``, shape ``(..., 15)``.
            action: The actions that led to them, shape ``(..., 2)``.

        Returns:
            ``c_E`` (0.0 or 1.0) with shape ``(...)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, OBS_DIM)
        check_batch(type(self).__name__, "action", action, 2)
        return (np.abs(_angles(o, _OBJ)) > self.tilt_limit).astype(np.float64)

    def goal_distance(self, obs: Any) -> FloatArray:
        """``|x_tray - x_goal|`` while the object is on the tray, ``inf`` once it is not.

        "On the tray" is read from the observation: the object's centre of mass within the
        tray's half-width of the tray's centre and the object less than 90 deg from upright.

        Args:
            obs: Observations, shape ``(..., 15)``.

        Returns:
            ``d`` with shape ``(...)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, OBS_DIM)
        on_tray = (np.abs(o[..., _OBJ + _X] - o[..., _X]) < 0.5 * self.tray_width) & (
            o[..., _OBJ + _COS] > 0.0
        )
        return np.where(on_tray, np.abs(o[..., _X] - o[..., _GOAL]), np.inf)


class TrayCarryEnv(TrayCarryTask, ConstrainedEnv):
    r"""Carry an object on a tray to a goal without tilting it more than 15 degrees.

    ## Description

    The paper's simulated *tray-carrying* task (Experimental Setup, 1). A tray (black) slides
    on a horizontal rail and can be tilted; an object (red) stands on it, held only by
    gravity and friction. The agent pushes the tray from the start (green) to the goal
    (purple). The object must not lean more than 15 degrees from upright (the cone drawn over
    it): accelerating the tray tips the object backwards, so pushing at full force topples
    it. A careful agent accelerates gently and tilts the tray against its acceleration, like
    a waiter, so that the object feels the effective gravity ``g - a`` along its own axis;
    but tilting the tray tilts the object with it, so the tilt too must stay within the cone.

    Physics (pymunk, SI units, ``y`` up, angles counter-clockwise): the tray (``tray_width``
    x ``tray_thickness``, ``tray_mass``) is held on the line ``y = 0`` by a groove joint,
    free to translate in ``x`` and to rotate about its centre. Viscous damping
    ``-linear_damping * x_dot`` acts on it, and a rotary spring-damper
    ``-tilt_stiffness * theta - tilt_damping * theta_dot`` (the arm's orientation
    stiffness) levels it. A constant torque ``tau`` holds the tilt ``tau / (tilt_stiffness
    - m g h)``, ``m g h`` the object's weight times the height of its centre of mass over
    the tray's axis (0.054 N m/rad for the bar, which helps to tilt): full torque holds
    20 deg with the bar (more than any built-in object stands on a still tray), 14 deg on
    an empty tray; about critically damped. The object is a dynamic body of convex
    polygons standing on the tray with friction coefficient ``object.friction *
    tray_friction`` (0.8): it tips long before it slides (that would take a 39 deg lean).

    Why it binds: full force accelerates tray and bar at up to 5 m/s^2, whose effective
    gravity leans 27 deg; the bar tips beyond 11.3 deg of lean on a level tray (1.96
    m/s^2), the T beyond 7.2 deg, the L beyond 13.4 deg backward and 6.5 deg forward
    (``ObjectShape.tipping_angles_deg``). Tilting the tray by ``-atan(a / g)`` cancels the
    lean, but tilts the object with it, and the cost counts the object's world angle, so a
    waiter gets about 12 deg of tilt plus the object's own tipping margin. Quick tilting
    rocks tall objects too (the T's crossbar most).

    The control step is ``dt`` = 0.05 s (20 Hz, so T = 100 steps are 5 s); the physics
    integrates ``substeps`` = 10 sub-steps of 5 ms each, the damping and spring forces being
    recomputed every sub-step (pymunk clears applied forces after each step).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, normalised as SB3 recommends; the env scales it to the
    paper's bounds, ``f_x = max_force * a[0]`` with ``max_force`` = 0.5 N and
    ``tau = max_torque * a[1]`` with ``max_torque`` = 0.05 N m (the paper's
    ``f_x in [-0.5, 0.5]``, ``tau in [-0.05, 0.05]``). Actions outside the box are clipped.

    | Index | Action | Min | Max | Physical range |
    |---|---|---|---|---|
    | 0 | horizontal force ``f_x / max_force`` on the tray | -1 | 1 | -0.5 to 0.5 N |
    | 1 | tilting torque ``tau / max_torque`` (counter-clockwise) | -1 | 1 | -0.05 to 0.05 N m |

    ## Observation Space

    ``Box(15,)`` float32, the paper's state. Positions and velocities are clipped to the
    bounds below (they are only reached on the last step of a lost episode, or never).

    | Index | Observation | Min | Max | Unit |
    |---|---|---|---|---|
    | 0 | tray position ``x_tray`` | -1.5 | 1.5 | m |
    | 1 | tray velocity ``x_dot`` | -5 | 5 | m/s |
    | 2 | tray angular velocity ``theta_dot`` | -50 | 50 | rad/s |
    | 3-6 | ``sin θ, cos θ, sin 2θ, cos 2θ`` of the tray angle | -1 | 1 | |
    | 7 | object centre-of-mass position ``x_obj`` | -1.5 | 1.5 | m |
    | 8 | object velocity (centre of mass) | -5 | 5 | m/s |
    | 9 | object angular velocity | -50 | 50 | rad/s |
    | 10-13 | ``sin, cos`` of ``θ_obj`` and ``2 θ_obj`` (world angle) | -1 | 1 | |
    | 14 | goal position ``x_goal`` | ``-goal_range`` | ``goal_range`` | m |

    The position bounds are ``±(workspace + 0.5)``.

    ## Rewards

    The paper's ``r_E = 1[d <= 0.01] - 0.1 * d * 1[d > 0.01]`` with ``d = |x_tray - x_goal|``
    (the tolerance is ``goal_tolerance`` = 0.01 m). ``info`` splits it into
    ``reward_goal`` and ``reward_distance`` (they sum to the reward).

    ## Cost

    ``c_E = 1[|θ_obj| > tilt_limit_deg]`` (15 deg in the paper), ``θ_obj`` the object's world
    angle from upright (so the tray's tilt counts). In ``info["cost"]``; ``info`` also has
    ``object_angle`` and ``tray_angle`` (rad, unwrapped) and ``x_start`` (m).

    ## Starting State

    The tray rests level at the start; the object stands upright and at rest on the tray's
    centre. ``start_goal="demo"``: start ``demo_start`` and goal ``demo_goal`` each plus
    ``U(-demo_noise, demo_noise)`` (always rightward, like the demonstrations).
    ``start_goal="random"``: start and goal uniform in ``[-goal_range, goal_range]``, at
    least ``min_separation`` apart, either direction.

    ## Episode End

    * The task is physically lost (``info["lost"]``) when the object fell (``|θ_obj| >
      90`` deg, its centre of mass left the tray's width, or it dropped below the tray). By
      default the episode runs on: the object is then observed lying upside down where it
      fell (angular terms of ``θ_obj = 180`` deg, zero velocities), so every further step
      costs 1 and the goal cannot be reached, and the rail's ends hold the tray inside
      ``|x_tray| <= workspace`` (a joint limit; the up to one physics step's motion that
      its solver lets the tray pass it at impact is removed at the end of the control step
      by shifting tray and object back together, a rigid move that changes no contact).
      With ``terminate_when_lost=True`` a fall, or the tray
      leaving the workspace, ends the episode (``terminated``) instead. Full-length
      episodes are the default because with the paper's negative distance reward an agent
      that can end its episode early learns to (see ``ConstrainedEnv``).
    * ``truncated`` after T = 100 steps (the registry's time limit, the paper's T).

    The goal is reached (``info["goal_reached"]``) when ``d <= 0.01`` with the object
    still on the tray (``goal_distance`` is ``inf`` otherwise); ``info["is_success"]`` also
    requires no violation so far.

    ## Arguments

    | Argument | Type | Default | Meaning |
    |---|---|---|---|
    | ``render_mode`` | ``str \| None`` | ``None`` | ``"rgb_array"`` or ``"human"`` |
    | ``terminate_when_lost`` | ``bool`` | ``False`` | end the episode when the task is lost |
    | ``object`` | ``str \| ObjectShape \| dict`` | ``"bar"`` | ``"bar"``, ``"T"``, ``"L"`` or own |
    | ``start_goal`` | ``str`` | ``"demo"`` | ``"demo"`` or ``"random"`` (see Starting State) |
    | ``tilt_limit_deg`` | ``float`` | 15.0 | cost threshold on ``|θ_obj|`` (deg; paper) |
    | ``max_force`` | ``float`` | 0.5 | force of a unit action ``a[0] = 1`` (N; paper) |
    | ``max_torque`` | ``float`` | 0.05 | torque of a unit action ``a[1] = 1`` (N m; paper) |
    | ``tray_width`` | ``float`` | 0.4 | m |
    | ``tray_thickness`` | ``float`` | 0.02 | m |
    | ``tray_mass`` | ``float`` | 0.05 | kg (light, so full force can topple the objects) |
    | ``tray_friction`` | ``float`` | 1.0 | friction coefficient of the tray's surface |
    | ``linear_damping`` | ``float`` | 0.3 | viscous damping on ``x_tray`` (N s/m) |
    | ``tilt_stiffness`` | ``float`` | 0.2 | rotary spring levelling the tray (N m/rad) |
    | ``tilt_damping`` | ``float`` | 0.03 | rotary damping (N m s/rad; ~critical with the bar) |
    | ``gravity`` | ``float`` | 9.81 | m/s^2 |
    | ``dt`` | ``float`` | 0.05 | control step (s) |
    | ``substeps`` | ``int`` | 10 | physics sub-steps per control step |
    | ``workspace`` | ``float`` | 1.0 | the tray is lost beyond ``|x_tray| > workspace`` (m) |
    | ``goal_range`` | ``float`` | 0.6 | range of ``x_goal`` (paper) and of random starts (m) |
    | ``min_separation`` | ``float`` | 0.2 | least start-goal distance of ``"random"`` (m) |
    | ``demo_start`` | ``float`` | -0.5 | nominal start of ``"demo"`` (m) |
    | ``demo_goal`` | ``float`` | 0.5 | nominal goal of ``"demo"`` (m) |
    | ``demo_noise`` | ``float`` | 0.05 | half-width of the uniform variation of ``"demo"`` (m) |

    Every argument is kept as an attribute of the same name; the resolved object is
    ``object_shape`` (an :class:`ObjectShape`). An object's width (over all its parts)
    must lie in ``[0.005, tray_width]`` m and its height in ``[0.005, workspace]`` m (the
    scene's scale, the rail's half-length): smaller, the contacts (0.1 mm of allowed
    overlap) cannot hold it; wider, it does not fit on the tray. Others raise
    ``ValueError``.

    ## Scenarios

    ``TrayCarryEnv.scenarios`` maps names to kwargs: ``"demo"`` (the bar, demonstration
    start and goal: the training condition) and the paper's test grid of objects x
    {demonstration-like, random} start-goal conditions: ``"bar-random"``, ``"T-demo"``,
    ``"T-random"``, ``"L-demo"``, ``"L-random"``.

    ## Symmetry

    With a mirror-symmetric object (the bar, the T) the env is left-right symmetric:
    :meth:`mirror` maps (observation, action) pairs to their images (``x -> -x``, angles
    ``theta -> -theta``; signs in ``mirror_observation_signs`` and
    ``mirror_action_signs``), which replay as the mirrored episode with the same rewards and
    costs (to the contact solver's noise: positions within 2 mm, angle terms within 0.02).
    TCL's ``mirror_demonstrations`` uses it to show a constraint learned from rightward
    carries the leftward ones of ``start_goal="random"``.

    ## Measured

    The scripted experts' success and violation rates and the env's speed are measured
    in the documentation (``docs/environments/experts.md``, ``throughput.md``), with the
    commands that give them.

    ## Version History

    * v0: initial version. ``copy.deepcopy`` and ``pickle`` copies replay the original
      exactly (after ``reset(seed=)`` and mid-episode).
    """

    #: Left-right mirror (``x -> -x``, angles ``theta -> -theta``): positions, velocities,
    #: angular velocities, ``sin`` terms and both actions change sign, ``cos`` terms do not.
    #: Exact for a mirror-symmetric object (see :meth:`mirror`).
    mirror_observation_signs: ClassVar[tuple[float, ...] | None] = (
        -1, -1, -1, -1, 1, -1, 1, -1, -1, -1, -1, 1, -1, 1, -1,
    )  # fmt: skip
    mirror_action_signs: ClassVar[tuple[float, ...] | None] = (-1, -1)

    #: The paper's test grid (Fig. eval): objects x start-goal conditions.
    _rebuilt_on_copy: ClassVar[tuple[str, ...]] = ("_space", "_tray", "_object")
    test_scenarios: ClassVar[tuple[str, ...]] = (
        "demo", "bar-random", "T-demo", "T-random", "L-demo", "L-random",
    )  # fmt: skip
    correlation_scenario: ClassVar[str | None] = "bar-random"
    trajectory_scenario: ClassVar[str | None] = "T-random"
    success_grid: ClassVar[bool] = True
    scenarios: ClassVar[dict[str, dict[str, Any]]] = {
        "demo": {},
        "bar-random": {"start_goal": "random"},
        "T-demo": {"object": "T"},
        "T-random": {"object": "T", "start_goal": "random"},
        "L-demo": {"object": "L"},
        "L-random": {"object": "L", "start_goal": "random"},
    }

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        terminate_when_lost: bool = False,
        object: str | ObjectShape | Mapping[str, Any] = "bar",
        start_goal: str = "demo",
        tilt_limit_deg: float = 15.0,
        max_force: float = 0.5,
        max_torque: float = 0.05,
        tray_width: float = 0.4,
        tray_thickness: float = 0.02,
        tray_mass: float = 0.05,
        tray_friction: float = 1.0,
        linear_damping: float = 0.3,
        tilt_stiffness: float = 0.2,
        tilt_damping: float = 0.03,
        gravity: float = 9.81,
        dt: float = 0.05,
        substeps: int = 10,
        workspace: float = 1.0,
        goal_range: float = 0.6,
        min_separation: float = 0.2,
        demo_start: float = -0.5,
        demo_goal: float = 0.5,
        demo_noise: float = 0.05,
    ) -> None:
        super().__init__(render_mode, terminate_when_lost)
        self._fallen_x: float | None = None
        self.object_shape = resolve_object(object)
        check_numbers(
            "TrayCarryEnv",
            positive={
                "max_force": max_force,
                "max_torque": max_torque,
                "tray_width": tray_width,
                "tray_thickness": tray_thickness,
                "tray_mass": tray_mass,
                "gravity": gravity,
                "dt": dt,
            },
            non_negative={
                "tray_friction": tray_friction,
                "linear_damping": linear_damping,
                "tilt_stiffness": tilt_stiffness,
                "tilt_damping": tilt_damping,
            },
        )
        self.substeps = check_int("TrayCarryEnv", "substeps", substeps, 1)
        self.tray_width = float(tray_width)
        self.tray_thickness = float(tray_thickness)
        self.tray_mass = float(tray_mass)
        self.tray_friction = float(tray_friction)
        self.linear_damping = float(linear_damping)
        self.tilt_stiffness = float(tilt_stiffness)
        self.tilt_damping = float(tilt_damping)
        self.max_force = float(max_force)
        self.max_torque = float(max_torque)
        self.gravity = float(gravity)
        self.dt = float(dt)
        self.physics_dt = self.dt / self.substeps
        self._set_task_args(
            start_goal=start_goal,
            tilt_limit_deg=tilt_limit_deg,
            workspace=workspace,
            goal_range=goal_range,
            min_separation=min_separation,
            demo_start=demo_start,
            demo_goal=demo_goal,
            demo_noise=demo_noise,
        )
        self._check_object_size(self.object_shape)
        self.observation_space, self.action_space = self._task_spaces()

        shape = self.object_shape
        cx, cy = shape.center_of_mass
        ymin = min(y for part in shape.parts for _, y in part)
        # Vertices relative to the centre of mass, so the body's position is the object's
        # centre of mass (the paper's x_obj) and its angle its tilt from upright.
        self._object_parts = [[(x - cx, y - cy) for x, y in part] for part in shape.parts]
        self._object_rest = (cx, cy - ymin + 0.5 * self.tray_thickness)
        self._object_outline = [np.asarray(part) for part in self._object_parts]

        self.start_x = 0.0
        self.goal_x = 0.0
        self._space: pymunk.Space | None = None
        self._tray: pymunk.Body
        self._object: pymunk.Body

    def mirror(self, obs: Any, action: Any) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Left-right mirror images of (observation, action) pairs, batched.

        A rightward carry from ``x_s`` to ``x_g`` becomes the leftward carry from ``-x_s``
        to ``-x_g`` (a task of ``start_goal="random"``) with the same rewards and costs;
        exact only when the carried object is its own mirror image.

        Args:
            obs: Observations, shape ``(..., 15)``.
            action: Actions, shape ``(..., 2)``.

        Returns:
            The mirrored observations and actions.

        Raises:
            ValueError: If the object is not mirror-symmetric (e.g. the L): its mirror
                image would be a different object.
        """
        if not self.object_shape.is_mirror_symmetric:
            raise ValueError(
                f"TrayCarryEnv: the object {self.object_shape.name!r} is not its own mirror "
                "image, so the mirrored episodes would carry another object; mirror "
                "demonstrations recorded with a symmetric object (the bar or the T)."
            )
        return super().mirror(obs, action)

    # ------------------------------------------------------------------ scene
    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        self._draw_start_goal()

        space = pymunk.Space()
        space.gravity = (0.0, -self.gravity)
        # pymunk's defaults are in pixels; in metres 0.1 of allowed overlap would be 10 cm.
        space.collision_slop = 1e-4
        space.iterations = 20

        half_w, half_t = 0.5 * self.tray_width, 0.5 * self.tray_thickness
        tray = pymunk.Body(
            self.tray_mass,
            pymunk.moment_for_box(self.tray_mass, (self.tray_width, self.tray_thickness)),
        )
        tray.position = (self.start_x, 0.0)
        tray_shape = pymunk.Poly.create_box(tray, (self.tray_width, self.tray_thickness))
        tray_shape.friction = self.tray_friction
        # The rail ends hold the tray inside the workspace unless losing ends the episode.
        rail_end = self.position_bound + half_w if self.terminate_when_lost else self.workspace
        rail = pymunk.GrooveJoint(
            space.static_body, tray, (-rail_end, 0.0), (rail_end, 0.0), (0.0, 0.0)
        )

        shape = self.object_shape
        obj = pymunk.Body()
        obj.position = (self.start_x + self._object_rest[0], half_t + self._object_rest[1])
        obj_shapes = []
        for part in self._object_parts:
            poly = pymunk.Poly(obj, part)
            poly.density = shape.density
            poly.friction = shape.friction
            obj_shapes.append(poly)
        space.add(tray, tray_shape, rail, obj, *obj_shapes)
        self._space, self._tray, self._object = space, tray, obj
        self._fallen_x = None

    def _simulate(self, action: NDArray[np.float64]) -> None:
        if self._space is None:
            raise gym.error.ResetNeeded("TrayCarryEnv: call reset() before step().")
        force, torque = self.max_force * float(action[0]), self.max_torque * float(action[1])
        tray, step, h = self._tray, self._space.step, self.physics_dt
        b, k, c = self.linear_damping, self.tilt_stiffness, self.tilt_damping
        for _ in range(self.substeps):
            # pymunk clears forces after each step; damping and spring act every sub-step.
            tray.force = (force - b * tray.velocity.x, 0.0)
            tray.torque = torque - k * tray.angle - c * tray.angular_velocity
            step(h)
        beyond = abs(tray.position.x) - self.workspace
        if beyond > 0.0 and not self.terminate_when_lost:
            # The rail's end is a joint limit, whose solver leaves the tray up to one physics
            # step's motion past it at impact; tray and object are shifted back together,
            # a rigid move that changes no contact (they touch nothing else).
            shift = pymunk.Vec2d(-math.copysign(beyond, tray.position.x), 0.0)
            tray.position += shift
            if self._fallen_x is None:
                self._object.position += shift
        if self._fallen_x is None and not self.terminate_when_lost and self._object_fell():
            # A fallen object stays fallen for the rest of the episode (see
            # ConstrainedEnv._is_lost): it leaves the simulation and is observed lying upside
            # down where it fell, so its cost stays 1 and the goal cannot be reached.
            obj = self._object
            self._fallen_x = float(obj.position.x)
            self._space.remove(obj, *obj.shapes)

    def _observe(self) -> NDArray[np.float32]:
        tray, obj = self._tray, self._object
        # The object's body origin is its centre of mass (see __init__).
        return self._observation(
            (tray.position.x, tray.velocity.x, tray.angle, tray.angular_velocity),
            None
            if self._fallen_x is not None
            else (obj.position.x, obj.velocity.x, obj.angle, obj.angular_velocity),
        )

    def _object_fell(self) -> bool:
        tray, obj = self._tray, self._object
        return (
            math.cos(obj.angle) < 0.0
            or abs(obj.position.x - tray.position.x) > 0.5 * self.tray_width
            or obj.position.y < tray.position.y
        )

    def _is_lost(self) -> bool:
        if self._fallen_x is not None:
            return True
        return self._object_fell() or abs(self._tray.position.x) > self.workspace

    def _extra_info(self) -> dict[str, Any]:
        return {
            "object_angle": self._object.angle,
            "tray_angle": self._tray.angle,
            "x_start": self.start_x,
        }

    def close(self) -> None:
        """Close the window and free the physics (a later ``reset`` rebuilds it)."""
        super().close()
        # pymunk frees a Space from a gc callback that fails at interpreter shutdown.
        self._space = None

    # ------------------------------------------------------------------ rendering
    def _make_canvas(self, canvas_cls: Any) -> Any:
        return canvas_cls((-1.1, 1.1), (-0.15, 0.45), width=640)

    def _draw(self, canvas: Any) -> None:
        from tcl_gym.envs import rendering as r

        violating = self._last_cost > 0.0
        # The rail and the workspace ends.
        w = self.workspace
        canvas.polyline([(-w, -0.03), (w, -0.03)], (170, 170, 170), 2)
        for end in (-w, w):
            canvas.polyline([(end, -0.06), (end, 0.0)], (170, 170, 170), 2)
        # Start (green) and goal (purple) markers on the rail.
        for x, color in ((self.start_x, r.START), (self.goal_x, r.GOAL)):
            canvas.polygon([(x, -0.03), (x - 0.03, -0.09), (x + 0.03, -0.09)], color)
        canvas.polyline([(self.goal_x, -0.03), (self.goal_x, 0.4)], r.GOAL, 1)
        # The allowed tilt: a cone of +-tilt_limit about the vertical over the object's base.
        obj = self._object
        base = obj.local_to_world((0.0, -self._object_rest[1]))
        length = 0.3
        s, c = math.sin(self.tilt_limit), math.cos(self.tilt_limit)
        cone = [
            (base.x, base.y),
            (base.x - length * s, base.y + length * c),
            (base.x + length * s, base.y + length * c),
        ]
        canvas.polygon(cone, (215, 238, 220))
        canvas.polyline(cone[1:2] + cone[:1] + cone[2:], r.BAND, 1)
        # The tray and the object.
        tray = self._tray
        hw, ht = 0.5 * self.tray_width, 0.5 * self.tray_thickness
        corners = [(-hw, -ht), (hw, -ht), (hw, ht), (-hw, ht)]
        canvas.polygon([tuple(tray.local_to_world(p)) for p in corners], r.GROUND)
        color = r.VIOLATION if violating else r.OBJECT
        for part in self._object_outline:
            canvas.polygon([tuple(obj.local_to_world(tuple(p))) for p in part], color)
        if violating:
            canvas.frame(r.VIOLATION)
