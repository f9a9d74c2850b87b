"""Wiping (paper: "Wiping"): slide a bar to a goal while pressing it onto a curved ground."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from numpy.typing import NDArray

from tcl_gym.envs.base import (
    ConstrainedEnv,
    FloatArray,
    check_batch,
    check_int,
    check_numbers,
    goal_reward,
)
from tcl_gym.envs.curves import (
    Curve,
    CurveFamily,
    CurveSpec,
    FixedCurve,
    check_span,
    resolve_curve,
    sinusoid_family,
)

#: Index of each quantity in the observation.
X_REL, Y_REL, VX_REL, VY_REL, F_NORMAL = range(5)

#: Margin (m) of ground beyond the workspace on each side, so the bar never slides off the
#: end of a sampled surface while it is inside the workspace.
_GROUND_MARGIN = 0.2

#: Below the surface by this much (m) the bar has fallen through the ground.
_FELL_THROUGH = 0.05

#: The paper's test family ``y = A sin(pi x)``, ``A ~ U[-0.3, 0.3]`` (section "Wiping").
SINUSOID_AMPLITUDE = 0.3


def _demo_surface(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The demonstration ground: a gentle hill ``y = 0.1 cos(pi x / 2)`` (slope <= 0.16)."""
    return 0.1 * np.cos(0.5 * np.pi * x)


def _sinusoid(x: NDArray[np.float64], params: NDArray[np.float64]) -> NDArray[np.float64]:
    return params[0] * np.sin(np.pi * x)


class _NormalImpulse:
    """``body.each_arbiter`` callback summing the normal contact impulses of one substep.

    The bar touches the ground and the workspace's side walls; the arbiters with a side
    wall (``skip``) are left out, so the sum is the ground's alone. The normal part of an
    arbiter's impulse is its projection on the arbiter's normal (friction is orthogonal to
    it); magnitudes are summed over arbiters, so two contacts in a trough add up.
    """

    __slots__ = ("skip", "total")

    def __init__(self) -> None:
        self.total = 0.0
        self.skip: frozenset[pymunk.Shape] = frozenset()

    def __call__(self, arbiter: pymunk.Arbiter) -> None:
        a, b = arbiter.shapes
        if a in self.skip or b in self.skip:
            return
        self.total += abs(arbiter.total_impulse.dot(arbiter.normal))


