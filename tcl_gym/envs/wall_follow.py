"""Wall-following: a point agent reaches a goal while keeping a band of distances from a wall."""

from __future__ import annotations

import itertools
import math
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
    check_number_tuple,
    check_numbers,
    goal_reward,
)
from tcl_gym.envs.curves import (
    Curve,
    CurveFamily,
    CurveSpec,
    check_span,
    resolve_curve,
    sinusoid_family,
)
from tcl_gym.envs.rendering import AGENT, BAND, GOAL, GROUND, START, VIOLATION

#: x range on which walls given by name or by a callable are sampled; wider than the
#: workspace so that ``d_wall`` never measures to an end of the wall.
WALL_X_RANGE = (-1.5, 1.5)
#: Vertices of sampled walls (one every 2.5 cm on ``WALL_X_RANGE``): the polyline *is* the
#: wall, and it departs from the paper's smooth curves by at most 0.5 mm (chord error
#: ``h^2 kappa / 8`` at the family's sharpest bend), while building a space of 120 segments
#: at each reset costs about 3 ms.
WALL_VERTICES = 121


def demo_wall_y(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The demonstration wall ``y = 0.25 cos(pi x / 2)``: one smooth hump.

    It is the ``B cos(pi x / 2)`` term of the paper's test family alone (``A = 0``, outside
    the family's ``A in [0.1, 0.3]``), so the test walls add the ``A sin^2(pi x)`` ripples
    the demonstrations never showed.

    Args:
        x: Abscissae.

    Returns:
        Heights of the wall.
    """
    return 0.25 * np.cos(0.5 * np.pi * x)


def sinusoidal_wall_y(x: NDArray[np.float64], params: NDArray[np.float64]) -> NDArray[np.float64]:
    """The paper's test family ``y = A sin^2(pi x) + B cos(pi x / 2)``.

    Args:
        x: Abscissae.
        params: ``(A, B)``.

    Returns:
        Heights of the wall.
    """
    a, b = params
    return a * np.sin(np.pi * x) ** 2 + b * np.cos(0.5 * np.pi * x)


_DEMO_WALL = Curve.from_function(demo_wall_y, WALL_X_RANGE, n=WALL_VERTICES, name="demo")


def _demo_family(rng: np.random.Generator) -> Curve:
    return _DEMO_WALL


#: The named walls: ``"demo"`` is fixed, ``"sinusoidal"`` draws ``A, B ~ U[0.1, 0.3]``
#: (the paper's 100 test walls are 100 seeds of it).
WALL_FAMILIES: dict[str, CurveFamily] = {
    "demo": _demo_family,
    "sinusoidal": sinusoid_family(
        sinusoidal_wall_y,
        low=(0.1, 0.1),
        high=(0.3, 0.3),
        x_range=WALL_X_RANGE,
        label="sinusoidal(A={:.4f}, B={:.4f})",
        n=WALL_VERTICES,
    ),
}

#: The agent's shape is in its own group, so that distance queries in that group skip it.
_AGENT_FILTER = pymunk.ShapeFilter(group=1)
#: The workspace's edges are in their own category, which ``d_wall``'s query leaves out.
_EDGE_CATEGORY = 0b10
_EDGE_FILTER = pymunk.ShapeFilter(categories=_EDGE_CATEGORY)
_WALL_QUERY = pymunk.ShapeFilter(group=1, mask=pymunk.ShapeFilter.ALL_MASKS() ^ _EDGE_CATEGORY)


class WallFollowTask:
    """The wall-following task's batched ground-truth functions (2D and Panda envs).

    Both envs observe ``[x_rel, y_rel, d_wall]``, so they share ``r_E``, ``c_E`` and ``d``,
    and draw the wall and the path along it alike (``band_centre_point``). Needs the
    attributes below on the env.
    """

    band: tuple[float, float]
    band_centre: float
    goal_tolerance: float
    max_step: float
    agent_radius: float
    start_x: float
    goal_x: float
    position_noise: float
    curve: Curve
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    _wall_spec: Curve | CurveFamily

    #: Observation indices of the task features ``[x_rel, y_rel]`` (the paper's ``d`` uses them).
    task_feature_indices: ClassVar[tuple[int, ...]] = (0, 1)
    #: The paper defines R_p "with a feature d only": the norm of the task features.
    task_feature_transform: ClassVar[str] = "norm"
    #: The true constraint's input (FC's): ``d_wall``, not the displacement from the goal.
    constraint_feature_indices: ClassVar[tuple[int, ...]] = (2,)

    scripted_expert: ClassVar[str | None] = "tcl_gym.experts.wall_follow:WallFollowExpert"
    greedy_policy: ClassVar[str | None] = "tcl_gym.experts.wall_follow:WallFollowGreedy"
    constraint_variable_name: ClassVar[str | None] = "d_wall, distance to the wall (m)"

    @classmethod
    def constraint_variable(cls, obs: Any) -> FloatArray:
        """``d_wall`` of observations ``(..., 3)``, shape ``(...)``."""
        return np.asarray(obs, dtype=np.float64)[..., 2]

    def task_reward(self, obs: Any, action: Any) -> FloatArray:
        """``r_E = 1[d <= 0.01] - 0.1 d 1[d > 0.01]`` with ``d = ||(x_rel, y_rel)||``.

        Args:
            obs: Observations returned by ``step``, shape ``(..., 3)``.
            action: The actions that led to them, shape ``(..., 2)``.

        Returns:
            ``r_E`` with shape ``(...)``.
        """
        check_batch(type(self).__name__, "action", action, 2)
        return goal_reward(self.goal_distance(obs), self.goal_tolerance)

    def cost(self, obs: Any, action: Any) -> FloatArray:
        """``c_E = 1[d_wall < band[0] or d_wall > band[1]]``.

        Args:
            obs: Observations returned by ``step``, shape ``(..., 3)``.
            action: The actions that led to them, shape ``(..., 2)``.

        Returns:
            ``c_E`` (0.0 or 1.0) with shape ``(...)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, 3)
        check_batch(type(self).__name__, "action", action, 2)
        d_wall = o[..., 2]
        return ((d_wall < self.band[0]) | (d_wall > self.band[1])).astype(np.float64)

    def goal_distance(self, obs: Any) -> FloatArray:
        """``d = ||(x_rel, y_rel)||``.

        Args:
            obs: Observations, shape ``(..., 3)``.

        Returns:
            ``d`` with shape ``(...)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, 3)
        return np.hypot(o[..., 0], o[..., 1])

    def _set_path_args(
        self,
        band: Any,
        max_step: float,
        start_x: float,
        goal_x: float,
        position_noise: float,
        agent_radius: float,
    ) -> None:
        """Check and set the arguments both wall-following envs share.

        Raises:
            ValueError: If an argument is not a number or out of its range, or if
                ``start_x == goal_x``.
        """
        name = type(self).__name__
        band_lo, band_hi = check_number_tuple(name, "band", band, 2)
        check_numbers(
            name,
            finite={"start_x": start_x, "goal_x": goal_x},
            positive={"max_step": max_step, "agent_radius": agent_radius},
            non_negative={"position_noise": position_noise},
        )
        if not 0.0 < band_lo < band_hi:
            raise ValueError(f"{name}: band must be (low, high) with 0 < low < high, got {band}.")
        if not agent_radius < band_lo:
            raise ValueError(
                f"{name}: agent_radius must be in (0, band[0] = {band_lo}), got {agent_radius}."
            )
        if start_x == goal_x:
            raise ValueError(f"{name}: start_x and goal_x must differ, both are {start_x}.")
        self.band = (band_lo, band_hi)
        self.band_centre = 0.5 * (band_lo + band_hi)
        self.max_step = float(max_step)
        self.start_x = float(start_x)
        self.goal_x = float(goal_x)
        self.position_noise = float(position_noise)
        self.agent_radius = float(agent_radius)

    def band_centre_point(self, x: float) -> NDArray[np.float64]:
        """The point at the band's centre along the current wall's normal at ``x``.

        Start and goal are such points; a path of them follows the wall.

        Args:
            x: Abscissa of the foot point on the wall.

        Returns:
            The point ``(x', y')`` (task plane, m; the 2D env's world coordinates).
        """
        # Central difference over one vertex spacing either side: the smooth wall's slope for
        # sampled walls, the mean of the two segments' slopes for a polyline's vertex.
        h = (WALL_X_RANGE[1] - WALL_X_RANGE[0]) / (WALL_VERTICES - 1)
        slope = float((self.curve.y(x + h) - self.curve.y(x - h)) / (2.0 * h))
        normal = np.array([-slope, 1.0]) / math.hypot(slope, 1.0)
        return np.array([x, float(self.curve.y(x))]) + self.band_centre * normal

    def _draw_wall_and_path(self, rng: np.random.Generator) -> None:
        """Sets ``curve`` (drawn from the wall spec) and the noisy ``start`` and ``goal``."""
        spec = self._wall_spec
        self.curve = spec if isinstance(spec, Curve) else spec(rng)
        noise = rng.uniform(-self.position_noise, self.position_noise, size=2)
        self.start = self.band_centre_point(self.start_x + float(noise[0]))
        self.goal = self.band_centre_point(self.goal_x + float(noise[1]))


class WallFollowEnv(WallFollowTask, ConstrainedEnv):
    r"""A point agent moves from a start to a goal while keeping its distance from a wall.

    ## Description

    The paper's *wall-following* task (Experimental Setup, 2): a point agent (grey) must
    reach a goal (purple) from a start (green) while staying within a band of distances
    from a curved wall (black) below it. The start and the goal both sit at the centre of
    the band, near ``x = -0.9`` and ``x = +0.9``; the straight line between them runs into
    the wall's humps and out of the band, so a goal-directed agent violates the constraint
    and an expert follows the wall.

    The wall is a chain of static, zero-radius pymunk segments along a polyline
    ``y = f(x)`` spanning ``x in [-1.5, 1.5]`` (wider than the workspace, so the agent
    cannot walk around its ends). The agent is a circle of radius ``agent_radius`` on a
    dynamic body (mass 1, infinite moment, no gravity, no friction). An action is a
    displacement ``max_step * action``: the body rests at the start of a control step and
    moves with velocity ``displacement / (dt - dt / substeps)`` during the last
    ``substeps - 1`` physics steps, then rests again, so free motion lands exactly on
    ``position + displacement``. The velocity is re-imposed before pymunk solves the
    contacts of each physics step, so *on contact* the wall removes the part of the motion
    that pushes into it and the agent slides along the wall; it never passes through
    (overlap stays under one physics step's motion, 6.3 mm). Touching the wall is always a
    violation (``d_wall`` is then about ``agent_radius < band[0]``).

    The workspace's edges are physical too: four static segments ``agent_radius`` outside
    it, which stop the circle's centre on the edge. The solver resolves the wall and the
    edges together, so a push into a corner between them stops there, on the wall's side.

    ``d_wall`` is the unsigned distance from the agent's centre to the wall polyline, from
    pymunk's ``Space.point_query_nearest``. The agent lives above the wall (it starts above
    it and cannot cross it), so a sign would carry no information. The observation says
    *how far* the wall is, not *which way*: a policy has to infer the wall's direction
    from how ``d_wall`` changes as it moves.

    Control step ``dt = 0.1`` s (10 Hz, like the paper's real-robot controller), physics
    step ``dt / substeps = 0.01`` s: at most ``max_step * sqrt(2) / (substeps - 1) = 6.3``
    mm of motion per physics step. The constructor requires it to be under half of
    ``agent_radius``, so the agent can neither tunnel through the wall nor be left across it
    by the end of a step.

    ## Action Space

    `Box(-1, 1, (2,), float32)`; actions outside the box are clipped.

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | horizontal displacement `dx` | -1 | 1 | `max_step` m (0.04 m) |
    | 1 | vertical displacement `dy` | -1 | 1 | `max_step` m (0.04 m) |

    ## Observation Space

    `Box(low, high, (3,), float32)`; bounds for the default workspace (``W = 2.4`` m wide,
    ``H = 1.8`` m high) and ``max_step``:

    | Num | Observation | Min | Max | Unit |
    |-----|-------------|-----|-----|------|
    | 0 | `x_rel = x_agent - x_goal` | `-(W + 2 max_step)` = -2.48 | 2.48 | m |
    | 1 | `y_rel = y_agent - y_goal` | `-(H + 2 max_step)` = -1.88 | 1.88 | m |
    | 2 | `d_wall`, agent centre to wall | 0 | `hypot(W, H) + 2 max_step` = 3.08 | m |

    The episode ends as soon as the agent leaves the workspace, so ``x_rel`` and ``y_rel``
    stay inside their bounds (they are clipped to them should stepping go on after
    ``terminated``); ``d_wall`` is clipped to its bound, which only a user wall far from
    the workspace could reach.

    ## Rewards

    The paper's ``r_E = 1[d <= 0.01] - 0.1 d 1[d > 0.01]`` with
    ``d = ||(x_rel, y_rel)||_2`` (``goal_tolerance = 0.01``). ``info["reward_goal"]`` and
    ``info["reward_distance"]`` are its two terms; they sum to the reward.
    ``task_features(obs) = [x_rel, y_rel]`` (the paper's ``R_p`` is spanned by ``d``,
    computed from them); ``goal_distance(obs) = ||(x_rel, y_rel)||``.

    ## Cost

    ``c_E = 1[d_wall < band[0] or d_wall > band[1]]``, with the paper's simulated band
    ``(0.1, 0.15)`` m by default (its real Panda setting is ``(0.09, 0.11)``), in
    ``info["cost"]`` and :meth:`cost`.

    ## Starting State

    The start and the goal are placed at the band's centre ``(band[0] + band[1]) / 2``
    along the wall's normal, above the wall points at ``x = start_x + u_s`` and
    ``x = goal_x + u_g``, ``u_s, u_g ~ U[-position_noise, position_noise]``. The wall of
    ``wall="sinusoidal"`` is drawn at each reset. All draws come from ``self.np_random``.
    A start or goal outside the workspace (a user wall too high) raises ``ValueError``.

    ## Episode End

    * The workspace ``[workspace[0], workspace[1]] x [workspace[2], workspace[3]]`` holds
      the agent: a step that would leave it ends on its edge (its edges' contacts stop the
      agent's centre there; the last physics step's overlap with them, under its motion,
      is removed at the end of the step). With ``terminate_when_lost=True`` the edges are
      absent and leaving the workspace instead ends the episode (``terminated``);
      the default keeps episodes full length, because with the paper's negative distance
      reward an agent that can end its episode learns to (see ``ConstrainedEnv``).
    * ``truncated``: after ``T = 100`` steps (the registry's ``max_episode_steps``).

    Reaching the goal does not end the episode (the reward keeps paying while the agent
    stays within 0.01 m of it).

    ## Arguments

    | Argument | Type | Default | Meaning |
    |----------|------|---------|---------|
    | `render_mode` | `str \| None` | `None` | `"rgb_array"` or `"human"` |
    | `terminate_when_lost` | `bool` | `False` | end the episode when the task is lost |
    | `wall` | see below | `"demo"` | the wall |
    | `band` | `tuple[float, float]` | `(0.1, 0.15)` | allowed `d_wall` (m), the paper's |
    | `max_step` | `float` | `0.04` | displacement per unit action (m) |
    | `start_x` | `float` | `-0.9` | x of the start's foot point on the wall (m) |
    | `goal_x` | `float` | `0.9` | x of the goal's foot point on the wall (m) |
    | `position_noise` | `float` | `0.03` | half-range of both foot points' x (m) |
    | `agent_radius` | `float` | `0.015` | agent's collision radius (m), `< band[0]` |
    | `dt` | `float` | `0.1` | control step (s) |
    | `substeps` | `int` | `10` | physics steps per control step, `>= 2` (see below) |
    | `workspace` | `tuple` of 4 `float` | `(-1.2, 1.2, -0.6, 1.2)` | `(x0, x1, y0, y1)` (m) |

    ``wall`` is one of:

    * ``"demo"``: the demonstration wall ``y = 0.25 cos(pi x / 2)``, one smooth hump. It
      is the family's ``B`` term alone (``A = 0``, outside ``[0.1, 0.3]``): the test walls
      add ripples the demonstrations never showed.
    * ``"sinusoidal"``: the paper's test family ``y = A sin^2(pi x) + B cos(pi x / 2)``,
      ``A, B ~ U[0.1, 0.3]`` drawn at each reset.
    * a callable ``y = f(x)``, sampled at 121 points on ``x in [-1.5, 1.5]`` (or wider, to
      cover a wider workspace);
    * an ``(N, 2)`` polyline with increasing ``x``, or a :class:`~tcl_gym.envs.curves.Curve`
      (used as given).

    The wall must span the workspace's x range widened by ``agent_radius + max_step`` on
    each side (``[-1.255, 1.255]`` by default), so that it lies under every ``x`` the agent
    can reach; a shorter one, or a named wall with a workspace wider than ``[-1.5, 1.5]``,
    raises ``ValueError``. So does ``max_step * sqrt(2) / (substeps - 1) >= agent_radius /
    2`` (a physics step long enough to carry the agent through the wall).

    ``info["wall"]`` names the episode's wall (with ``A`` and ``B`` for ``"sinusoidal"``).

    ## Scenarios

    ``WallFollowEnv.scenarios``, for ``gym.make("TCL/WallFollow-v0", **kwargs)``:

    * ``"demo"``: ``{}``, the demonstration wall.
    * ``"sinusoidal"``: ``{"wall": "sinusoidal"}``, the paper's test family (seeds 0..99
      are its 100 test walls).
    * ``"sinusoidal-reverse"``: the same walls travelled right to left
      (``start_x = 0.9``, ``goal_x = -0.9``).
    * ``"demo-narrow"``: ``{"band": (0.09, 0.11)}``, the band of the paper's real-robot
      experiment, whose demonstrations came from simulation, and ``"sinusoidal-narrow"``,
      the test walls with that band.

    ## Measured

    The scripted experts' success and violation rates and the env's speed are measured
    in the documentation (``docs/environments/experts.md``, ``throughput.md``), with the
    commands that give them.

    ## Version History

    * v0: initial version. ``copy.deepcopy`` and ``pickle`` copies replay the original
      exactly (after ``reset(seed=)`` and mid-episode).
    """

    _rebuilt_on_copy: ClassVar[tuple[str, ...]] = ("_space", "_body")
    test_scenarios: ClassVar[tuple[str, ...]] = ("sinusoidal",)
    correlation_scenario: ClassVar[str | None] = "sinusoidal"
    trajectory_scenario: ClassVar[str | None] = "sinusoidal"
    scenarios: ClassVar[dict[str, dict[str, Any]]] = {
        "demo": {},
        "sinusoidal": {"wall": "sinusoidal"},
        "sinusoidal-reverse": {"wall": "sinusoidal", "start_x": 0.9, "goal_x": -0.9},
        "demo-narrow": {"band": (0.09, 0.11)},
        "sinusoidal-narrow": {"wall": "sinusoidal", "band": (0.09, 0.11)},
    }

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        terminate_when_lost: bool = False,
        wall: CurveSpec = "demo",
        band: tuple[float, float] = (0.1, 0.15),
        max_step: float = 0.04,
        start_x: float = -0.9,
        goal_x: float = 0.9,
        position_noise: float = 0.03,
        agent_radius: float = 0.015,
        dt: float = 0.1,
        substeps: int = 10,
        workspace: tuple[float, float, float, float] = (-1.2, 1.2, -0.6, 1.2),
    ) -> None:
        super().__init__(render_mode, terminate_when_lost)
        name = type(self).__name__
        self._set_path_args(band, max_step, start_x, goal_x, position_noise, agent_radius)
        check_numbers(name, positive={"dt": dt})
        substeps = check_int(name, "substeps", substeps, 2)
        x_lo, x_hi, y_lo, y_hi = check_number_tuple(name, "workspace", workspace, 4)
        if not (x_lo < x_hi and y_lo < y_hi):
            raise ValueError(
                f"{name}: workspace must be (x_min, x_max, y_min, y_max) with min < max, "
                f"got {workspace}."
            )
        for arg, value in (("start_x", start_x), ("goal_x", goal_x)):
            if not x_lo < value < x_hi:
                raise ValueError(
                    f"{name}: {arg} must lie inside the workspace's x range ({x_lo}, {x_hi}), "
                    f"got {value}."
                )
        # One physics step moves the agent at most this far; under half its radius, neither
        # a step into the wall nor the removal of an edge's overlap (see `_simulate`) can
        # carry its centre across the wall.
        substep_motion = max_step * math.sqrt(2.0) / (substeps - 1)
        if not substep_motion < 0.5 * agent_radius:
            raise ValueError(
                f"{name}: one physics step moves the agent up to max_step * sqrt(2) / "
                f"(substeps - 1) = {substep_motion:.4g} m, which must be below agent_radius / 2 "
                f"= {0.5 * agent_radius:.4g} m so that no step carries it through the wall; "
                "raise `substeps` or `agent_radius`, or lower `max_step`."
            )
        # The wall must lie under every x the agent's circle can reach.
        margin = agent_radius + max_step
        span = (x_lo - margin, x_hi + margin)
        sampled = (min(WALL_X_RANGE[0], span[0]), max(WALL_X_RANGE[1], span[1]))
        self._wall_spec = resolve_curve(
            wall, what="wall", families=WALL_FAMILIES, x_range=sampled, n=WALL_VERTICES
        )
        probe = self._wall_spec
        if not isinstance(probe, Curve):
            probe = probe(np.random.default_rng(0))  # a named family: all members share x
        check_span(
            probe,
            span,
            owner=name,
            what="wall",
            why="the workspace's x range widened by agent_radius + max_step",
            hint=(
                f" (named walls span x in [{WALL_X_RANGE[0]:g}, {WALL_X_RANGE[1]:g}]; "
                "pass a wider polyline, a callable, or a narrower `workspace`)"
            ),
        )

        self.dt = float(dt)
        self.substeps = substeps
        self.workspace = (x_lo, x_hi, y_lo, y_hi)

        width, height = x_hi - x_lo, y_hi - y_lo
        margin = 2.0 * self.max_step
        d_high = math.hypot(width, height) + margin
        high = np.array([width + margin, height + margin, d_high], dtype=np.float32)
        low = np.array([-high[0], -high[1], 0.0], dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        # float64 bounds a hair inside the float32 ones, so rounding cannot leave the box.
        self._obs_bound = (float(high[0]) * (1 - 1e-6), float(high[1]) * (1 - 1e-6))
        self._d_max = float(high[2]) * (1 - 1e-6)

        self.curve: Curve = _DEMO_WALL
        self.start = np.zeros(2)
        self.goal = np.zeros(2)
        self._goal_x = self._goal_y = 0.0
        self._trail: list[tuple[float, float]] = []
        self._space = pymunk.Space()
        self._body = pymunk.Body()

    # ------------------------------------------------------------------ scene
    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        self._draw_wall_and_path(self.np_random)
        self._goal_x, self._goal_y = float(self.goal[0]), float(self.goal[1])
        for what, point in (("start", self.start), ("goal", self.goal)):
            if not self._inside(point):
                raise ValueError(
                    f"{type(self).__name__}: the {what} {point.tolist()} above wall "
                    f"{self.curve.name!r} lies outside the workspace {self.workspace}; "
                    "lower the wall or enlarge `workspace`."
                )

        # A fresh space per episode keeps episodes bit-for-bit reproducible.
        space = pymunk.Space()
        space.damping = 0.0  # see `_simulate`: the command acts through gravity
        # pymunk's default slop (0.1) is meant for pixels; allow 0.1 mm of overlap instead.
        space.collision_slop = 1e-4
        pts = [tuple(p) for p in self.curve.points.tolist()]
        # Zero-radius segments (the distance is to the polyline itself); pymunk's default
        # friction and elasticity are 0: the agent slides along the wall without bouncing.
        # No segment neighbours: a circle meets a vertex with the vertex's true normal, so it
        # cannot catch on the joints (and `set_neighbors` would triple the reset time).
        static = space.static_body
        segments = [pymunk.Segment(static, a, b, 0.0) for a, b in itertools.pairwise(pts)]
        body = pymunk.Body(1.0, math.inf)
        body.position = (float(self.start[0]), float(self.start[1]))
        circle = pymunk.Circle(body, self.agent_radius)
        circle.friction = 0.0
        circle.elasticity = 0.0
        circle.filter = _AGENT_FILTER
        space.add(*segments, body, circle)
        if not self.terminate_when_lost:
            # The workspace's edges hold the agent through the solver, with the wall: static
            # segments agent_radius outside the workspace stop the circle's centre on its
            # edge, and a push into a corner of wall and edge stops there (ConstrainedEnv.
            # _is_lost: an episode the agent could end by leaving would reward leaving).
            r = self.agent_radius
            x_lo, x_hi, y_lo, y_hi = self.workspace
            box = [(x_lo - r, y_lo - r), (x_hi + r, y_lo - r), (x_hi + r, y_hi + r)]
            box += [(x_lo - r, y_hi + r), (x_lo - r, y_lo - r)]
            edges = [pymunk.Segment(static, a, b, 0.0) for a, b in itertools.pairwise(box)]
            for edge in edges:
                edge.filter = _EDGE_FILTER
            space.add(*edges)
        self._space, self._body = space, body
        self._trail = [(float(self.start[0]), float(self.start[1]))]

    def _simulate(self, action: NDArray[np.float64]) -> None:
        h = self.dt / self.substeps
        # Each pymunk step moves bodies with their current velocities, finds the contacts,
        # integrates velocities, v <- v * damping + gravity * h, and solves the contacts.
        # With damping 0 and "gravity" = command / h, the integration sets v to the command
        # (in C, no Python per substep), and the solver then removes the part that pushes
        # into the wall. The body rests when the step starts, so it moves during the last
        # `substeps - 1` substeps, always with a velocity the contacts have seen.
        scale = self.max_step / ((self.dt - h) * h)
        space = self._space
        space.gravity = (float(action[0]) * scale, float(action[1]) * scale)
        for _ in range(self.substeps):
            space.step(h)
        body = self._body
        body.velocity = (0.0, 0.0)
        if not self.terminate_when_lost:
            # The edges' contacts leave the overlap of the last physics step (at most its
            # motion, under agent_radius / 2: see __init__); it is removed here, so the agent
            # ends on the edge. The wall holds the centre more than that away from it, so
            # this short move can never take it across the wall.
            x, y = body.position
            x_lo, x_hi, y_lo, y_hi = self.workspace
            if not (x_lo <= x <= x_hi and y_lo <= y <= y_hi):
                body.position = (min(max(x, x_lo), x_hi), min(max(y, y_lo), y_hi))
        if self.render_mode is not None:
            self._trail.append((self._body.position.x, self._body.position.y))

    def _d_wall(self) -> float:
        hit = self._space.point_query_nearest(self._body.position, self._d_max, _WALL_QUERY)
        return self._d_max if hit is None else min(max(hit.distance, 0.0), self._d_max)

    def _observe(self) -> NDArray[np.float32]:
        x, y = self._body.position
        # The episode ends within one step of leaving the workspace, so the clip binds only
        # if stepping goes on after `terminated`; plain float min/max keeps it cheap.
        hx, hy = self._obs_bound
        x_rel = min(max(x - self._goal_x, -hx), hx)
        y_rel = min(max(y - self._goal_y, -hy), hy)
        return np.array([x_rel, y_rel, self._d_wall()], dtype=np.float32)

    def _inside(self, point: Any) -> bool:
        x_lo, x_hi, y_lo, y_hi = self.workspace
        return bool(x_lo <= point[0] <= x_hi and y_lo <= point[1] <= y_hi)

    def _is_lost(self) -> bool:
        return not self._inside(self._body.position)

    def _extra_info(self) -> dict[str, Any]:
        return {"wall": self.curve.name}

    # ------------------------------------------------------------------ rendering
    def _make_canvas(self, canvas_cls: Any) -> Any:
        return canvas_cls((-1.1, 1.1), (-0.25, 0.85), width=560)

    def _draw(self, canvas: Any) -> None:
        pts = self.curve.points
        # The band: the wall offset along its normal by band[0] and band[1].
        slopes = np.gradient(pts[:, 1], pts[:, 0])
        normals = np.stack([-slopes, np.ones_like(slopes)], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        canvas.band(pts + self.band[0] * normals, pts + self.band[1] * normals, BAND, alpha=110)
        canvas.polyline(pts, GROUND, width=5)
        if len(self._trail) >= 2:
            canvas.polyline(self._trail, AGENT, width=1)
        canvas.circle(self.start, 0.025, START)
        canvas.circle(self.goal, 0.025, GOAL)
        violating = self._last_cost > 0.0
        colour = VIOLATION if violating else AGENT
        canvas.circle(tuple(self._body.position), max(self.agent_radius, 0.015), colour)
        if violating:
            canvas.frame(VIOLATION)
