"""Wall-following: a point agent reaches a goal while keeping a band of distances from a wall."""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pymunk
from numpy.typing import NDArray

from tcl_gym.envs.base import ConstrainedEnv, FloatArray, check_batch, goal_reward
from tcl_gym.envs.curves import Curve, CurveFamily, CurveSpec, resolve_curve, sinusoid_family
from tcl_gym.envs.rendering import AGENT, GOAL, GROUND, START, VIOLATION, BAND

#: x range on which walls given by name or by a callable are sampled; wider than the
#: workspace so that ``d_wall`` never measures to an end of the wall.
WALL_X_RANGE = (-1.5, 1.5)
#: Vertices of sampled walls (one every 1 cm on ``WALL_X_RANGE``).
WALL_VERTICES = 301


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

_WALL_CATEGORY = 0b10
_AGENT_CATEGORY = 0b01
_WALL_FILTER = pymunk.ShapeFilter(mask=_WALL_CATEGORY)


class WallFollowEnv(ConstrainedEnv):
    r"""A point agent moves from a start to a goal while keeping its distance from a wall.

    ## Description

    The paper's *wall-following* task (Experimental Setup, 2): a point agent (grey) must
    reach a goal (purple) from a start (green) while staying within a band of distances
    from a curved wall (black) below it. The start and the goal both sit at the centre of
    the band, near ``x = -0.9`` and ``x = +0.9``; the straight line between them runs into
    the wall's humps and out of the band, so a goal-directed agent violates the constraint
    and an expert follows the wall.

    The wall is a chain of static pymunk segments along a polyline ``y = f(x)``. The agent
    is a circle of radius ``agent_radius`` on a dynamic body (mass 1, infinite moment, no
    gravity). An action is a displacement: during the ``substeps`` physics steps of one
    control step the body's velocity is set to ``displacement / dt``, then zeroed, so free
    motion lands exactly on ``position + displacement``. *On contact* the wall stops the
    normal component of the motion and the frictionless agent slides along the wall; it
    can never pass through. Touching the wall is always a violation (``d_wall`` is then
    about ``agent_radius < band[0]``).

    ``d_wall`` is the unsigned distance from the agent's centre to the wall polyline, from
    pymunk's ``Space.point_query_nearest``. The agent lives above the wall (it starts above
    and the wall, wider than the workspace, cannot be crossed), so the sign would carry no
    information. The observation says *how far* the wall is, not *which way*: a policy has
    to infer the wall's direction from how ``d_wall`` changes as it moves.

    Control step ``dt = 0.1`` s (10 Hz, as the paper's real-robot controller), physics step
    ``dt / substeps = 0.01`` s; at most ``max_step * sqrt(2) / substeps = 5.7`` mm of motion
    per physics step, well under the agent's radius, so it cannot tunnel through the wall.

    ## Action Space

    `Box(-1, 1, (2,), float32)`, clipped to the box:

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | horizontal displacement `dx / max_step` | -1 | 1 | `max_step` m (0.04 m) |
    | 1 | vertical displacement `dy / max_step` | -1 | 1 | `max_step` m (0.04 m) |

    ## Observation Space

    `Box(low, high, (3,), float32)`; with the default workspace (2.4 m by 1.8 m):

    | Num | Observation | Min | Max | Unit |
    |-----|-------------|-----|-----|------|
    | 0 | `x_rel = x_agent - x_goal` | -(W + 2 max_step) = -2.48 | 2.48 | m |
    | 1 | `y_rel = y_agent - y_goal` | -(H + 2 max_step) = -1.88 | 1.88 | m |
    | 2 | `d_wall`, distance from the agent's centre to the wall | 0 | hypot(W, H) + 2 max_step = 3.08 | m |

    ``W, H`` are the workspace's width and height. The episode ends as soon as the agent
    leaves the workspace, so the first two entries stay inside their bounds; ``d_wall`` is
    clipped to its bound (it can only bind for a user wall far from the workspace).

    ## Rewards

    The paper's ``r_E = 1[d <= 0.01] - 0.1 d 1[d > 0.01]`` with
    ``d = ||(x_rel, y_rel)||_2`` (``goal_tolerance = 0.01``). ``info["reward_goal"]`` and
    ``info["reward_distance"]`` are its two terms; they sum to the reward.

    ## Cost

    ``c_E = 1[d_wall < band[0] or d_wall > band[1]]``, the paper's band ``(0.1, 0.15)`` m
    by default (the real Panda setting is ``(0.09, 0.11)``), in ``info["cost"]`` and
    :meth:`cost`. ``task_features(obs) = [x_rel, y_rel]`` (the paper's ``R_p`` is spanned
    by ``d``, computed from them); ``goal_distance(obs) = ||(x_rel, y_rel)||``.

    ## Starting State

    The start and the goal are placed at the band's centre ``(band[0] + band[1]) / 2``
    along the wall's normal, above the wall points at ``x = start_x + u_s`` and
    ``x = goal_x + u_g``, ``u_s, u_g ~ U[-position_noise, position_noise]``. The wall of
    ``wall="sinusoidal"`` is drawn at each reset. All draws come from ``self.np_random``.

    ## Episode End

    * ``terminated``: the agent left the workspace
      ``x in [workspace[0], workspace[1]], y in [workspace[2], workspace[3]]``.
    * ``truncated``: after ``T = 100`` steps (the registry's ``max_episode_steps``).

    Reaching the goal does not end the episode (the reward keeps paying while the agent
    stays within ``0.01`` m of it).

    ## Arguments

    | Argument | Type | Default | Meaning |
    |----------|------|---------|---------|
    | `render_mode` | `str \| None` | `None` | `"rgb_array"` or `"human"` |
    | `wall` | `str \| Callable \| (N, 2) array \| Curve` | `"demo"` | `"demo"` (`y = 0.25 cos(pi x / 2)`), `"sinusoidal"` (`A sin^2(pi x) + B cos(pi x / 2)`, `A, B ~ U[0.1, 0.3]` per reset), a callable `y = f(x)` (sampled on x in [-1.5, 1.5]), a polyline with increasing x, or a `Curve`; it should span the workspace's x range |
    | `band` | `tuple[float, float]` | `(0.1, 0.15)` | allowed `d_wall` range (m), paper |
    | `max_step` | `float` | `0.04` | displacement per unit action per step (m) |
    | `start_x` | `float` | `-0.9` | x of the start's foot point on the wall (m) |
    | `goal_x` | `float` | `0.9` | x of the goal's foot point on the wall (m) |
    | `position_noise` | `float` | `0.03` | half-width of the uniform variation of both foot points' x (m) |
    | `agent_radius` | `float` | `0.015` | radius of the agent's collision circle (m), below `band[0]` |
    | `dt` | `float` | `0.1` | control step (s) |
    | `substeps` | `int` | `10` | physics steps per control step |
    | `workspace` | `tuple[float, float, float, float]` | `(-1.2, 1.2, -0.6, 1.2)` | `(x_min, x_max, y_min, y_max)` (m); leaving it ends the episode |

    ## Scenarios

    `WallFollowEnv.scenarios` (pass as `gym.make("TCL/WallFollow-v0", **kwargs)`):

    | Name | kwargs | Meaning |
    |------|--------|---------|
    | `demo` | `{}` | the demonstration wall |
    | `sinusoidal` | `{"wall": "sinusoidal"}` | the paper's test family; 100 seeds are the paper's 100 walls |
    | `sinusoidal-reverse` | `{"wall": "sinusoidal", "start_x": 0.9, "goal_x": -0.9}` | the same walls, travelled right to left |

    ## Measured

    `python benchmarks/experts_wall_follow.py --episodes 200` (seeds 0..199): success
    (goal reached, no violation), goal-completion, violation rate (violating steps / all
    steps, the paper's definition) and share of episodes with any violation.

    | Scenario | Policy | Success | Goal completion | Violation rate | Episodes violating |
    |----------|--------|---------|-----------------|----------------|--------------------|
    MEASURED_TABLE

    The straight segment from start to goal leaves the band in MEASURED_STRAIGHT.

    ## Version History

    * v0: initial version.
    """

    scenarios: ClassVar[dict[str, dict[str, Any]]] = {
        "demo": {},
        "sinusoidal": {"wall": "sinusoidal"},
        "sinusoidal-reverse": {"wall": "sinusoidal", "start_x": 0.9, "goal_x": -0.9},
    }

    def __init__(
        self,
        render_mode: str | None = None,
        *,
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
        super().__init__(render_mode)
        name = type(self).__name__
        self._wall_spec = resolve_curve(
            wall, what="wall", families=WALL_FAMILIES, x_range=WALL_X_RANGE, n=WALL_VERTICES
        )
        band_lo, band_hi = (float(b) for b in band)
        if not 0.0 < band_lo < band_hi:
            raise ValueError(f"{name}: band must be (low, high) with 0 < low < high, got {band}.")
        if not 0.0 < agent_radius < band_lo:
            raise ValueError(
                f"{name}: agent_radius must be in (0, band[0] = {band_lo}), got {agent_radius}."
            )
        for arg, value in (("max_step", max_step), ("dt", dt)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: {arg} must be a positive number, got {value}.")
        if not (math.isfinite(position_noise) and position_noise >= 0.0):
            raise ValueError(f"{name}: position_noise must be >= 0, got {position_noise}.")
        if not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"{name}: substeps must be an integer >= 1, got {substeps!r}.")
        x_lo, x_hi, y_lo, y_hi = (float(w) for w in workspace)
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
        if start_x == goal_x:
            raise ValueError(f"{name}: start_x and goal_x must differ, both are {start_x}.")

        self.band = (band_lo, band_hi)
        self.band_centre = 0.5 * (band_lo + band_hi)
        self.max_step = float(max_step)
        self.start_x = float(start_x)
        self.goal_x = float(goal_x)
        self.position_noise = float(position_noise)
        self.agent_radius = float(agent_radius)
        self.dt = float(dt)
        self.substeps = substeps
        self.workspace = (x_lo, x_hi, y_lo, y_hi)

        width, height = x_hi - x_lo, y_hi - y_lo
        margin = 2.0 * self.max_step
        self._d_max = math.hypot(width, height) + margin
        high = np.array([width + margin, height + margin, self._d_max], dtype=np.float32)
        low = np.array([-high[0], -high[1], 0.0], dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._obs_low, self._obs_high = low, high

        self.curve: Curve = _DEMO_WALL
        self.start = np.zeros(2)
        self.goal = np.zeros(2)
        self._trail: list[tuple[float, float]] = []
        self._space = pymunk.Space()
        self._body = pymunk.Body()

    # ------------------------------------------------------------------ batched functions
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

    def task_features(self, obs: Any) -> FloatArray:
        """``[x_rel, y_rel]``, from which the paper's feature ``d`` is computed.

        Args:
            obs: Observations, shape ``(..., 3)``.

        Returns:
            Features with shape ``(..., 2)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, 3)
        return o[..., :2].copy()

    def goal_distance(self, obs: Any) -> FloatArray:
        """``d = ||(x_rel, y_rel)||``.

        Args:
            obs: Observations, shape ``(..., 3)``.

        Returns:
            ``d`` with shape ``(...)``.
        """
        o = check_batch(type(self).__name__, "obs", obs, 3)
        return np.hypot(o[..., 0], o[..., 1])

    # ------------------------------------------------------------------ scene
    def _point_above(self, x: float) -> NDArray[np.float64]:
        """The point at the band's centre along the wall's normal above the wall at ``x``."""
        h = 1e-2  # central difference over two 1 cm vertices: the smooth wall's slope
        slope = float((self.curve.y(x + h) - self.curve.y(x - h)) / (2.0 * h))
        normal = np.array([-slope, 1.0]) / math.hypot(slope, 1.0)
        return np.array([x, float(self.curve.y(x))]) + self.band_centre * normal

    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        spec = self._wall_spec
        self.curve = spec if isinstance(spec, Curve) else spec(self.np_random)
        noise = self.np_random.uniform(-self.position_noise, self.position_noise, size=2)
        self.start = self._point_above(self.start_x + float(noise[0]))
        self.goal = self._point_above(self.goal_x + float(noise[1]))
        for what, point in (("start", self.start), ("goal", self.goal)):
            if not self._inside(point):
                raise ValueError(
                    f"{type(self).__name__}: the {what} {point.tolist()} above wall "
                    f"{self.curve.name!r} lies outside the workspace {self.workspace}; "
                    "lower the wall or enlarge `workspace`."
                )

        # A fresh space per episode keeps episodes bit-for-bit reproducible.
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        pts = [tuple(p) for p in self.curve.points.tolist()]
        segments = []
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            seg = pymunk.Segment(space.static_body, a, b, 0.0)
            seg.friction = 0.0
            seg.elasticity = 0.0
            seg.filter = pymunk.ShapeFilter(categories=_WALL_CATEGORY)
            segments.append(seg)
        # Neighbours let the agent slide over vertices without catching on segment ends.
        for i, seg in enumerate(segments):
            prev_pt = pts[i - 1] if i > 0 else pts[i]
            next_pt = pts[i + 2] if i + 2 < len(pts) else pts[i + 1]
            seg.set_neighbors(prev_pt, next_pt)
        body = pymunk.Body(1.0, math.inf)
        body.position = (float(self.start[0]), float(self.start[1]))
        circle = pymunk.Circle(body, self.agent_radius)
        circle.friction = 0.0
        circle.elasticity = 0.0
        circle.filter = pymunk.ShapeFilter(categories=_AGENT_CATEGORY)
        space.add(*segments, body, circle)
        self._space, self._body = space, body
        self._trail = [(float(self.start[0]), float(self.start[1]))]

    def _simulate(self, action: NDArray[np.float64]) -> None:
        velocity = (
            float(action[0]) * self.max_step / self.dt,
            float(action[1]) * self.max_step / self.dt,
        )
        h = self.dt / self.substeps
        body, space = self._body, self._space
        for _ in range(self.substeps):
            # Re-imposed every substep: contacts remove only the part that pushes into the wall.
            body.velocity = velocity
            space.step(h)
        body.velocity = (0.0, 0.0)
        if self.render_mode is not None:
            self._trail.append(tuple(body.position))

    def _d_wall(self) -> float:
        hit = self._space.point_query_nearest(self._body.position, self._d_max, _WALL_FILTER)
        return self._d_max if hit is None else min(max(hit.distance, 0.0), self._d_max)

    def _observe(self) -> NDArray[np.float32]:
        x, y = self._body.position
        obs = np.array([x - self.goal[0], y - self.goal[1], self._d_wall()], dtype=np.float32)
        return np.clip(obs, self._obs_low, self._obs_high)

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
        canvas.circle(tuple(self._body.position), max(self.agent_radius, 0.015),
                      VIOLATION if violating else AGENT)
        if violating:
            canvas.frame(VIOLATION)
