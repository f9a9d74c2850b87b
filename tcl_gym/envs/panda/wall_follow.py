"""Wall following with a simulated Franka Panda: the paper's real wall-following setup.

See :class:`PandaWallFollowEnv`.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.base import FloatArray, check_number_tuple, check_numbers
from tcl_gym.envs.curves import Curve, CurveSpec, check_span, resolve_curve
from tcl_gym.envs.panda.base import (
    RGBA_BAND,
    RGBA_GOAL,
    RGBA_START,
    RGBA_TOOL,
    OperationalSpaceController,
    PandaEnv,
    add_box,
    compile_panda,
    load_panda_spec,
    mujoco,
    quat_from_axes,
    solve_ik,
)
from tcl_gym.envs.wall_follow import WALL_FAMILIES, WALL_VERTICES, WALL_X_RANGE, WallFollowTask

#: Box segments of the physical wall, laid along its arc at each reset.
WALL_SEGMENTS = 48
#: Length of each box (m): at least the arc length of one segment of the longest window.
_SEGMENT_LENGTH = 0.05
#: Thickness of the wall's boxes (m).
_WALL_THICKNESS = 0.04

#: Posture seed: the arm in its plane, the hand pointing down over the workspace.
_POSTURE_SEED = (0.0, 0.22, 0.0, -1.95, 0.0, 0.6, 0.79)


def polyline_distance(points: NDArray[np.float64], vertices: NDArray[np.float64]) -> FloatArray:
    """Distances from points to a polyline (to its segments, ends included), batched.

    Args:
        points: Shape ``(..., 2)``.
        vertices: The polyline, shape ``(N, 2)``.

    Returns:
        Distances, shape ``(...)``.
    """
    a, b = vertices[:-1], vertices[1:]
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=1), 1e-300)
    p = np.asarray(points, dtype=np.float64)[..., None, :]
    t = np.clip(np.sum((p - a) * ab, axis=-1) / length2, 0.0, 1.0)
    nearest = a + t[..., None] * ab
    return np.sqrt(np.min(np.sum((p - nearest) ** 2, axis=-1), axis=-1))


class PandaWallFollowEnv(WallFollowTask, PandaEnv):
    r"""A Franka Panda moves a tool along a curved wall to a goal, keeping its distance.

    ## Description

    The paper's real *wall-following* setup (Experimental Setup, "Qualitative Evaluations
    with a Real Robot"), simulated in MuJoCo: a 7-DoF Franka Emika Panda (gymnasium-robotics'
    meshes and chain) holds a stylus pointing down, whose tip (a sphere of radius
    ``agent_radius``) moves in a horizontal plane ``plane_height`` above the floor, beside
    a curved wall standing on the floor. The tip must reach the goal while keeping its
    distance to the wall within ``band``: the real setting ``(0.09, 0.11)`` m by default.

    Observations and actions are those of ``TCL/WallFollow-v0``, in the same units, so a
    policy trained there runs here unchanged: ``[x_rel, y_rel, d_wall]`` and a displacement
    ``max_step * action`` per 0.1 s step. The wall is the 2D env's curve ``y = f(x)`` laid
    on the floor: the task plane's ``x`` is world ``y`` (to the robot's left) and its ``y``
    points towards the robot (world ``-x``), with the wall on the far side of the tool. The
    task plane is placed so that the middle of the path between start and goal lies at
    ``(0.47, 0)`` m in front of the robot, where the arm reaches the whole path.

    Each action becomes an end-effector displacement target: the tip's target moves at
    constant speed from where the tip is to ``tip + max_step * action`` in the first
    ``move_time`` of the step, then holds; the target is clipped to the reachable box
    ``reach`` (world ``x0, x1, y0, y1``). The operational-space controller
    (:class:`~tcl_gym.envs.panda.base.OperationalSpaceController`: Jacobian transpose,
    gravity compensation, 1 kHz) tracks it with stiffness ``stiffness`` in the plane
    (velocity feed-forward, translational force capped at ``force_limit``, as the real
    robot's Cartesian impedance controllers do) and holds the height and, compliantly, the
    stylus' orientation: the Panda's wrist has 12 N m per joint, which a stiff orientation
    hold or an uncapped push against the wall saturates. Free motion lands within about
    10% of the commanded displacement (the arm's 4-9 kg of Cartesian inertia lag the first
    step from rest most), and the policy closes the loop on the observed position, as on
    the real robot. The wall is a chain of
    ``WALL_SEGMENTS`` boxes along the curve (mocap bodies placed at each reset), which the
    tip touches but cannot pass; ``d_wall`` is the exact distance from the tip's centre to
    the curve's polyline in the task plane, as in the 2D env. The boxes span the path
    ``+- 0.3`` m and ``reach``'s extent along the wall (so the tip cannot walk round an end
    of the wall); a wall whose polyline does not cover that, or longer than the boxes
    cover without gaps (2.4 m of arc), raises ``ValueError`` at reset.

    The workspace's bounds are physical: invisible planes, paired with the tip only, on the
    four sides of ``reach`` (``agent_radius`` outside it, so the tip's centre stops on its
    edge; absent with ``terminate_when_lost=True``) and a ceiling at the wall's top. The
    solver resolves them with the wall: pushed hard into the wall, sliding along it,
    the arm can lift the tip out of its plane (3.5 cm measured, with or without the force
    cap), up to ``wall_height - agent_radius`` and never over the wall.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, as ``TCL/WallFollow-v0``; clipped.

    | Num | Action | Min | Max | Unit |
    |-----|--------|-----|-----|------|
    | 0 | displacement target along the wall's ``x`` | -1 | 1 | ``max_step`` m (0.04 m) |
    | 1 | displacement target along the wall's ``y`` (away from it) | -1 | 1 | ``max_step`` m |

    ## Observation Space

    ``Box(3,)`` float32, with the 2D env's default bounds (so that a policy's input
    normalisation carries over):

    | Num | Observation | Min | Max | Unit |
    |-----|-------------|-----|-----|------|
    | 0 | ``x_rel = x_tip - x_goal`` (task plane) | -2.48 | 2.48 | m |
    | 1 | ``y_rel = y_tip - y_goal`` | -1.88 | 1.88 | m |
    | 2 | ``d_wall``, tip centre to the wall's curve | 0 | 3.08 | m |

    ## Rewards

    ``r_E = 1[d <= 0.01] - 0.1 d 1[d > 0.01]``, ``d = ||(x_rel, y_rel)||`` (the paper's);
    ``info["reward_goal"]`` and ``info["reward_distance"]`` sum to it.

    ## Cost

    ``c_E = 1[d_wall < band[0] or d_wall > band[1]]``, band ``(0.09, 0.11)`` m (the paper's
    real setting), in ``info["cost"]`` and :meth:`cost`.

    ## Starting State

    As in the 2D env: start and goal at the band's centre along the wall's normal, above
    ``x = start_x + u_s`` and ``x = goal_x + u_g``, ``u ~ U[-position_noise,
    position_noise]``; ``wall="sinusoidal"`` draws its wall at each reset. The arm is placed
    at the start by inverse kinematics, at rest. A start or goal outside ``reach`` raises
    ``ValueError``.

    ## Episode End

    * The task is lost (``info["lost"]``) when the tip is more than 2 cm outside ``reach``.
      With ``terminate_when_lost=True`` that ends the episode (``terminated``); by default
      the target is clipped to ``reach`` and ``reach``'s sides stop the tip (within the
      contacts' give, under 1 mm), and episodes run on.
    * ``truncated`` after T = 100 steps (the registry's time limit).

    ## Arguments

    | Argument | Type | Default | Meaning |
    |----------|------|---------|---------|
    | ``render_mode`` | ``str \| None`` | ``None`` | ``"rgb_array"`` or ``"human"`` |
    | ``terminate_when_lost`` | ``bool`` | ``False`` | end the episode when the tip leaves reach |
    | ``wall`` | see below | ``"sinusoidal"`` | the wall |
    | ``band`` | ``tuple[float, float]`` | ``(0.09, 0.11)`` | allowed ``d_wall`` (m; paper, real) |
    | ``max_step`` | ``float`` | 0.04 | displacement per unit action (m), as in 2D |
    | ``start_x`` | ``float`` | -0.4 | x of the start's foot point on the wall (m) |
    | ``goal_x`` | ``float`` | 0.4 | x of the goal's foot point on the wall (m) |
    | ``position_noise`` | ``float`` | 0.03 | half-range of both foot points' x (m) |
    | ``agent_radius`` | ``float`` | 0.015 | radius of the tip (m), ``< band[0]`` |
    | ``plane_height`` | ``float`` | 0.15 | height of the tip's plane (m) |
    | ``wall_height`` | ``float`` | 0.2 | m, ``> plane_height + agent_radius`` |
    | ``move_time`` | ``float`` | 0.07 | time the target takes to move, of the 0.1 s step (s) |
    | ``stiffness`` | ``float`` | 4000.0 | controller stiffness in the plane (N/m) |
    | ``force_limit`` | ``float`` | 30.0 | cap on the controller's translational force (N) |
    | ``hold_stiffness`` | ``float`` | 2000.0 | stiffness of the height (N/m) |
    | ``hold_rot_stiffness`` | ``float`` | 15.0 | stiffness of the stylus' orientation (N m/rad) |
    | ``joint_damping`` | ``float`` | 0.1 | viscous friction of each arm joint (N m s/rad) |
    | ``armature`` | ``float`` | 0.1 | reflected rotor inertia of each arm joint (kg m^2) |
    | ``reach`` | 4 ``float`` | ``(0.25, 0.65, -0.5, 0.5)`` | reachable tip box (m, world) |
    | ``render_width`` | ``int`` | 480 | pixels |
    | ``render_height`` | ``int`` | 360 | pixels |

    ``wall`` takes what ``TCL/WallFollow-v0`` takes: ``"sinusoidal"`` (the paper's test
    family ``y = A sin^2(pi x) + B cos(pi x / 2)``, ``A, B ~ U[0.1, 0.3]`` per reset),
    ``"demo"`` (``y = 0.25 cos(pi x / 2)``), a callable ``y = f(x)``, an ``(N, 2)``
    polyline or a :class:`~tcl_gym.envs.curves.Curve`, so new wall shapes need no code
    change. The 2D env's start and goal at ``x = -+0.9`` lie beyond the Panda's reach, so
    the path here spans ``x in [-0.4, 0.4]``: the family's walls there are a valley
    between two rises (the 2D demonstrations' wall, a single hump, is new ground).

    ## Measured

    The scripted experts' success and violation rates and the env's speed are measured
    in the documentation (``docs/environments/experts.md``, ``throughput.md``), with the
    commands that give them.

    ## Version History

    * v0: initial version. ``copy.deepcopy`` and ``pickle`` copies replay the original
      exactly (after ``reset(seed=)`` and mid-episode).
    """

    trajectory_scenario: ClassVar[str | None] = "sinusoidal"
    scenarios: ClassVar[dict[str, dict[str, Any]]] = {
        "sinusoidal": {},
        "sinusoidal-reverse": {"start_x": 0.4, "goal_x": -0.4},
        "demo": {"wall": "demo"},
    }

    #: Control step (s) and physics steps per control step.
    dt: float = 0.1
    substeps: int = 100
    #: Length of the stylus beyond the hand's fingers (m).
    stylus_length: float = 0.14
    #: Where the middle of the path is placed (world ``x, y``, m).
    path_centre: ClassVar[tuple[float, float]] = (0.47, 0.0)

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        terminate_when_lost: bool = False,
        wall: CurveSpec = "sinusoidal",
        band: tuple[float, float] = (0.09, 0.11),
        max_step: float = 0.04,
        start_x: float = -0.4,
        goal_x: float = 0.4,
        position_noise: float = 0.03,
        agent_radius: float = 0.015,
        plane_height: float = 0.15,
        wall_height: float = 0.2,
        move_time: float = 0.07,
        stiffness: float = 4000.0,
        force_limit: float = 30.0,
        hold_stiffness: float = 2000.0,
        hold_rot_stiffness: float = 15.0,
        joint_damping: float = 0.1,
        armature: float = 0.1,
        reach: tuple[float, float, float, float] = (0.25, 0.65, -0.5, 0.5),
        render_width: int = 480,
        render_height: int = 360,
    ) -> None:
        super().__init__(render_mode, terminate_when_lost, render_width, render_height)
        name = type(self).__name__
        self._wall_spec = resolve_curve(
            wall, what="wall", families=WALL_FAMILIES, x_range=WALL_X_RANGE, n=WALL_VERTICES
        )
        self._set_path_args(band, max_step, start_x, goal_x, position_noise, agent_radius)
        check_numbers(
            name,
            positive={
                "move_time": move_time,
                "stiffness": stiffness,
                "force_limit": force_limit,
                "hold_stiffness": hold_stiffness,
                "hold_rot_stiffness": hold_rot_stiffness,
                "plane_height": plane_height,
                "wall_height": wall_height,
            },
            non_negative={
                "joint_damping": joint_damping,
                "armature": armature,
            },
        )
        if not move_time < self.dt:
            raise ValueError(f"{name}: move_time must lie in (0, {self.dt}) s, got {move_time}.")
        x0, x1, y0, y1 = check_number_tuple(name, "reach", reach, 4)
        if not (x0 < x1 and y0 < y1):
            raise ValueError(
                f"{name}: reach must be (x_min, x_max, y_min, y_max) with min < max, got {reach}."
            )
        if not plane_height + agent_radius < wall_height:
            raise ValueError(
                f"{name}: plane_height + agent_radius ({plane_height + agent_radius!r}) must be "
                f"below wall_height ({wall_height!r}), or the tip passes over the wall."
            )
        self.plane_height = float(plane_height)
        self.wall_height = float(wall_height)
        self.move_time = float(move_time)
        self.stiffness = float(stiffness)
        self.force_limit = float(force_limit)
        self.hold_stiffness = float(hold_stiffness)
        self.hold_rot_stiffness = float(hold_rot_stiffness)
        self.joint_damping = float(joint_damping)
        self.armature = float(armature)
        self.reach = (x0, x1, y0, y1)

        # The 2D env's default bounds: a policy's observation normalisation carries over.
        high = np.array([2.48, 1.88, 3.08], dtype=np.float32)
        low = np.array([-high[0], -high[1], 0.0], dtype=np.float32)
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._obs_low = low.astype(np.float64)
        self._obs_high = high.astype(np.float64) * (1 - 1e-6)

        self.curve: Curve = Curve(np.array([[-1.0, 0.0], [1.0, 0.0]]), name="unset")
        self.start = np.zeros(2)
        self.goal = np.zeros(2)
        self.origin = np.zeros(2)  # world (x, y) of the task plane's origin
        self._build()

    # ------------------------------------------------------------------ scene building
    def _build(self) -> None:
        spec = load_panda_spec(keep_hand=True)
        spec.worldbody.add_camera(
            name="front", pos=[1.45, 0.0, 1.05], xyaxes=[0.0, 1.0, 0.0, -0.6, 0.0, 0.8], fovy=45.0
        )
        link7 = spec.body("panda0_link7")
        # The stylus, held between the (fixed) fingers along the flange's axis.
        hand_quat = [0.92388, 0.0, 0.0, -0.382683]  # the hand's yaw on the flange
        stylus = link7.add_body(name="stylus", pos=[0.0, 0.0, 0.19], quat=hand_quat)
        length = self.stylus_length
        stylus.add_geom(
            name="stylus",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[0.0, 0.0, 0.0, 0.0, 0.0, length],
            size=[0.006, 0.0, 0.0],
            mass=0.03,
            contype=0,
            conaffinity=0,
            rgba=list(RGBA_TOOL),
        )
        stylus.add_geom(
            name="tip",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[self.agent_radius, 0.0, 0.0],
            pos=[0.0, 0.0, length],
            mass=0.01,
            friction=[0.0, 0.005, 0.0001],  # frictionless: the tip slides along the wall
            # Contacts with the wall come from explicit pairs below, outside the
            # broad phase: checking a sphere against each box is cheaper than sorting them.
            contype=0,
            conaffinity=0,
            rgba=list(RGBA_TOOL),
        )
        stylus.add_site(name="tcp", pos=[0.0, 0.0, length], size=[0.004, 0.004, 0.004])
        # The floor stops the tip too (a pair, as the tip is outside the broad phase).
        spec.add_pair(geomname1="tip", geomname2="floor", condim=1, solref=[0.002, 1.0])
        # The workspace's bounds hold the tip through the solver, with the wall: invisible
        # planes facing inwards, a ceiling at the wall's top (so that no push lifts the tip
        # over the wall) and, unless leaving ends the episode, the four sides of `reach`
        # agent_radius outside it (so the tip's centre stops on reach's edges).
        r = self.agent_radius
        x0, x1, y0, y1 = self.reach
        bounds = [("ceiling", (0.0, 0.0, self.wall_height), (1, 0, 0), (0, 0, -1))]
        if not self.terminate_when_lost:
            bounds += [
                ("reach_x0", (x0 - r, 0.0, 0.0), (0, 1, 0), (1, 0, 0)),
                ("reach_x1", (x1 + r, 0.0, 0.0), (0, 1, 0), (-1, 0, 0)),
                ("reach_y0", (0.0, y0 - r, 0.0), (1, 0, 0), (0, 1, 0)),
                ("reach_y1", (0.0, y1 + r, 0.0), (1, 0, 0), (0, -1, 0)),
            ]
        for bound, pos, x_axis, normal in bounds:
            spec.worldbody.add_geom(
                name=bound,
                type=mujoco.mjtGeom.mjGEOM_PLANE,
                size=[3.0, 3.0, 0.05],
                pos=list(pos),
                quat=quat_from_axes(x_axis, normal).tolist(),
                contype=0,
                conaffinity=0,
                group=3,  # not drawn
                rgba=[0.0, 0.0, 0.0, 0.0],
            )
            spec.add_pair(geomname1="tip", geomname2=bound, condim=1, solref=[0.002, 1.0])
        half = [0.5 * _SEGMENT_LENGTH, 0.5 * _WALL_THICKNESS, 0.5 * self.wall_height]
        for i in range(WALL_SEGMENTS):
            body = spec.worldbody.add_body(name=f"wall{i}", mocap=True, pos=[2.0, 0.0, 0.0])
            body.add_geom(
                name=f"wall{i}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=half,
                contype=0,
                conaffinity=0,
                rgba=[0.18, 0.18, 0.2, 1.0],
            )
            # Stiff contact (time constant 2 ms, twice the physics step): the controller
            # pushes the tip with up to stiffness * max_step = 160 N, and MuJoCo's default
            # soft contact would let it sink through the wall's 4 cm.
            spec.add_pair(geomname1="tip", geomname2=f"wall{i}", condim=1, solref=[0.002, 1.0])
        self.model, self.data = compile_panda(
            spec, joint_damping=self.joint_damping, armature=self.armature
        )
        model = self.model
        self._tcp = int(model.site("tcp").id)
        self._highlight_geoms = [int(model.geom("tip").id), int(model.geom("stylus").id)]
        self._wall_mocap = np.array(
            [model.body_mocapid[model.body(f"wall{i}").id] for i in range(WALL_SEGMENTS)]
        )
        # The stylus points down; its frame's x along world x.
        self._down = np.array([0.0, 1.0, 0.0, 0.0])  # quaternion of diag(1, -1, -1)
        self._down_mat = np.diag([1.0, -1.0, -1.0])
        k, kh, kr = self.stiffness, self.hold_stiffness, self.hold_rot_stiffness
        # Damping critical at the arm's typical Cartesian inertia (about 5 kg, 0.4 kg m^2).
        d, dh, dr = (2.0 * math.sqrt(g * m) for g, m in ((k, 5.0), (kh, 5.0), (kr, 0.4)))
        self.controller = OperationalSpaceController(
            model,
            self.data,
            "tcp",
            stiffness=[k, k, kh, kr, kr, kr],
            damping=[d, d, dh, dr, dr, dr],
            posture=_POSTURE_SEED,
            force_limit=self.force_limit,
        )
        centre = np.array([*self.path_centre, self.plane_height])
        self._posture, _ = solve_ik(
            model, self.data, self._tcp, centre, self._down_mat, np.array(_POSTURE_SEED)
        )
        self.controller.posture = self._posture

    # ------------------------------------------------------------------ frames
    def to_world(self, p: Any) -> FloatArray:
        """Task-plane points ``(..., 2)`` to world ``(x, y)``: task ``x`` is world ``y``."""
        q = np.asarray(p, dtype=np.float64)
        return np.stack([self.origin[0] - q[..., 1], self.origin[1] + q[..., 0]], axis=-1)

    def to_task(self, w: Any) -> FloatArray:
        """World ``(x, y)`` points ``(..., 2)`` to the task plane (inverse of ``to_world``)."""
        q = np.asarray(w, dtype=np.float64)
        return np.stack([q[..., 1] - self.origin[1], self.origin[0] - q[..., 0]], axis=-1)

    # ------------------------------------------------------------------ scene
    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        self._draw_wall_and_path(self.np_random)
        # Place the task plane so that the path's bounding box is centred in front of the
        # robot: observations are relative, so where the wall stands is free.
        lo, hi = sorted((self.start[0], self.goal[0]))
        xs = np.linspace(lo, hi, 41)
        ys = np.concatenate([self.curve.y(xs) + self.band_centre, [self.start[1], self.goal[1]]])
        cx, cy = 0.5 * (lo + hi), 0.5 * (float(ys.min()) + float(ys.max()))
        self.origin = np.array([self.path_centre[0] + cy, self.path_centre[1] - cx])
        for what, point in (("start", self.start), ("goal", self.goal)):
            if not self._inside(self.to_world(point)):
                raise ValueError(
                    f"{type(self).__name__}: the {what} of wall {self.curve.name!r} lies at "
                    f"{self.to_world(point).round(3).tolist()} (world x, y), outside the "
                    f"Panda's reach {self.reach}; use a flatter wall or start_x/goal_x "
                    "closer together."
                )
        # The wall spans the path and reach's extent along it (task x = world y - origin y),
        # so that the tip cannot walk round one of its ends.
        margin = self.agent_radius + 0.02
        x_lo = min(lo - 0.3, self.reach[2] - self.origin[1] - margin)
        x_hi = max(hi + 0.3, self.reach[3] - self.origin[1] + margin)
        check_span(
            self.curve,
            (x_lo, x_hi),
            owner=type(self).__name__,
            what="wall",
            why="the path +- 0.3 m and reach's extent along the wall",
        )
        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        self._place_wall(x_lo, x_hi)
        target = np.array([*self.to_world(self.start), self.plane_height])
        solve_ik(model, data, self._tcp, target, self._down_mat, self._posture)
        mujoco.mj_forward(model, data)

    def _place_wall(self, x_lo: float, x_hi: float) -> None:
        """Lay the box segments along the curve between ``x_lo`` and ``x_hi`` (task)."""
        # Equal arc lengths, so that the fixed-length boxes cover the curve evenly.
        xs = np.linspace(x_lo, x_hi, 400)
        pts = np.stack([xs, self.curve.y(xs)], axis=1)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        if arc[-1] > WALL_SEGMENTS * _SEGMENT_LENGTH:
            raise ValueError(
                f"{type(self).__name__}: wall {self.curve.name!r} is {arc[-1]:.3g} m long over "
                f"x in [{x_lo:.3g}, {x_hi:.3g}], longer than its {WALL_SEGMENTS} boxes of "
                f"{_SEGMENT_LENGTH} m cover without gaps; use a flatter wall or a smaller "
                "`reach`."
            )
        s = np.linspace(0.0, arc[-1], WALL_SEGMENTS + 1)
        ends = np.stack([np.interp(s, arc, pts[:, 0]), np.interp(s, arc, pts[:, 1])], axis=1)
        a, b = ends[:-1], ends[1:]
        tangent = (b - a) / np.linalg.norm(b - a, axis=1, keepdims=True)
        normal = np.stack([-tangent[:, 1], tangent[:, 0]], axis=1)  # towards the tool's side
        # The box's face on the curve, its body behind it (away from the tool).
        centre = 0.5 * (a + b) - 0.5 * _WALL_THICKNESS * normal
        world = self.to_world(centre)
        # Yaw of the task tangent in the world: task x is world y, so add 90 degrees.
        yaw = np.arctan2(tangent[:, 1], tangent[:, 0]) + 0.5 * math.pi
        data = self.data
        data.mocap_pos[self._wall_mocap, 0] = world[:, 0]
        data.mocap_pos[self._wall_mocap, 1] = world[:, 1]
        data.mocap_pos[self._wall_mocap, 2] = 0.5 * self.wall_height
        data.mocap_quat[self._wall_mocap] = np.stack(
            [np.cos(0.5 * yaw), np.zeros_like(yaw), np.zeros_like(yaw), np.sin(0.5 * yaw)], axis=1
        )
        self._band_segments = (a, b, normal)

    def _simulate(self, action: NDArray[np.float64]) -> None:
        data, tcp = self.data, self._tcp
        start = data.site_xpos[tcp, :2].copy()
        step_task = self.max_step * action
        end = start + np.array([-step_task[1], step_task[0]])  # task to world directions
        if not self.terminate_when_lost:
            x0, x1, y0, y1 = self.reach
            end = np.array([min(max(end[0], x0), x1), min(max(end[1], y0), y1)])
        delta = end - start
        target = np.array([start[0], start[1], self.plane_height])
        velocity = np.zeros(6)
        duration = self.move_time
        h = self.model.opt.timestep
        for i in range(self.substeps):
            # The target moves at constant speed, with its velocity as feed-forward.
            tau = min(1.0, (i + 1) * h / duration)
            target[:2] = start + tau * delta
            velocity[:2] = delta / duration if tau < 1.0 else 0.0
            self._physics_step(target, self._down, None, velocity)
        mujoco.mj_forward(self.model, data)

    def _tip_task(self) -> FloatArray:
        return self.to_task(self.data.site_xpos[self._tcp, :2])

    def _observe(self) -> NDArray[np.float32]:
        p = self._tip_task()
        d_wall = float(polyline_distance(p, self.curve.points))
        raw = np.array([p[0] - self.goal[0], p[1] - self.goal[1], d_wall])
        return np.clip(raw, self._obs_low, self._obs_high).astype(np.float32)

    def _inside(self, world_xy: Any) -> bool:
        x0, x1, y0, y1 = self.reach
        return bool(x0 <= world_xy[0] <= x1 and y0 <= world_xy[1] <= y1)

    def _is_lost(self) -> bool:
        # Reach's sides hold the tip unless leaving ends the episode; then the clipped target
        # keeps it in `reach` up to the controller's overshoot, which 2 cm of tolerance keeps
        # from counting as leaving it.
        x, y = self.data.site_xpos[self._tcp, :2]
        x0, x1, y0, y1 = self.reach
        tol = 0.02
        return not (x0 - tol <= x <= x1 + tol and y0 - tol <= y <= y1 + tol)

    def _extra_info(self) -> dict[str, Any]:
        return {"wall": self.curve.name}

    # ------------------------------------------------------------------ rendering
    def _decorate(self, scene: Any) -> None:
        z = self.plane_height
        a, b, normal = self._band_segments
        mid = 0.5 * (a + b) + self.band_centre * normal
        # A little longer than the wall's segments: the band's outer edge is longer.
        half_len = 0.6 * np.linalg.norm(b - a, axis=1)
        half_w = 0.5 * (self.band[1] - self.band[0])
        world = self.to_world(mid)
        tangent_world = self.to_world(b) - self.to_world(a)
        for i in range(len(mid)):
            tx, ty = tangent_world[i] / np.linalg.norm(tangent_world[i])
            mat = np.array([[tx, -ty, 0.0], [ty, tx, 0.0], [0.0, 0.0, 1.0]])
            add_box(
                scene, (world[i, 0], world[i, 1], z), (half_len[i], half_w, 0.001), RGBA_BAND, mat
            )
        for point, rgba in ((self.start, RGBA_START), (self.goal, RGBA_GOAL)):
            w = self.to_world(point)
            add_box(scene, (w[0], w[1], z), (0.012, 0.012, 0.012), rgba)
