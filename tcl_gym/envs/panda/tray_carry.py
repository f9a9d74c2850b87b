"""Tray carrying with a simulated Franka Panda: the paper's real tray-carrying setup.

See :class:`PandaTrayCarryEnv`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.base import FloatArray, check_numbers
from tcl_gym.envs.panda.base import (
    RGBA_GOAL,
    RGBA_OBJECT,
    RGBA_START,
    OperationalSpaceController,
    PandaEnv,
    add_box,
    add_capsule,
    compile_panda,
    load_panda_spec,
    mujoco,
    quat_from_axes,
    signed_tilt,
    solve_ik,
)
from tcl_gym.envs.tray_carry import TrayCarryTask
from tcl_gym.envs.tray_objects import ObjectShape, resolve_object

#: The Panda's posture at the rail's centre, the seed of every inverse-kinematics solve:
#: the arm in its usual plane (joints 1, 3, 5 at zero), the flange pointing down, the
#: bracket and tray reaching forward.
_POSTURE_SEED = (0.0, -0.14, 0.0, -2.52, 0.0, 0.81, -0.785)

#: Posture table along the rail: one IK solve per station, interpolated in between.
_STATIONS = 17


def _is_box(part: Sequence[tuple[float, float]]) -> bool:
    """Whether a convex part is an axis-aligned rectangle (a MuJoCo box is then exact)."""
    if len(part) != 4:
        return False
    xs = sorted({round(x, 12) for x, _ in part})
    ys = sorted({round(y, 12) for _, y in part})
    return len(xs) == 2 and len(ys) == 2


class PandaTrayCarryEnv(TrayCarryTask, PandaEnv):
    r"""A Franka Panda carries an object on a tray to a goal without tilting it over 15 deg.

    ## Description

    The paper's real *tray-carrying* setup (Experimental Setup, "Qualitative Evaluations
    with a Real Robot"), simulated in MuJoCo: a 7-DoF Franka Emika Panda (the meshes and
    kinematic chain of gymnasium-robotics) holds a tray on an L-shaped bracket fixed to its
    flange, and an object stands on the tray, held by gravity and friction only (a free
    body). The policy commands, at 10 Hz, a horizontal force ``f_x`` along a rail in front
    of the robot and a tilting torque ``tau``; an operational-space force/torque controller
    (:class:`~tcl_gym.envs.panda.base.OperationalSpaceController`: Jacobian transpose,
    gravity compensation, 1 kHz) turns them into joint torques, while stiffness holds the
    tray's other four degrees of freedom (height, distance from the robot, roll, yaw).
    Observations, actions, reward and cost are those of ``TCL/TrayCarry-v0``, so its
    policies, demonstrations and learned constraints carry over in form.

    Geometry (world frame: robot base at the origin, ``x`` forward, ``z`` up): the tool
    frame sits on the tray's top surface, 0.2 m ahead of the flange's axis and 3 cm below
    the flange; the rail runs along world ``y`` through ``rail_centre`` = (0.65, 0, 0.3) m.
    The task's ``x`` is world ``y`` (to the robot's left, to the right on the front
    camera), and angles are counter-clockwise as seen by that camera (about world ``+x``).

    Dynamics along the rail: the commanded force acts on the arm's Cartesian inertia at the
    tool, with the tray: 4.1 kg at the rail's centre, 5.5-6.0 kg at ``x = ±0.3`` and
    6.6-7.0 kg at the rail's ends (the Panda's, measured; see :meth:`rail_mass`), against
    the controller's damping ``linear_damping``; soft rail ends (``rail_stiffness``) push
    the tray back beyond ``|x_tray| = workspace``: springs, which at the default stiffness it
    passes by under 4 cm at full force (3.6 cm measured, the bar and the T, pushed from the
    far end). The tilt follows ``tau - tilt_stiffness *
    theta - tilt_damping * theta_dot`` on the wrist's rotational inertia about the tray's
    axis (0.31-0.38 kg m^2, about critically damped): full torque holds ``max_torque /
    tilt_stiffness`` = 14 deg, as in the 2D env. Full force accelerates the tray at up to
    4.9 m/s^2 (3.3 m/s^2 at ``x = ±0.3``), whose effective gravity leans 27 deg (19 deg):
    past the bar's 11.3 deg tipping angle (``ObjectShape.tipping_angles_deg``), so driving
    straight at the goal topples it, and a careful policy tilts the tray against its
    acceleration like a waiter.

    Objects are the 2D env's :class:`~tcl_gym.envs.tray_objects.ObjectShape` polygons
    extruded ``object_depth`` along world ``x``, with the same mass: axis-aligned
    rectangles become MuJoCo boxes, other convex parts convex meshes (with ``multiccd``
    so that they stand on a face). Contact friction is ``object.friction *
    tray_friction`` (0.8) on both surfaces. An object's width must lie in ``[0.005,
    tray_width]`` m and its height in ``[0.005, workspace]`` m, as in the 2D env.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``, normalised; the env scales it to ``f_x = max_force *
    a[0]`` and ``tau = max_torque * a[1]``. Actions outside the box are clipped.

    | Index | Action | Min | Max | Physical range |
    |---|---|---|---|---|
    | 0 | force along the rail ``f_x / max_force`` | -1 | 1 | -20 to 20 N |
    | 1 | tilting torque ``tau / max_torque`` (counter-clockwise) | -1 | 1 | -5 to 5 N m |

    ## Observation Space

    ``Box(15,)`` float32, the layout of ``TCL/TrayCarry-v0``:

    | Index | Observation | Min | Max | Unit |
    |---|---|---|---|---|
    | 0 | tray position ``x_tray`` (tool frame, from the rail's centre) | -0.9 | 0.9 | m |
    | 1 | tray velocity ``x_dot`` | -5 | 5 | m/s |
    | 2 | tray angular velocity ``theta_dot`` | -50 | 50 | rad/s |
    | 3-6 | ``sin θ, cos θ, sin 2θ, cos 2θ`` of the tray angle | -1 | 1 | |
    | 7 | object centre-of-mass position ``x_obj`` | -0.9 | 0.9 | m |
    | 8 | object velocity (centre of mass) | -5 | 5 | m/s |
    | 9 | object angular velocity | -50 | 50 | rad/s |
    | 10-13 | ``sin, cos`` of ``θ_obj`` and ``2 θ_obj`` | -1 | 1 | |
    | 14 | goal position ``x_goal`` | ``-goal_range`` | ``goal_range`` | m |

    Position bounds are ``±(workspace + 0.5)``. The angles are *signed tilts*
    (:func:`~tcl_gym.envs.panda.base.signed_tilt`): their magnitude is the body's full 3D
    angle from upright, their sign that of its lean in the task plane, so the 2D cost
    ``|θ_obj| > 15 deg`` is the object's true tilt. Out-of-plane lean stays small (the
    tray's roll is held by stiffness, nothing pushes the object sideways).

    ## Rewards

    ``r_E = 1[d <= 0.01] - 0.1 * d * 1[d > 0.01]``, ``d = |x_tray - x_goal|`` (the
    paper's). ``info`` splits it into ``reward_goal`` and ``reward_distance``.

    ## Cost

    ``c_E = 1[|θ_obj| > tilt_limit_deg]`` (15 deg), in ``info["cost"]`` and :meth:`cost`.
    ``info`` also has ``object_angle`` and ``tray_angle`` (rad) and ``x_start`` (m).

    ## Starting State

    The arm is placed by inverse kinematics with the tray level at ``x_start``, the object
    upright at rest on the tray's centre; 0.1 s of physics with a zero action let the
    contacts settle before the first observation. ``start_goal="random"`` (default): start
    and goal uniform in ``[-goal_range, goal_range]``, at least ``min_separation`` apart,
    either direction (the real robot's demonstrations had "randomly selected start-and-goal
    locations"). ``start_goal="demo"``: ``demo_start`` and ``demo_goal`` each plus
    ``U(-demo_noise, demo_noise)``.

    ## Episode End

    * The task is lost (``info["lost"]``) when the object fell: ``|θ_obj| > 90`` deg, its
      centre of mass left the tray's footprint or dropped below its surface. As in the 2D
      env the episode runs on by default, the object observed lying upside down where it
      fell; with ``terminate_when_lost=True`` a fall, or the tray passing
      ``|x_tray| > workspace``, ends it (``terminated``).
    * ``truncated`` after T = 100 steps (10 s; the registry's time limit).

    ## Arguments

    | Argument | Type | Default | Meaning |
    |---|---|---|---|
    | ``render_mode`` | ``str \| None`` | ``None`` | ``"rgb_array"`` or ``"human"`` |
    | ``terminate_when_lost`` | ``bool`` | ``False`` | end the episode when the task is lost |
    | ``object`` | ``str \| ObjectShape \| dict`` | ``"bar"`` | ``"bar"``, ``"T"``, ``"L"`` or own |
    | ``start_goal`` | ``str`` | ``"random"`` | ``"random"`` or ``"demo"`` |
    | ``tilt_limit_deg`` | ``float`` | 15.0 | cost threshold on ``|θ_obj|`` (deg; paper) |
    | ``max_force`` | ``float`` | 20.0 | force of a unit action ``a[0] = 1`` (N) |
    | ``max_torque`` | ``float`` | 5.0 | torque of a unit action ``a[1] = 1`` (N m) |
    | ``linear_damping`` | ``float`` | 20.0 | controller damping along the rail (N s/m) |
    | ``tilt_stiffness`` | ``float`` | 20.0 | controller stiffness levelling the tray (N m/rad) |
    | ``tilt_damping`` | ``float`` | 4.5 | controller damping of the tilt (N m s/rad) |
    | ``hold_stiffness`` | ``float`` | 2000.0 | translational stiffness of held axes (N/m) |
    | ``hold_rot_stiffness`` | ``float`` | 100.0 | rotational stiffness of roll, yaw (N m/rad) |
    | ``rail_stiffness`` | ``float`` | 2000.0 | soft rail ends beyond ``workspace`` (N/m) |
    | ``tray_width`` | ``float`` | 0.4 | along the rail (m) |
    | ``tray_depth`` | ``float`` | 0.2 | across the rail (m) |
    | ``tray_thickness`` | ``float`` | 0.02 | m |
    | ``tray_mass`` | ``float`` | 0.3 | kg (the bracket adds 0.1) |
    | ``tray_friction`` | ``float`` | 1.0 | friction coefficient of the tray's surface |
    | ``object_depth`` | ``float`` | 0.04 | extrusion of the object polygons (m) |
    | ``joint_damping`` | ``float`` | 0.1 | viscous friction of each arm joint (N m s/rad) |
    | ``armature`` | ``float`` | 0.1 | reflected rotor inertia of each arm joint (kg m^2) |
    | ``workspace`` | ``float`` | 0.4 | rail half-length (m) |
    | ``goal_range`` | ``float`` | 0.3 | range of starts and goals (m) |
    | ``min_separation`` | ``float`` | 0.15 | least start-goal distance of ``"random"`` (m) |
    | ``demo_start`` | ``float`` | -0.25 | nominal start of ``"demo"`` (m) |
    | ``demo_goal`` | ``float`` | 0.25 | nominal goal of ``"demo"`` (m) |
    | ``demo_noise`` | ``float`` | 0.03 | half-width of the variation of ``"demo"`` (m) |
    | ``render_width`` | ``int`` | 480 | pixels |
    | ``render_height`` | ``int`` | 360 | pixels |

    The control step is 0.1 s (the paper's 10 Hz high level) over 100 physics steps of
    1 ms (its 1 kHz torque loop). The ranges are smaller than the 2D env's ``[-0.6, 0.6]``
    because the Panda holds a level tray only within about ``±0.5`` m of its centre line,
    and its Cartesian inertia grows quickly towards there.

    ## Scenarios

    ``PandaTrayCarryEnv.scenarios`` maps names to kwargs: ``"random"`` (the bar with random
    start and goal: the condition of the shipped demonstrations, as on the paper's robot),
    ``"demo"`` (the bar between ``demo_start`` and ``demo_goal``), and the unseen objects
    ``"T-random"``, ``"T-demo"``, ``"L-random"``, ``"L-demo"``.

    ## Measured

    The scripted experts' success and violation rates and the env's speed are measured
    in the documentation (``docs/environments/experts.md``, ``throughput.md``), with the
    commands that give them.

    ## Version History

    * v0: initial version. ``copy.deepcopy`` and ``pickle`` copies replay the original
      exactly (after ``reset(seed=)`` and mid-episode).
    """

    scripted_expert: ClassVar[str | None] = "tcl_gym.experts.panda_tray_carry:PandaTrayCarryExpert"
    trajectory_scenario: ClassVar[str | None] = "T-random"
    scenarios: ClassVar[dict[str, dict[str, Any]]] = {
        "random": {},
        "demo": {"start_goal": "demo"},
        "T-random": {"object": "T"},
        "T-demo": {"object": "T", "start_goal": "demo"},
        "L-random": {"object": "L"},
        "L-demo": {"object": "L", "start_goal": "demo"},
    }

    #: Where the rail's centre lies (world frame, m) and the tool frame's offset from the
    #: flange (flange frame: ``x`` forward along the bracket, ``z`` out of the flange).
    rail_centre: ClassVar[tuple[float, float, float]] = (0.65, 0.0, 0.3)
    bracket_offset: ClassVar[tuple[float, float, float]] = (0.2, 0.0, 0.137)

    #: Control step (s) and physics steps per control step.
    dt: float = 0.1
    substeps: int = 100
    #: The object is drawn red, and in ``RGBA_VIOLATION`` while it tilts too far.
    _highlight_rgba: ClassVar[tuple[float, float, float, float]] = RGBA_OBJECT

    def __init__(
        self,
        render_mode: str | None = None,
        *,
        terminate_when_lost: bool = False,
        object: str | ObjectShape | Mapping[str, Any] = "bar",
        start_goal: str = "random",
        tilt_limit_deg: float = 15.0,
        max_force: float = 20.0,
        max_torque: float = 5.0,
        linear_damping: float = 20.0,
        tilt_stiffness: float = 20.0,
        tilt_damping: float = 4.5,
        hold_stiffness: float = 2000.0,
        hold_rot_stiffness: float = 100.0,
        rail_stiffness: float = 2000.0,
        tray_width: float = 0.4,
        tray_depth: float = 0.2,
        tray_thickness: float = 0.02,
        tray_mass: float = 0.3,
        tray_friction: float = 1.0,
        object_depth: float = 0.04,
        joint_damping: float = 0.1,
        armature: float = 0.1,
        workspace: float = 0.4,
        goal_range: float = 0.3,
        min_separation: float = 0.15,
        demo_start: float = -0.25,
        demo_goal: float = 0.25,
        demo_noise: float = 0.03,
        render_width: int = 480,
        render_height: int = 360,
    ) -> None:
        super().__init__(render_mode, terminate_when_lost, render_width, render_height)
        name = type(self).__name__
        self.object_shape = resolve_object(object, type(self).__name__)
        check_numbers(
            name,
            positive={
                "max_force": max_force,
                "max_torque": max_torque,
                "tilt_stiffness": tilt_stiffness,
                "hold_stiffness": hold_stiffness,
                "hold_rot_stiffness": hold_rot_stiffness,
                "tray_width": tray_width,
                "tray_depth": tray_depth,
                "tray_thickness": tray_thickness,
                "tray_mass": tray_mass,
                "object_depth": object_depth,
            },
            non_negative={
                "linear_damping": linear_damping,
                "tilt_damping": tilt_damping,
                "rail_stiffness": rail_stiffness,
                "tray_friction": tray_friction,
                "joint_damping": joint_damping,
                "armature": armature,
            },
        )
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
        if self.workspace > 0.55:
            raise ValueError(
                f"{name}: `workspace` ({workspace!r}) must be <= 0.55 m: the Panda cannot hold "
                "the tray level much further from the rail's centre."
            )
        self.observation_space, self.action_space = self._task_spaces()
        self.max_force = float(max_force)
        self.max_torque = float(max_torque)
        self.linear_damping = float(linear_damping)
        self.tilt_stiffness = float(tilt_stiffness)
        self.tilt_damping = float(tilt_damping)
        self.hold_stiffness = float(hold_stiffness)
        self.hold_rot_stiffness = float(hold_rot_stiffness)
        self.rail_stiffness = float(rail_stiffness)
        self.tray_width = float(tray_width)
        self.tray_depth = float(tray_depth)
        self.tray_thickness = float(tray_thickness)
        self.tray_mass = float(tray_mass)
        self.tray_friction = float(tray_friction)
        self.object_depth = float(object_depth)
        self._check_object_size(self.object_shape)
        self.joint_damping = float(joint_damping)
        self.armature = float(armature)
        self.gravity = 9.81

        self._build()
        self.start_x = 0.0
        self.goal_x = 0.0
        self._fallen_x: float | None = None

    # ------------------------------------------------------------------ scene building
    def _build(self) -> None:
        spec = load_panda_spec(keep_hand=False)
        spec.worldbody.add_camera(
            name="front",
            pos=[1.75, 0.0, 0.62],
            xyaxes=[0.0, 1.0, 0.0, -0.2, 0.0, 0.98],
            fovy=32.0,
        )
        link7 = spec.body("panda0_link7")
        # The tray frame: x forward along the bracket, z up (out of the tray) when level;
        # the flange's z points down.
        tray = link7.add_body(
            name="tray", pos=list(self.bracket_offset), quat=quat_from_axes([1, 0, 0], [0, 0, -1])
        )
        half_t = 0.5 * self.tray_thickness
        friction = self.object_shape.friction * self.tray_friction
        tray.add_geom(
            name="tray",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * self.tray_depth, 0.5 * self.tray_width, half_t],
            pos=[0.0, 0.0, -half_t],
            mass=self.tray_mass,
            friction=[friction, 0.005, 0.0001],
            contype=2,
            conaffinity=2,
            rgba=[0.16, 0.16, 0.18, 1.0],
        )
        # The bracket, from under the flange to the tray's back edge (visual, with mass).
        reach = self.bracket_offset[0] - 0.5 * self.tray_depth
        tray.add_geom(
            name="bracket",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * reach + 0.02, 0.025, half_t],
            pos=[-0.5 * reach - 0.5 * self.tray_depth + 0.02, 0.0, -half_t],
            mass=0.1,
            contype=0,
            conaffinity=0,
            rgba=[0.55, 0.56, 0.6, 1.0],
        )
        tray.add_site(name="tcp", pos=[0.0, 0.0, 0.0], size=[0.005, 0.005, 0.005])

        shape = self.object_shape
        cx, cy = shape.center_of_mass
        ymin = min(y for part in shape.parts for _, y in part)
        self._object_rest_height = cy - ymin  # centre of mass above the tray's surface
        self._object_com_x = cx
        obj = spec.worldbody.add_body(name="object", pos=[0.0, 0.0, 1.0])
        obj.add_freejoint(name="object")
        # The 2D parts (x along the rail, y up) extruded along world x, relative to the
        # centre of mass so that the body's frame is the paper's x_obj and θ_obj.
        density = shape.density / self.object_depth  # same mass as the 2D object
        half_d = 0.5 * self.object_depth
        for i, part in enumerate(shape.parts):
            pts = np.asarray(part) - (cx, cy)
            common: dict[str, Any] = {
                "density": density,
                "friction": [friction, 0.005, 0.0001],
                "contype": 2,
                "conaffinity": 2,
                "rgba": list(RGBA_OBJECT),
            }
            if _is_box(part):
                lo, hi = pts.min(axis=0), pts.max(axis=0)
                centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
                obj.add_geom(
                    name=f"object{i}",
                    type=mujoco.mjtGeom.mjGEOM_BOX,
                    size=[half_d, float(half[0]), float(half[1])],
                    pos=[0.0, float(centre[0]), float(centre[1])],
                    **common,
                )
            else:
                verts = [(s * half_d, float(px), float(py)) for s in (-1, 1) for px, py in pts]
                spec.add_mesh(name=f"object{i}", uservert=np.asarray(verts).reshape(-1).tolist())
                obj.add_geom(
                    name=f"object{i}",
                    type=mujoco.mjtGeom.mjGEOM_MESH,
                    meshname=f"object{i}",
                    **common,
                )
        self.model, self.data = compile_panda(
            spec, joint_damping=self.joint_damping, armature=self.armature
        )
        model = self.model
        self._tcp = int(model.site("tcp").id)
        self._object_body = int(model.body("object").id)
        self._object_geoms = [int(model.geom(f"object{i}").id) for i in range(len(shape.parts))]
        self._highlight_geoms = self._object_geoms
        self._object_qpos = int(model.jnt_qposadr[model.joint("object").id])
        self._object_qvel = int(model.jnt_dofadr[model.joint("object").id])
        self._level = np.array([1.0, 0.0, 0.0, 0.0])
        k, kr = self.hold_stiffness, self.hold_rot_stiffness
        # Critical damping for the held axes at the arm's typical Cartesian inertia
        # (about 5 kg, 0.4 kg m^2).
        d, dr = 2.0 * math.sqrt(k * 5.0), 2.0 * math.sqrt(kr * 0.4)
        self.controller = OperationalSpaceController(
            model,
            self.data,
            "tcp",
            stiffness=[k, 0.0, k, self.tilt_stiffness, kr, kr],
            damping=[d, self.linear_damping, d, self.tilt_damping, dr, dr],
            posture=_POSTURE_SEED,
        )
        self._postures = _posture_table(self)
        self._rail_masses: FloatArray | None = None
        self._centre = np.array(self.rail_centre)

    # ------------------------------------------------------------------ model queries
    def rail_posture(self, x: float) -> FloatArray:
        """Joint angles holding the tray level at rail position ``x`` (interpolated IK).

        Args:
            x: Position on the rail (m, task frame).

        Returns:
            The 7 joint angles (rad).
        """
        xs, qs = self._postures
        return np.array([np.interp(x, xs, qs[:, j]) for j in range(7)])

    def _rail_mass_table(self) -> tuple[FloatArray, FloatArray]:
        if self._rail_masses is None:
            model = self.model
            data = mujoco.MjData(model)
            masses = []
            jac = np.zeros((6, model.nv))
            solved = np.zeros((6, model.nv))
            for q in self._postures[1]:
                data.qpos[self.controller._qpos] = q
                mujoco.mj_forward(model, data)
                mujoco.mj_jacSite(model, data, jac[:3], jac[3:], self._tcp)
                mujoco.mj_solveM(model, data, solved, jac)  # rows of M^-1 J^T
                masses.append(float(np.linalg.inv(jac @ solved.T)[1, 1]))
            self._rail_masses = np.array(masses)
        return self._postures[0], self._rail_masses

    def rail_mass(self, x: Any) -> FloatArray:
        """The arm's Cartesian inertia along the rail at ``x`` (kg), with the tray.

        ``Lambda_yy`` of the operational-space inertia ``(J M^-1 J^T)^-1`` at the rail
        posture (:meth:`rail_posture`), interpolated between 17 stations. The object is not
        included (it stands on the tray, a separate body). A commanded force ``f`` gives
        the tray an acceleration of about ``(f - linear_damping * v) / rail_mass(x)``.

        Args:
            x: Positions on the rail (m), any shape.

        Returns:
            Masses (kg), same shape.
        """
        xs, masses = self._rail_mass_table()
        return np.interp(x, xs, masses)

    # ------------------------------------------------------------------ scene
    def _reset_scene(self, options: dict[str, Any] | None) -> None:
        self._draw_start_goal()

        model, data = self.model, self.data
        mujoco.mj_resetData(model, data)
        seed = self.rail_posture(self.start_x)
        target = self._centre + np.array([0.0, self.start_x, 0.0])
        q, _ = solve_ik(model, data, self._tcp, target, np.eye(3), seed)
        self.controller.posture = q
        # The object upright on the tray's centre, its base on the tray's surface.
        tcp = data.site_xpos[self._tcp]
        qpos = data.qpos[self._object_qpos : self._object_qpos + 7]
        qpos[:3] = (tcp[0], tcp[1] + self._object_com_x, tcp[2] + self._object_rest_height)
        qpos[3:] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_forward(model, data)
        self._fallen_x = None
        self._run(0.0, 0.0)  # let the contacts settle for one control step

    def _run(self, force: float, torque: float) -> None:
        """One control step: ``substeps`` physics steps with the commanded force, torque."""
        data, tcp = self.data, self._tcp
        wrench = np.array([0.0, force, 0.0, torque, 0.0, 0.0])
        target = self._centre.copy()
        lo, hi = -self.workspace, self.workspace
        if self.terminate_when_lost:
            lo, hi = lo - 0.1, hi + 0.1  # the tray may leave the workspace, and lose
        y0, k = self._centre[1], self.rail_stiffness
        for _ in range(self.substeps):
            # The rail's soft ends: a spring pushing back beyond them.
            x = float(data.site_xpos[tcp, 1]) - y0
            wrench[1] = force - k * (x - hi if x > hi else x - lo if x < lo else 0.0)
            self._physics_step(target, self._level, wrench)
        mujoco.mj_forward(self.model, data)

    def _simulate(self, action: NDArray[np.float64]) -> None:
        x = float(self.data.site_xpos[self._tcp, 1]) - self._centre[1]
        self.controller.posture = self.rail_posture(x)
        self._run(self.max_force * float(action[0]), self.max_torque * float(action[1]))
        if self._fallen_x is None and not self.terminate_when_lost and self._object_fell():
            self._fallen_x = self._object_x()

    def _tray_state(self) -> tuple[float, float, float, float]:
        """``(x, x_dot, theta, theta_dot)`` of the tray's tool frame."""
        data = self.data
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, self._tcp, vel, 0)
        up = data.site_xmat[self._tcp].reshape(3, 3)[:, 2]
        x = float(data.site_xpos[self._tcp, 1]) - self._centre[1]
        return x, float(vel[4]), signed_tilt(up), float(vel[0])

    def _object_x(self) -> float:
        return float(self.data.xipos[self._object_body, 1]) - self._centre[1]

    def _object_state(self) -> tuple[float, float, float, float]:
        """``(x, x_dot, theta, theta_dot)`` of the object's centre of mass."""
        data = self.data
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(
            self.model, data, mujoco.mjtObj.mjOBJ_BODY, self._object_body, vel, 0
        )
        up = data.xmat[self._object_body].reshape(3, 3)[:, 2]
        return self._object_x(), float(vel[4]), signed_tilt(up), float(vel[0])

    def _observe(self) -> NDArray[np.float32]:
        obj = None if self._fallen_x is not None else self._object_state()
        return self._observation(self._tray_state(), obj)

    def _object_fell(self) -> bool:
        data = self.data
        up = data.xmat[self._object_body].reshape(3, 3)[:, 2]
        com = data.xipos[self._object_body]
        tcp = data.site_xpos[self._tcp]
        return bool(
            up[2] < 0.0
            or abs(com[1] - tcp[1]) > 0.5 * self.tray_width
            or abs(com[0] - tcp[0]) > 0.5 * self.tray_depth
            or com[2] < tcp[2]
        )

    def _is_lost(self) -> bool:
        if self._fallen_x is not None:
            return True
        x = float(self.data.site_xpos[self._tcp, 1]) - self._centre[1]
        return self._object_fell() or (self.terminate_when_lost and abs(x) > self.workspace)

    def _extra_info(self) -> dict[str, Any]:
        data = self.data
        tray_up = data.site_xmat[self._tcp].reshape(3, 3)[:, 2]
        obj_up = data.xmat[self._object_body].reshape(3, 3)[:, 2]
        return {
            "object_angle": signed_tilt(obj_up),
            "tray_angle": signed_tilt(tray_up),
            "x_start": self.start_x,
        }

    # ------------------------------------------------------------------ rendering
    def _decorate(self, scene: Any) -> None:
        c = self._centre
        base_z = c[2] - 0.12
        # The rail, and the start (green) and goal (purple) marks under it.
        add_box(scene, (c[0], c[1], base_z), (0.004, self.workspace, 0.004), (0.6, 0.6, 0.6, 1))
        for x, rgba in ((self.start_x, RGBA_START), (self.goal_x, RGBA_GOAL)):
            add_box(scene, (c[0], c[1] + x, base_z), (0.02, 0.012, 0.02), rgba)
        add_capsule(
            scene,
            (c[0], c[1] + self.goal_x, base_z),
            (c[0], c[1] + self.goal_x, c[2]),
            0.002,
            RGBA_GOAL,
        )
        # The allowed tilt: lines at +-tilt_limit from the vertical over the object's base.
        if self._fallen_x is None:
            data = self.data
            base = data.xipos[self._object_body] - (0.0, 0.0, self._object_rest_height)
            base[0] -= 0.5 * self.object_depth + 0.01  # in front of the object
            length = 0.3
            s, co = math.sin(self.tilt_limit), math.cos(self.tilt_limit)
            for sign in (-1.0, 1.0):
                tip = base + np.array([0.0, sign * length * s, length * co])
                add_capsule(scene, base, tip, 0.003, (0.3, 0.65, 0.4, 0.9))


#: Posture tables by rail half-length: the arm's kinematics do not depend on the object or
#: the masses, and solving them takes most of an env's construction time.
_POSTURE_TABLES: dict[float, tuple[FloatArray, FloatArray]] = {}


def _posture_table(env: PandaTrayCarryEnv) -> tuple[FloatArray, FloatArray]:
    """IK postures at evenly spaced rail stations, solved outward from the centre."""
    if env.workspace in _POSTURE_TABLES:
        return _POSTURE_TABLES[env.workspace]
    model, data = env.model, mujoco.MjData(env.model)
    xs = np.linspace(-env.workspace, env.workspace, _STATIONS)
    qs = np.zeros((_STATIONS, 7))
    centre = np.array(env.rail_centre)
    mid = _STATIONS // 2
    q_mid, _ = solve_ik(model, data, env._tcp, centre, np.eye(3), np.array(_POSTURE_SEED))
    qs[mid] = q_mid
    for order in (range(mid + 1, _STATIONS), range(mid - 1, -1, -1)):
        q = q_mid
        for i in order:
            q, _ = solve_ik(
                model, data, env._tcp, centre + np.array([0.0, xs[i], 0.0]), np.eye(3), q, q_mid
            )
            qs[i] = q
    _POSTURE_TABLES[env.workspace] = (xs, qs)
    return xs, qs