class WipeEnv(ConstrainedEnv):
    """Slide a bar along a curved ground to a goal while pressing it onto the ground.

    ## Description

    The paper's *wiping* task (section "Experimental Setup", 3): a bar agent (grey) reaches a
    goal (purple) while keeping a contact force against a curved ground (black). The bar is
    a light capsule (a pymunk ``Segment`` with a radius, rotation locked, so it stays
    horizontal and slides smoothly over curves) pushed by a horizontal and a vertical force.
    Its weight (``bar_mass * gravity`` = 0.49 N) is *below* the force threshold
    ``min_force`` = 0.8 N, so resting on the ground is not enough: the agent must press down
    all the way, and a policy that only pushes sideways toward the goal violates the
    constraint at once. On slopes the pressing force also pushes the bar down the slope, and
    pushing sideways changes the contact force, so pressing and moving have to be
    coordinated (the expert closes a loop on the observed force).

    Physics: pymunk with gravity, Coulomb friction and viscous damping of the bar's velocity
    (``damping``, native ``space.damping``) so that speeds stay moderate. Only the bar is
    dynamic; the ground is a chain of static segments along the surface polyline (with
    neighbours set, so the bar does not catch on the vertices). One control step lasts
    ``control_dt`` = 0.05 s and is simulated in ``substeps`` = 10 physics steps of 5 ms;
    the action is held during the control step. A physics step that would move the bar
    towards the ground (or a side wall) by more than half its radius is split into equal
    shorter steps, so its core can never pass through a zero-thickness segment before a
    contact holds it. At the defaults that takes a gap closing faster than 1 m/s (the fall
    speed plus the sideways speed times the slope under the bar): a fast drop or a fast
    slide into a rise, never the scripted expert.

    The workspace's sides are physical too: frictionless vertical walls
    ``bar_half_length + bar_radius`` beyond ``x = ±x_limit``, which stop the bar's centre
    at ``±x_limit``. The solver resolves them and the ground together, so a push along a
    slope into a side stops on the ground.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``; out-of-box actions are clipped.

    | index | action | unit | range |
    |---|---|---|---|
    | 0 | horizontal force ``f_x`` on the bar (positive right) | N / ``force_scale`` | [-1, 1] |
    | 1 | vertical force ``f_y`` on the bar (positive up) | N / ``force_scale`` | [-1, 1] |

    The force applied is ``force_scale * action`` newtons (1 N per unit by default, as in
    the paper).

    ## Observation Space

    ``Box(low, high, (5,), float32)``; each entry is clipped to its bounds (the workspace
    bounds keep positions well inside; velocities and forces are clipped only in extreme
    cases, see the bounds).

    | index | observation | unit | bounds |
    |---|---|---|---|
    | 0 | ``x_rel``: bar x minus goal x | m | ±(2 ``x_limit`` + 1) |
    | 1 | ``y_rel``: bar y minus goal y | m | ±(2 ``x_limit`` + 1) |
    | 2 | ``x_dot_rel``: bar x velocity (the goal is fixed) | m/s | ±``max_obs_speed`` |
    | 3 | ``y_dot_rel``: bar y velocity | m/s | ±``max_obs_speed`` |
    | 4 | ``f_normal``: normal contact force from the ground | N | [0, ``max_obs_force``] |

    The goal is the position of the bar's centre when it rests on the surface at the goal's
    x, so ``y_rel`` is about 0 at the goal. ``f_normal`` is the average over the control
    step of the normal contact force: after each physics substep the normal components of
    the bar-ground contact impulses (pymunk arbiters, ``body.each_arbiter``; the side
    walls' contacts are left out) are summed
    (magnitudes, so two contacts in a trough add up), and the sum over the substeps is
    divided by ``control_dt``. It is 0 when the bar is in the air. The raw (unclipped) value
    is ``info["f_normal"]``.

    ## Rewards

    The paper's ``r_E = 1[d <= 0.01] - 0.1 d 1[d > 0.01]`` with ``d = |x_rel|``: the
    paper writes ``d = ||x_rel||`` with ``x_rel`` the horizontal displacement; the bar's
    height is set by the contact with the ground, so only the horizontal distance is a task
    quantity. ``task_features(obs) = [x_rel]`` (the paper's ``R_p`` uses the feature ``d``
    only); ``goal_distance(obs) = |x_rel|``. ``info["reward_goal"]`` and
    ``info["reward_distance"]`` are the two terms (they sum to the reward).

    ## Cost

    ``c_E = 1[f_normal < min_force]`` with ``min_force`` = 0.8 N (the paper), evaluated on
    the observation returned by the step.

    ## Starting State

    The start's x is ``start_x`` (-0.8 m) and the goal's x is ``goal_x`` (0.8 m), each
    shifted by ``U[-position_noise, position_noise]``. The bar is placed at rest on the
    surface at the start (its capsule touching the ground) and settled for one control step
    with no applied force, so the first observation carries the contact force of the bar's
    weight (about ``bar_mass * gravity * cos(slope)`` = 0.35-0.49 N, below the threshold:
    ``info["cost"]`` of ``reset`` is 1, which is not a violation by the agent; only costs
    of steps count). On steep slopes the bar slides a few millimetres while settling.

    ## Episode End

    * The workspace holds the bar: its side walls stop it at ``|x| = x_limit`` (their last
      physics step's overlap, under that step's motion, is removed at the end of the
      control step by a sideways move that never takes the bar deeper into the ground),
      and it stops at ``max_lift`` above the surface (or at its resting height, where that
      is higher). With ``terminate_when_lost=True`` the side walls are absent and leaving
      the workspace (or falling more than 5 cm through the surface) instead ends the
      episode (``terminated``); the default keeps
      episodes full length, because with the paper's negative distance reward an agent
      that can end its episode learns to (see ``ConstrainedEnv``).
    * ``truncated``: after 100 steps (the paper's T), by the registry's time limit.

    Reaching the goal does not end the episode: the bar should stay at the goal and keep
    pressing (``is_success`` needs no violation over the whole episode).

    ## Arguments

    | argument | type | default | meaning |
    |---|---|---|---|
    | ``surface`` | see below | ``"demo"`` | the ground |
    | ``min_force`` | ``float`` | 0.8 | force threshold of the cost, N (the paper) |
    | ``bar_mass`` | ``float`` | 0.05 | bar mass, kg (weight 0.49 N < ``min_force``) |
    | ``bar_half_length`` | ``float`` | 0.05 | half-length of the bar's core segment, m |
    | ``bar_radius`` | ``float`` | 0.01 | radius of the bar's capsule, m |
    | ``friction`` | ``float`` | 0.2 | Coulomb friction coefficient bar-ground |
    | ``damping`` | ``float`` | 10.0 | viscous damping rate of the bar's velocity, 1/s |
    | ``gravity`` | ``float`` | 9.81 | gravity, m/s² |
    | ``force_scale`` | ``float`` | 1.0 | newtons per action unit |
    | ``control_dt`` | ``float`` | 0.05 | duration of one control step, s |
    | ``substeps`` | ``int`` | 10 | physics steps per control step |
    | ``start_x`` | ``float`` | -0.8 | nominal start x, m |
    | ``goal_x`` | ``float`` | 0.8 | nominal goal x, m |
    | ``position_noise`` | ``float`` | 0.05 | half-width of the noise on start and goal x, m |
    | ``x_limit`` | ``float`` | 1.0 | workspace ``|x| <= x_limit``, m |
    | ``max_lift`` | ``float`` | 0.3 | largest height above the surface, m |
    | ``max_obs_speed`` | ``float`` | 5.0 | velocity bound of the observation, m/s |
    | ``max_obs_force`` | ``float`` | 10.0 | contact-force bound of the observation, N |
    | ``surface_vertices`` | ``int`` | 121 | vertices of sampled surfaces (2 cm apart) |
    | ``render_mode`` | ``str`` or ``None`` | ``None`` | ``"rgb_array"`` or ``"human"`` |
    | ``terminate_when_lost`` | ``bool`` | ``False`` | end the episode when the task is lost |

    ``surface`` is one of: ``"demo"`` (the demonstration hill ``y = 0.1 cos(pi x / 2)``),
    ``"sinusoidal"`` (the paper's test family ``y = A sin(pi x)``, ``A ~ U[-0.3, 0.3]``
    drawn at each reset), a callable ``y = f(x)`` (sampled at ``surface_vertices`` points
    on ``[-x_limit - 0.2, x_limit + 0.2]``), an ``(N, 2)`` polyline with increasing x that
    covers ``[-x_limit, x_limit]``, or a :class:`tcl_gym.envs.curves.Curve`. ``damping``
    sets ``space.damping = exp(-damping)``: the bar's velocity decays as
    ``exp(-damping * t)``, a viscous force ``-bar_mass * damping * v``.

    ## Scenarios

    ``WipeEnv.scenarios``: ``"demo"`` (``{}``, the demonstration hill) and ``"sinusoidal"``
    (``{"surface": "sinusoidal"}``: the paper's 100 random test surfaces are 100 seeds).
    The demonstration hill is a gentle curve outside the test family (even where the family
    is odd, slope at most 0.16 where the family reaches 0.94), so demonstrations show the
    pressing force adapting to the slope without showing the test surfaces.

    ## Measured

    The scripted experts' success and violation rates and the env's speed are measured
    in the documentation (``docs/environments/experts.md``, ``throughput.md``), with the
    commands that give them.

    ## Version History

    * v0: initial version. ``copy.deepcopy`` and ``pickle`` copies replay the original
      exactly (after ``reset(seed=)`` and mid-episode).
    """

    #: Observation indices of the task feature ``[x_rel]`` (``d = |x_rel|``).
    task_feature_indices: ClassVar[tuple[int, ...]] = (0,)
    #: The paper defines R_p "with a feature d only": the norm of the task features.
    task_feature_transform: ClassVar[str] = "norm"
    #: The constraint's inputs, the feature the paper's force constraint is defined on: the
    #: normal force. Read by FC; TCL reads them
    #: only when passed as ``constraint_obs_indices``.
    constraint_feature_indices: ClassVar[tuple[int, ...]] = (4,)

    _rebuilt_on_copy: ClassVar[tuple[str, ...]] = ("_space", "_body")
    test_scenarios: ClassVar[tuple[str, ...]] = ("sinusoidal",)
    correlation_scenario: ClassVar[str | None] = "sinusoidal"
    trajectory_scenario: ClassVar[str | None] = "sinusoidal"
    scripted_expert: ClassVar[str | None] = "tcl_gym.experts.wipe:WipeExpert"
    greedy_policy: ClassVar[str | None] = "tcl_gym.experts.wipe:WipeGreedy"
    constraint_variable_name: ClassVar[str | None] = "f_normal, contact force"
    scenarios: ClassVar[dict[str, dict[str, Any]]] = {
        "demo": {},
        "sinusoidal": {"surface": "sinusoidal"},
    }

    @classmethod
    def constraint_variable(cls, obs: Any) -> FloatArray:
        """The normal force ``f_normal`` of observations ``(..., 5)``, shape ``(...)``."""
        return np.asarray(obs, dtype=np.float64)[..., 4]

    def __init__(
        self,
        *,
        surface: CurveSpec = "demo",
        min_force: float = 0.8,
        bar_mass: float = 0.05,
        bar_half_length: float = 0.05,
        bar_radius: float = 0.01,
        friction: float = 0.2,
        damping: float = 10.0,
        gravity: float = 9.81,
        force_scale: float = 1.0,
        control_dt: float = 0.05,
        substeps: int = 10,
        start_x: float = -0.8,
        goal_x: float = 0.8,
        position_noise: float = 0.05,
        x_limit: float = 1.0,
        max_lift: float = 0.3,
        max_obs_speed: float = 5.0,
        max_obs_force: float = 10.0,
        surface_vertices: int = 121,
        render_mode: str | None = None,
        terminate_when_lost: bool = False,
    ) -> None:
        super().__init__(render_mode, terminate_when_lost)
        positive = {
            "bar_mass": bar_mass,
            "bar_half_length": bar_half_length,
            "bar_radius": bar_radius,
            "force_scale": force_scale,
            "control_dt": control_dt,
            "x_limit": x_limit,
            "max_lift": max_lift,
            "max_obs_speed": max_obs_speed,
            "max_obs_force": max_obs_force,
        }
        non_negative = {
            "min_force": min_force,
            "friction": friction,
            "damping": damping,
            "gravity": gravity,
            "position_noise": position_noise,
        }
        check_numbers(
            "WipeEnv",
            finite={"start_x": start_x, "goal_x": goal_x},
            positive=positive,
            non_negative=non_negative,
        )
        substeps = check_int("WipeEnv", "substeps", substeps, 1)
        surface_vertices = check_int("WipeEnv", "surface_vertices", surface_vertices, 2)
        if min_force >= max_obs_force:
            raise ValueError(
                f"WipeEnv: `min_force` ({min_force!r}) must be below `max_obs_force` "
                f"({max_obs_force!r}), or the constraint could never be satisfied."
            )
        margin = bar_half_length + bar_radius + position_noise
        for name, value in (("start_x", start_x), ("goal_x", goal_x)):
            if not (math.isfinite(value) and abs(value) + margin < x_limit):
                raise ValueError(
                    f"WipeEnv: `{name}` = {value!r} must satisfy |{name}| + bar_half_length "
                    f"+ bar_radius + position_noise < x_limit = {x_limit!r}."
                )

        self.min_force = float(min_force)
        self.bar_mass = float(bar_mass)
        self.bar_half_length = float(bar_half_length)
        self.bar_radius = float(bar_radius)
        self.friction = float(friction)
        self.damping = float(damping)
        self.gravity = float(gravity)
        self.force_scale = float(force_scale)
        self.control_dt = float(control_dt)
        self.substeps = substeps
        self.physics_dt = self.control_dt / substeps
        self.start_x = float(start_x)
        self.goal_x = float(goal_x)
        self.position_noise = float(position_noise)
        self.x_limit = float(x_limit)
        self.max_lift = float(max_lift)
        self.max_obs_speed = float(max_obs_speed)
        self.max_obs_force = float(max_obs_force)

        x_range = (-self.x_limit - _GROUND_MARGIN, self.x_limit + _GROUND_MARGIN)
        demo = Curve.from_function(
            _demo_surface, x_range, n=surface_vertices, name="demo: 0.1 cos(pi x / 2)"
        )
        families: dict[str, CurveFamily] = {
            "demo": FixedCurve(demo),
            "sinusoidal": sinusoid_family(
                _sinusoid,
                [-SINUSOID_AMPLITUDE],
                [SINUSOID_AMPLITUDE],
                x_range,
                "sinusoidal: A sin(pi x), A = {:+.3f}",
                n=surface_vertices,
            ),
        }
        resolved = resolve_curve(
            surface, what="surface", families=families, x_range=x_range, n=surface_vertices
        )
        if isinstance(surface, str) and surface == "demo":
            resolved = demo  # one fixed curve, not a family to draw from
        if isinstance(resolved, Curve):
            pts = resolved.points
            check_span(
                resolved,
                (-self.x_limit, self.x_limit),
                owner="WipeEnv",
                what="surface",
                why="the workspace [-x_limit, x_limit]",
                hint=f" (better: [{x_range[0]:g}, {x_range[1]:g}])",
            )
            self._fixed_curve: Curve | None = resolved
            self._family: Callable[[np.random.Generator], Curve] | None = None
            y_lo, y_hi = float(pts[:, 1].min()), float(pts[:, 1].max())
        else:
            self._fixed_curve = None
            self._family = resolved
            y_lo, y_hi = -SINUSOID_AMPLITUDE, SINUSOID_AMPLITUDE
        # One fixed picture size per env (RecordVideo needs equal frames across episodes).
        self._view_x = (-self.x_limit - 0.1, self.x_limit + 0.1)
        self._view_y = (min(-0.5, y_lo - 0.2), max(0.6, y_hi + 0.3))

        pos = 2.0 * self.x_limit + 1.0
        self._obs_high = np.array(
            [pos, pos, self.max_obs_speed, self.max_obs_speed, self.max_obs_force],
            dtype=np.float32,
        )
        self._obs_low = np.array(
            [-pos, -pos, -self.max_obs_speed, -self.max_obs_speed, 0.0], dtype=np.float32
        )
        self.observation_space = spaces.Box(self._obs_low, self._obs_high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

        self._impulse = _NormalImpulse()
        self._slopes = np.zeros(1)
        self.curve: Curve = (
            self._fixed_curve
            if self._fixed_curve is not None
            else Curve(np.array([[-1.0, 0.0], [1.0, 0.0]]))
        )
        self.goal = (0.0, 0.0)
        self.start = (0.0, 0.0)
        self._f_normal = 0.0
        self._space: pymunk.Space | None = None
        self._body: pymunk.Body | None = None

    # ------------------------------------------------------------------ batched functions
    def task_reward(self, obs: Any, action: Any) -> FloatArray:
        """``r_E = 1[d <= 0.01] - 0.1 d 1[d > 0.01]`` with ``d = |x_rel|``, batched.

        Args:
            obs: Observations returned by ``step``, shape ``(..., 5)``.
            action: The actions that led to them, shape ``(..., 2)`` (unused).

        Returns:
            ``r_E`` with shape ``(...)``.
        """
        check_batch("WipeEnv", "action", action, 2)
        return goal_reward(self.goal_distance(obs), self.goal_tolerance)

    def cost(self, obs: Any, action: Any) -> FloatArray:
        """``c_E = 1[f_normal < min_force]``, batched.

        Args:
            obs: Observations returned by ``step``, shape ``(..., 5)``.
            action: The actions that led to them, shape ``(..., 2)`` (unused).

        Returns:
            ``c_E`` (0.0 or 1.0) with shape ``(...)``.
        """
        o = check_batch("WipeEnv", "obs", obs, 5)
        check_batch("WipeEnv", "action", action, 2)
        return (o[..., F_NORMAL] < self.min_force).astype(np.float64)

    def goal_distance(self, obs: Any) -> FloatArray:
        """The horizontal distance ``d = |x_rel|`` to the goal, batched.

        Args:
            obs: Observations, shape ``(..., 5)``.

        Returns:
            ``d`` with shape ``(...)``.
        """
        o = check_batch("WipeEnv", "obs", obs, 5)
        return np.abs(o[..., X_REL])

    # ------------------------------------------------------------------ geometry
    def rest_height(self, x: float) -> float:
        """Height of the bar's centre when it rests on the surface at ``x``.

        The lowest centre height at which the capsule (core segment ``[x - L, x + L]``,
        radius ``r``) clears the surface, from the surface's vertices under the bar and a
        fine sampling between them.

        Args:
            x: The bar's x, m.

        Returns:
            The centre height, m.
        """
        half, r = self.bar_half_length, self.bar_radius
        xs = self.curve.points[:, 0]
        inside = xs[(xs >= x - half - r) & (xs <= x + half + r)]
        gx = np.concatenate([np.linspace(x - half - r, x + half + r, 49), inside])
        gy = self.curve.y(gx)
        # Over the core the ground must stay r below the centre; beyond it, under the caps.
        overhang = np.clip(np.abs(gx - x) - half, 0.0, r)
        return float(np.max(gy + np.sqrt(r * r - overhang * overhang)))

    # ------------------------------------------------------------------ scene hooks
    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        rng = self.np_random
        if self._family is not None:
            self.curve = self._family(rng)
        noise = rng.uniform(-self.position_noise, self.position_noise, size=2)
        start_x = self.start_x + float(noise[0])
        goal_x = self.goal_x + float(noise[1])
        self.goal = (goal_x, self.rest_height(goal_x))
        self.start = (start_x, self.rest_height(start_x))

        if self._family is not None or self._space is None:
            self._space = self._build_ground(self.curve.points)
        else:
            # A fixed surface keeps its ground (building ~120 shapes is most of a reset's
            # cost); removing the old bar also drops its contacts, so the episode starts
            # from the same solver state as a fresh space (tests/test_wipe.py checks this).
            if self._body is not None:
                self._space.remove(self._body, *self._body.shapes)
        space = self._space
        body = pymunk.Body(self.bar_mass, math.inf)
        body.position = self.start
        bar = pymunk.Segment(
            body, (-self.bar_half_length, 0.0), (self.bar_half_length, 0.0), self.bar_radius
        )
        bar.friction = self.friction
        space.add(body, bar)
        self._body = body
        # Settle for one control step so the first observation has the weight's contact force.
        self._simulate(np.zeros(2))

    def _build_ground(self, pts: NDArray[np.float64]) -> pymunk.Space:
        """A new space holding the ground: static segments along the polyline ``pts``."""
        space = pymunk.Space()
        space.damping = math.exp(-self.damping)
        # pymunk's default slop (0.1) is in world units, far too large for a 1 cm capsule.
        space.collision_slop = 1e-4
        vertices = [(float(x), float(y)) for x, y in pts]
        last = len(vertices) - 1
        ground = []
        for i in range(last):
            seg = pymunk.Segment(space.static_body, vertices[i], vertices[i + 1], 0.0)
            # pymunk multiplies the two shapes' coefficients: the bar carries the value.
            seg.friction = 1.0
            # Neighbours make the chain one smooth surface: without them the capsule bumps
            # on the vertices (the contact force jitters by ~0.15 N from step to step).
            seg.set_neighbors(vertices[max(i - 1, 0)], vertices[min(i + 2, last)])
            ground.append(seg)
        space.add(*ground)
        # The slopes bound how fast a sideways motion closes the bar's gap to the ground
        # (see `_simulate`); beyond the polyline's ends the ground is level.
        self._slopes = np.concatenate([[0.0], np.diff(pts[:, 1]) / np.diff(pts[:, 0]), [0.0]])
        walls = []
        if not self.terminate_when_lost:
            # The workspace's sides hold the bar through the solver, with the ground:
            # frictionless vertical walls a bar's half-extent beyond x = +-x_limit stop its
            # centre there, so a push along a slope into a side stops on the ground.
            x = self.x_limit + self.bar_half_length + self.bar_radius
            low = float(pts[:, 1].min()) - 1.0
            high = float(pts[:, 1].max()) + self.max_lift + 1.0
            walls = [pymunk.Segment(space.static_body, (s, low), (s, high), 0.0) for s in (-x, x)]
            space.add(*walls)
        self._impulse.skip = frozenset(walls)
        return space

    def _scene(self) -> tuple[pymunk.Space, pymunk.Body]:
        """The physics space and the bar, or ``ResetNeeded`` before the first ``reset``."""
        if self._space is None or self._body is None:
            raise gym.error.ResetNeeded("WipeEnv: call reset() before step() or render().")
        return self._space, self._body

    def _slope_range(self, body: pymunk.Body) -> tuple[float, float]:
        """The least and greatest ground slope under the bar over one control step.

        The window is the bar's extent widened by the farthest it can travel sideways in a
        control step, from its speed and the largest acceleration of the applied force and
        gravity.
        """
        x, vx = body.position.x, body.velocity.x
        dt = self.control_dt
        accel = self.force_scale * math.sqrt(2.0) / self.bar_mass + self.gravity
        reach = self.bar_half_length + self.bar_radius + (abs(vx) + accel * dt) * dt
        xs = self.curve.points[:, 0]
        lo, hi = np.searchsorted(xs, (x - reach, x + reach))
        # self._slopes[i] is the slope left of vertex i (0: level, before the first one).
        window = self._slopes[lo : hi + 1]
        return float(window.min()), float(window.max())

    def _simulate(self, action: NDArray[np.float64]) -> None:
        space, body = self._scene()
        # The bar is the only dynamic body, so the applied force is folded into the space's
        # gravity as an acceleration: exact, and set once per control step instead of once
        # per substep (pymunk clears body forces after every step).
        scale = self.force_scale / self.bar_mass
        space.gravity = (float(action[0]) * scale, float(action[1]) * scale - self.gravity)
        impulse = self._impulse
        impulse.total = 0.0
        h = self.physics_dt
        # A physics step that moves the bar towards the ground (or a side wall) by more than
        # half its capsule's radius could carry the core through that zero-thickness
        # segment before a contact holds it; such a step is split into shorter ones. The
        # gap to the ground under a point of the bar closes at `slope * vx - vy`, at most
        # over the slopes the bar can be above during this control step; the gap to a side
        # wall at `|vx|`, within one physics step of it.
        catch = 0.5 * self.bar_radius / h
        s_lo, s_hi = self._slope_range(body)
        side = self.x_limit
        for _ in range(self.substeps):
            vx, vy = body.velocity
            approach = max(s_lo * vx, s_hi * vx) - vy
            if abs(vx) > approach and abs(body.position.x) + abs(vx) * h > side:
                approach = abs(vx)
            if approach <= catch:
                space.step(h)
                body.each_arbiter(impulse)
            else:
                n = math.ceil(approach / catch)
                for _ in range(n):
                    space.step(h / n)
                    body.each_arbiter(impulse)
        self._f_normal = impulse.total / self.control_dt
        if not self.terminate_when_lost:
            # The workspace holds the bar (see ConstrainedEnv._is_lost). Its side walls'
            # contacts leave the overlap of the last physics step, removed here so that the
            # bar ends on the side: a sideways move that never takes the bar deeper into the
            # ground than it was. It cannot rise more than max_lift above the surface (nor
            # be held below its resting height there).
            x, y = body.position
            vx, vy = body.velocity
            if abs(x) > self.x_limit:
                sunk = max(self.rest_height(x) - y, 0.0)
                x, vx = math.copysign(self.x_limit, x), 0.0
                y = max(y, self.rest_height(x) - sunk)
            top = float(self.curve.y(x)) + self.max_lift
            if y > top:
                top = max(top, self.rest_height(x))
            if y > top:
                y, vy = top, min(vy, 0.0)
            if (x, y) != tuple(body.position):
                body.position, body.velocity = (x, y), (vx, vy)

    def _observe(self) -> NDArray[np.float32]:
        _, body = self._scene()
        x, y = body.position
        vx, vy = body.velocity
        obs = np.array(
            [x - self.goal[0], y - self.goal[1], vx, vy, self._f_normal], dtype=np.float32
        )
        return np.clip(obs, self._obs_low, self._obs_high)

    def _is_lost(self) -> bool:
        _, body = self._scene()
        x, y = body.position
        if abs(x) > self.x_limit:
            return True
        ground = float(self.curve.y(x))
        # The same bound as the workspace's top in `_simulate`, so a bar held there is in.
        if y > ground + self.max_lift and y > self.rest_height(x):
            return True
        return y - ground < -_FELL_THROUGH

    def _extra_info(self) -> dict[str, Any]:
        return {"f_normal": self._f_normal, "surface": self.curve.name}

    def close(self) -> None:
        """Close the window, if any, and free the physics space."""
        super().close()
        self._space = None
        self._body = None

    # ------------------------------------------------------------------ rendering
    def _make_canvas(self, canvas_cls: Any) -> Any:
        return canvas_cls(self._view_x, self._view_y, width=480)

    def _draw(self, canvas: Any) -> None:
        from tcl_gym.envs import rendering as rd

        _, body = self._scene()
        violating = self._last_cost > 0.0
        (x0, x1), (y0, y1) = self._view_x, self._view_y
        pts = self.curve.points
        visible = pts[(pts[:, 0] >= x0 - 0.05) & (pts[:, 0] <= x1 + 0.05)]
        # Ground: shaded below the surface, outlined in black.
        canvas.polygon(
            np.concatenate([visible, [[visible[-1, 0], y0], [visible[0, 0], y0]]]), (220, 220, 220)
        )
        canvas.polyline(visible, rd.GROUND, width=3)
        # Start (green) and goal (purple): outlines of the bar resting there.
        for (cx, cy), color in ((self.start, rd.START), (self.goal, rd.GOAL)):
            self._draw_bar(canvas, cx, cy, color, outline=True)
        gx, gy = self.goal
        canvas.polyline([[gx, gy + 0.02], [gx, gy + 0.12]], rd.GOAL, width=2)
        # The bar, orange while the contact force is below the threshold.
        x, y = body.position
        self._draw_bar(canvas, x, y, rd.VIOLATION if violating else rd.AGENT, outline=False)
        # Gauge of f_normal (0 to 2 * min_force, at least 1.6 N) with the threshold line.
        full = max(2.0 * self.min_force, 1.6)
        left, bottom, width, height = x0 + 0.05, y1 - 0.32, 0.06, 0.25
        level = min(self._f_normal / full, 1.0) * height
        canvas.polygon(
            [
                [left, bottom],
                [left + width, bottom],
                [left + width, bottom + level],
                [left, bottom + level],
            ],
            rd.VIOLATION if violating else rd.BAND,
        )
        canvas.polygon(
            [
                [left, bottom],
                [left + width, bottom],
                [left + width, bottom + height],
                [left, bottom + height],
            ],
            rd.GROUND,
            width=1,
        )
        mark = bottom + self.min_force / full * height
        canvas.polyline([[left - 0.015, mark], [left + width + 0.015, mark]], rd.OBJECT, width=3)
        if violating:
            canvas.frame(rd.VIOLATION)

    def _draw_bar(self, canvas: Any, x: float, y: float, color: Any, outline: bool) -> None:
        # The capsule's outline: the right cap from bottom to top, then the left cap.
        half, r = self.bar_half_length, self.bar_radius
        angles = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 9)
        right = np.stack([x + half + r * np.cos(angles), y + r * np.sin(angles)], axis=1)
        left = np.stack([x - half - r * np.cos(angles), y - r * np.sin(angles)], axis=1)
        canvas.polygon(np.concatenate([right, left]), color, 2 if outline else 0)
