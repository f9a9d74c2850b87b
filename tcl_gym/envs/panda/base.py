"""What the Franka Panda environments share: the MJCF builder, the controller, rendering.

* :func:`load_panda_spec` builds the scene: the package's top-level ``scene.xml`` includes
  the Panda fragments that gymnasium-robotics ships (meshes, links, joints), located without
  importing gymnasium-robotics; the environment then adds its tool and objects through
  MuJoCo's ``MjSpec`` API and compiles it with :func:`compile_panda`.
* :class:`OperationalSpaceController` is the paper's real-robot controller: an
  operational-space force/torque controller using the Jacobian transpose, with gravity
  compensation, run at every 1 ms physics step under a 10 Hz policy.
* :class:`PandaEnv` is the :class:`~tcl_gym.envs.base.ConstrainedEnv` base of both Panda
  environments: physics loop, inverse kinematics for the start pose and MuJoCo offscreen
  rendering.

MuJoCo is an optional dependency (``pip install "tcl-rl[mujoco]"``); this module raises an
:class:`ImportError` naming that extra when it, or gymnasium-robotics' assets, are missing.
"""

from __future__ import annotations

import importlib.resources
import importlib.util
import math
import os
import pathlib
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.base import ConstrainedEnv

#: How to install what the Panda environments need.
INSTALL_HINT = 'pip install "tcl-rl[mujoco]"'

try:
    import mujoco
except ImportError as _exc:  # pragma: no cover - exercised in a subprocess by the tests
    raise ImportError(
        f"The Panda environments need MuJoCo, which is not installed: {INSTALL_HINT} "
        "(it also installs gymnasium-robotics, whose Panda meshes they use)."
    ) from _exc

FloatArray = NDArray[np.float64]

#: The Panda's joints and their torque limits (N m, Franka's datasheet; the ``ctrlrange``
#: of the motors in ``scene.xml``).
ARM_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))
TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])

#: Where gymnasium-robotics keeps the Panda fragments, inside its package.
_FRANKA_SUBDIR = ("envs", "assets", "kitchen_franka", "franka_assets")
_FRANKA_FILES = ("assets.xml", "chain.xml")

#: The palette of the 2D renderings (tcl_gym.envs.rendering), as MuJoCo RGBA.
RGBA_GOAL = (150 / 255, 60 / 255, 200 / 255, 0.8)
RGBA_START = (60 / 255, 170 / 255, 80 / 255, 0.8)
RGBA_OBJECT = (210 / 255, 40 / 255, 40 / 255, 1.0)
RGBA_VIOLATION = (1.0, 140 / 255, 0.0, 1.0)
RGBA_BAND = (120 / 255, 200 / 255, 140 / 255, 0.45)
RGBA_TOOL = (0.25, 0.25, 0.28, 1.0)


def franka_assets_dir() -> pathlib.Path:
    """The folder of gymnasium-robotics' Panda fragments (``assets.xml``, ``chain.xml``).

    It is found with :func:`importlib.util.find_spec`, which locates the package without
    running it: importing ``gymnasium_robotics`` (as ``importlib.resources.files`` would)
    registers its hundred environments and prints a notice.

    Returns:
        The absolute path of ``gymnasium_robotics/envs/assets/kitchen_franka/franka_assets``.

    Raises:
        ImportError: gymnasium-robotics is not installed, or ships no Panda fragments.
    """
    try:
        spec = importlib.util.find_spec("gymnasium_robotics")
    except (ImportError, ValueError):  # ValueError: a None placeholder in sys.modules
        spec = None
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(
            "The Panda environments use the Panda meshes of gymnasium-robotics, which is not "
            f"installed: {INSTALL_HINT}."
        )
    root = pathlib.Path(next(iter(spec.submodule_search_locations))).joinpath(*_FRANKA_SUBDIR)
    missing = [name for name in _FRANKA_FILES if not (root / name).is_file()]
    if missing:
        raise ImportError(
            f"gymnasium-robotics at {root.parent.parent.parent} has no Panda fragments "
            f"{missing} in {root}; install a version that does: {INSTALL_HINT}."
        )
    return root


def load_panda_spec(*, keep_hand: bool) -> Any:
    """The Panda scene as an editable ``mujoco.MjSpec``, before the environment's parts.

    Edits made to gymnasium-robotics' fragments, all through the spec:

    * mesh files are re-pointed at ``franka_assets/meshes`` (MuJoCo resolves an included
      fragment's mesh paths against the fragment's folder and drops its ``meshdir``);
    * the arm's collision meshes keep their masses but collide with nothing
      (``contype = conaffinity = 0``): tools and objects have their own geoms, and arm
      contacts would cost time without being part of either task;
    * ``keep_hand=True`` keeps the hand with its fingers fixed (their slide joints are
      removed); ``keep_hand=False`` removes the hand and fingers, leaving the bare flange.

    Args:
        keep_hand: Whether to keep the Panda hand.

    Returns:
        The spec (``mujoco.MjSpec``).
    """
    root = franka_assets_dir()
    template = importlib.resources.files("tcl_gym.envs.panda").joinpath("scene.xml").read_text()
    spec = mujoco.MjSpec.from_string(template.replace("FRANKA_ASSETS", root.as_posix()))
    meshes = root / "meshes"
    for mesh in spec.meshes:
        path = pathlib.Path(mesh.file)
        if not path.is_file():
            mesh.file = (meshes / path.relative_to(root)).as_posix()
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype = 0
            geom.conaffinity = 0
    link7 = spec.body("panda0_link7")
    fingers = [spec.body("panda0_leftfinger"), spec.body("panda0_rightfinger")]
    if keep_hand:
        for finger in fingers:
            for joint in list(finger.joints):
                spec.delete(joint)
    else:
        for finger in fingers:
            spec.delete(finger)
        for geom in list(link7.geoms):
            if geom.meshname.startswith("hand"):
                spec.delete(geom)
    return spec


def compile_panda(spec: Any, *, joint_damping: float, armature: float) -> tuple[Any, Any]:
    """Compile ``spec`` and set the arm's joint damping and armature.

    gymnasium-robotics' classes give the arm joints the damping of its position-servo
    kitchen (100 N m s/rad on joints 1-4), which would swamp a torque controller; these
    values replace it.

    Args:
        spec: The scene (``mujoco.MjSpec``).
        joint_damping: Viscous friction of each arm joint (N m s/rad).
        armature: Reflected rotor inertia of each arm joint (kg m^2).

    Returns:
        ``(model, data)``.
    """
    model = spec.compile()
    assert np.array_equal(model.actuator_ctrlrange[:7, 1], TORQUE_LIMITS), "scene.xml motors"
    dofs = arm_dofs(model)
    model.dof_damping[dofs] = joint_damping
    model.dof_armature[dofs] = armature
    data = mujoco.MjData(model)
    # The armature enters constants computed at compile time (e.g. dof_invweight0).
    mujoco.mj_setConst(model, data)
    return model, data


def arm_dofs(model: Any) -> NDArray[np.intp]:
    """Indices of the seven arm joints' degrees of freedom in ``qvel``."""
    return np.array([model.jnt_dofadr[model.joint(name).id] for name in ARM_JOINTS])


def arm_qpos(model: Any) -> NDArray[np.intp]:
    """Indices of the seven arm joints' positions in ``qpos``."""
    return np.array([model.jnt_qposadr[model.joint(name).id] for name in ARM_JOINTS])


def quat_from_axes(x_axis: Sequence[float], z_axis: Sequence[float]) -> FloatArray:
    """The unit quaternion of the frame with the given x and z axes (``y = z x x``)."""
    x = np.asarray(x_axis, dtype=np.float64)
    z = np.asarray(z_axis, dtype=np.float64)
    mat = np.stack([x, np.cross(z, x), z], axis=1)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, mat.reshape(-1))
    return quat


def rotation_error(target: FloatArray, current: FloatArray) -> FloatArray:
    """Rotation vector (axis times angle, world frame) turning ``current`` into ``target``.

    Args:
        target: Target rotation matrix (3, 3).
        current: Current rotation matrix (3, 3).

    Returns:
        ``log(target current^T)`` as a 3-vector (rad).
    """
    err = target @ current.T
    skew = 0.5 * np.array([err[2, 1] - err[1, 2], err[0, 2] - err[2, 0], err[1, 0] - err[0, 1]])
    s = math.sqrt(float(skew @ skew))
    c = 0.5 * (err[0, 0] + err[1, 1] + err[2, 2] - 1.0)
    angle = math.atan2(s, c)
    # angle / sin(angle) -> 1 for small angles; errors never approach 180 deg here.
    return skew * (angle / s if s > 1e-12 else 1.0)


class OperationalSpaceController:
    r"""The paper's operational-space force/torque controller (Jacobian transpose).

    At every physics step (1 kHz) it commands the joint torques

    .. code-block:: text

        F   = K (x_d - x) + D (v_d - v) + F_cmd                (6: force, torque; world)
        tau = J^T F + N K_q (q_0 - q) - N D_q q_dot + g(q, q_dot)

    ``J`` is the 6 x 7 Jacobian of the tool frame (the ``site``), ``x`` and ``v`` its pose
    and twist, ``K`` and ``D`` diagonal stiffness and damping along the world axes (a zero
    stiffness leaves that direction force-controlled by ``F_cmd``), and the rotation error
    is the rotation vector of ``R_d R^T``. ``N = I - J^T (J J^T)^{-1} J`` keeps the arm's
    redundant (elbow) motion near the posture ``q_0`` without a static force on the tool,
    and ``g`` is MuJoCo's ``qfrc_bias`` (gravity, Coriolis and centrifugal torques): the
    gravity compensation that a Panda's firmware adds to every torque command. The motors'
    ``ctrlrange`` clips the torques to the Panda's joint limits. There is no inertia
    shaping: a commanded force accelerates the tool as the arm's Cartesian inertia at that
    posture dictates, as on the real robot.

    Args:
        model: The ``mujoco.MjModel``.
        data: The ``mujoco.MjData``.
        site: Name of the tool-frame site.
        stiffness: ``K``, 6 values ``(x, y, z, rx, ry, rz)`` (N/m, N m/rad).
        damping: ``D``, 6 values (N s/m, N m s/rad).
        posture: ``q_0``, the 7 joint angles the null space is pulled to (rad).
        nullspace_stiffness: ``K_q`` (N m/rad).
        nullspace_damping: ``D_q`` (N m s/rad).
        force_limit: Largest norm of the translational part of ``F`` (N); none by default.
        gravity_compensation: Add ``g(q, q_dot)``; only a test turns it off, to show that
            the force tracking needs it.
    """

    def __init__(
        self,
        model: Any,
        data: Any,
        site: str,
        *,
        stiffness: Sequence[float],
        damping: Sequence[float],
        posture: Sequence[float],
        nullspace_stiffness: float = 10.0,
        nullspace_damping: float = 2.0,
        force_limit: float = math.inf,
        gravity_compensation: bool = True,
    ) -> None:
        self.model = model
        self.data = data
        self.site_id = int(model.site(site).id)
        dofs, qpos_ids = arm_dofs(model), arm_qpos(model)
        # The arm's joints come first in the chain, so its dofs and qpos are contiguous:
        # slices (views) instead of fancy indexing keep the 1 kHz loop cheap.
        assert np.array_equal(dofs, np.arange(dofs[0], dofs[0] + 7)), "arm dofs not contiguous"
        assert np.array_equal(qpos_ids, np.arange(qpos_ids[0], qpos_ids[0] + 7))
        self._dof = slice(int(dofs[0]), int(dofs[0]) + 7)
        self._qpos = slice(int(qpos_ids[0]), int(qpos_ids[0]) + 7)
        self.stiffness = np.asarray(stiffness, dtype=np.float64).copy()
        self.damping = np.asarray(damping, dtype=np.float64).copy()
        if self.stiffness.shape != (6,) or self.damping.shape != (6,):
            raise ValueError(
                "OperationalSpaceController: `stiffness` and `damping` need 6 values each "
                f"(x, y, z, rx, ry, rz), got shapes {self.stiffness.shape} and "
                f"{self.damping.shape}."
            )
        self.nullspace_stiffness = float(nullspace_stiffness)
        self.posture = np.asarray(posture, dtype=np.float64)
        self.nullspace_damping = float(nullspace_damping)
        self.force_limit = float(force_limit)
        self.gravity_compensation = bool(gravity_compensation)
        self._jac = np.zeros((6, model.nv))
        self._jjt = np.zeros((6, 6))
        self._solved = np.zeros(6)
        self._quat = np.zeros(4)
        self._quat_target = np.zeros(4)
        self._rotvec = np.zeros(3)
        self._error = np.zeros(6)
        self._stack = np.zeros((7, 2))
        self._bind_views()

    #: The attributes that are views into ``self.data``: a copy rebuilds them.
    _VIEWS: ClassVar[tuple[str, ...]] = ("_qvel", "_qpos_view", "_bias", "_xpos", "_xmat")

    def _bind_views(self) -> None:
        # Views into MjData's buffers (fixed for the data's life): reading them through
        # the attributes would build a new array at every access, 1000 times a second.
        data = self.data
        self._qvel = data.qvel[self._dof]
        self._qpos_view = data.qpos[self._qpos]
        self._bias = data.qfrc_bias[self._dof]
        self._xpos = data.site_xpos[self.site_id]
        self._xmat = data.site_xmat[self.site_id]

    def __getstate__(self) -> dict[str, Any]:
        """The state without the views into ``data`` (copied, they would alias the old one)."""
        return {k: v for k, v in self.__dict__.items() if k not in self._VIEWS}

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore the state and view the (copied) ``data``, as ``copy`` and ``pickle`` do."""
        self.__dict__.update(state)
        self._bind_views()

    @property
    def posture(self) -> FloatArray:
        """``q_0``, the joint angles the null space is pulled to (rad)."""
        return self._posture

    @posture.setter
    def posture(self, value: Any) -> None:
        q0 = np.asarray(value, dtype=np.float64).copy()
        if q0.shape != (7,):
            raise ValueError(
                f"OperationalSpaceController: `posture` needs 7 joint angles, got shape {q0.shape}."
            )
        self._posture = q0
        self._posture_force = self.nullspace_stiffness * q0

    def jacobian(self) -> FloatArray:
        """The 6 x 7 tool Jacobian (linear rows first) at the current state (a view)."""
        jac = self._jac
        mujoco.mj_jacSite(self.model, self.data, jac[:3], jac[3:], self.site_id)
        return jac[:, self._dof]

    def torques(
        self,
        pos_target: FloatArray,
        rot_target: FloatArray,
        wrench: FloatArray | None = None,
        vel_target: FloatArray | None = None,
    ) -> FloatArray:
        """Joint torques for the current state (positions and velocities must be current).

        Args:
            pos_target: Target tool position ``x_d`` (m, world).
            rot_target: Target tool orientation as a unit quaternion ``(w, x, y, z)``.
            wrench: Feed-forward force and torque ``F_cmd`` (6, N and N m, world).
            vel_target: Target twist ``v_d`` (6, m/s and rad/s, world); zero if ``None``.

        Returns:
            The 7 joint torques (N m), before the motors' clipping.
        """
        jac_full = self._jac
        mujoco.mj_jacSite(self.model, self.data, jac_full[:3], jac_full[3:], self.site_id)
        jac = jac_full[:, self._dof]
        qvel = self._qvel
        error = self._error
        error[:3] = pos_target - self._xpos
        # Rotation error in the world frame: MuJoCo's quaternion difference is in the tool
        # frame (q * quat(r) = q_d), so rotate it out.
        xmat = self._xmat
        mujoco.mju_mat2Quat(self._quat, xmat)
        mujoco.mju_subQuat(self._rotvec, rot_target, self._quat)
        error[3:] = xmat.reshape(3, 3) @ self._rotvec
        # Null-space posture torque (projected below): pull to q_0, damp the joints.
        posture = self._posture_force - self.nullspace_stiffness * self._qpos_view
        posture -= self.nullspace_damping * qvel
        # One product gives the tool's twist and J posture.
        self._stack[:, 0] = qvel
        self._stack[:, 1] = posture
        both = jac @ self._stack
        force = self.stiffness * error - self.damping * both[:, 0]
        if vel_target is not None:
            force += self.damping * vel_target
        if wrench is not None:
            force += wrench
        if self.force_limit < math.inf:
            # Cap the translational force, as Cartesian impedance controllers on the real
            # robot do: a target deep inside an obstacle must not saturate the wrist.
            norm = math.sqrt(float(force[:3] @ force[:3]))
            if norm > self.force_limit:
                force[:3] *= self.force_limit / norm
        # N t = t - J^T (J J^T)^-1 J t, with MuJoCo's Cholesky: faster than numpy.linalg for
        # a 6 x 6 system solved 1000 times per simulated second.
        jjt = self._jjt
        np.matmul(jac, jac.T, out=jjt)
        jjt.flat[::7] += 1e-6  # regularised: J J^T is singular at a singular posture
        mujoco.mju_cholFactor(jjt, 0.0)
        mujoco.mju_cholSolve(self._solved, jjt, both[:, 1])
        tau = jac.T @ (force - self._solved) + posture
        if self.gravity_compensation:
            tau += self._bias
        return tau


def solve_ik(
    model: Any,
    data: Any,
    site_id: int,
    pos: FloatArray,
    rot: FloatArray,
    q_init: FloatArray,
    posture: FloatArray | None = None,
    *,
    iterations: int = 300,
    tolerance: float = 1e-9,
) -> tuple[FloatArray, float]:
    """Joint angles putting the site at ``pos`` with orientation ``rot`` (damped least squares).

    Deterministic; writes the arm's ``qpos`` and leaves the kinematics of the result in
    ``data``.

    Args:
        model: The ``mujoco.MjModel``.
        data: The ``mujoco.MjData`` (its arm ``qpos`` is overwritten).
        site_id: The site's id.
        pos: Target position (m, world).
        rot: Target orientation (3 x 3).
        q_init: Initial guess (7, rad).
        posture: Joint angles the redundancy is pulled towards (defaults to ``q_init``).
        iterations: Largest number of iterations.
        tolerance: Stop when the squared pose error falls below it.

    Returns:
        ``(q, error)``: the joint angles and the remaining pose error (m and rad combined).
    """
    qpos_ids, dofs = arm_qpos(model), arm_dofs(model)
    low = model.jnt_range[[model.joint(n).id for n in ARM_JOINTS], 0] + 1e-3
    high = model.jnt_range[[model.joint(n).id for n in ARM_JOINTS], 1] - 1e-3
    q = np.clip(np.asarray(q_init, dtype=np.float64), low, high)
    rest = q.copy() if posture is None else np.asarray(posture, dtype=np.float64)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    error = np.zeros(6)
    for _ in range(iterations):
        data.qpos[qpos_ids] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        error[:3] = pos - data.site_xpos[site_id]
        error[3:] = rotation_error(rot, data.site_xmat[site_id].reshape(3, 3))
        if float(error @ error) < tolerance:
            break
        mujoco.mj_jacSite(model, data, jacp, jacr, site_id)
        jac = np.vstack([jacp[:, dofs], jacr[:, dofs]])
        jjt = jac @ jac.T + 1e-4 * np.eye(6)
        step = jac.T @ np.linalg.solve(jjt, error)
        pull = 0.1 * (rest - q)
        step += pull - jac.T @ np.linalg.solve(jjt, jac @ pull)
        largest = float(np.max(np.abs(step)))
        if largest > 0.2:  # small steps keep the iteration on one branch of solutions
            step *= 0.2 / largest
        q = np.clip(q + step, low, high)
    data.qpos[qpos_ids] = q
    mujoco.mj_kinematics(model, data)
    return q, float(np.sqrt(error @ error))


def make_renderer(model: Any, width: int, height: int, env_name: str) -> Any:
    """A ``mujoco.Renderer``, or a ``RuntimeError`` that names the fix.

    Args:
        model: The ``mujoco.MjModel``.
        width: Image width (pixels).
        height: Image height (pixels).
        env_name: The environment's name, for the error message.

    Returns:
        The renderer.
    """
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:
        backend = os.environ.get("MUJOCO_GL", "") or "the default (glfw, needs a display)"
        raise RuntimeError(
            f"{env_name}: MuJoCo found no usable OpenGL backend for offscreen rendering "
            f"(MUJOCO_GL={backend}): {exc}. On a machine without a display set "
            "MUJOCO_GL=egl (works with Mesa's software llvmpipe, no GPU needed) or "
            "MUJOCO_GL=osmesa (needs the libosmesa6 package) in the environment *before* "
            "mujoco is imported, e.g. `MUJOCO_GL=egl python train.py`."
        ) from exc


def signed_tilt(up: FloatArray) -> float:
    """Angle of a body's up axis from the vertical, signed by its lean in the task plane.

    The task plane is the world's ``y-z`` plane (task ``x`` = world ``y``, up = ``z``); a
    counter-clockwise turn in it, seen from ``+x``, is positive (the 2D environments'
    convention). The magnitude is the full 3D tilt ``arccos(up_z)``, so that ``|angle|``
    is the object's tilt from upright whichever way it leans.

    Args:
        up: The body's up axis in world coordinates (unit 3-vector).

    Returns:
        The signed tilt (rad), in ``[-pi, pi]``.
    """
    tilt = math.acos(min(1.0, max(-1.0, float(up[2]))))
    return -tilt if up[1] > 0.0 else tilt


def add_capsule(scene: Any, start: Any, end: Any, radius: float, rgba: Sequence[float]) -> None:
    """Append a capsule from ``start`` to ``end`` to a ``mujoco.MjvScene`` (visual only)."""
    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(
        geom,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        np.zeros(3),
        np.zeros(3),
        np.eye(3).reshape(-1),
        np.asarray(rgba, dtype=np.float32),
    )
    mujoco.mjv_connector(
        geom,
        mujoco.mjtGeom.mjGEOM_CAPSULE,
        radius,
        np.asarray(start, dtype=np.float64),
        np.asarray(end, dtype=np.float64),
    )
    scene.ngeom += 1


def add_box(scene: Any, pos: Any, size: Any, rgba: Sequence[float], mat: Any | None = None) -> None:
    """Append a box (half-sizes ``size``) to a ``mujoco.MjvScene`` (visual only)."""
    if scene.ngeom >= scene.maxgeom:
        return
    mujoco.mjv_initGeom(
        scene.geoms[scene.ngeom],
        mujoco.mjtGeom.mjGEOM_BOX,
        np.asarray(size, dtype=np.float64),
        np.asarray(pos, dtype=np.float64),
        (np.eye(3) if mat is None else np.asarray(mat, dtype=np.float64)).reshape(-1),
        np.asarray(rgba, dtype=np.float32),
    )
    scene.ngeom += 1


class PandaEnv(ConstrainedEnv):
    """Base class of the Panda environments: physics loop, start pose, 3D rendering.

    Subclasses build the scene (``self.model``, ``self.data``, ``self.controller``), set
    ``self.camera``, implement the :class:`ConstrainedEnv` hooks, and list in
    ``self._highlight_geoms`` the geoms drawn in ``RGBA_VIOLATION`` while the constraint is
    violated (in ``_highlight_rgba`` otherwise).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}

    model: Any
    data: Any
    controller: OperationalSpaceController
    #: Colour of the highlighted geoms while the constraint holds.
    _highlight_rgba: ClassVar[tuple[float, float, float, float]] = RGBA_TOOL

    def __init__(
        self,
        render_mode: str | None,
        terminate_when_lost: bool,
        render_width: int,
        render_height: int,
    ) -> None:
        super().__init__(render_mode, terminate_when_lost)
        name = type(self).__name__
        for arg, value in (("render_width", render_width), ("render_height", render_height)):
            if not (isinstance(value, int) and 16 <= value <= 960):
                raise ValueError(f"{name}: {arg} must be an int in [16, 960], got {value!r}.")
        self.render_width = render_width
        self.render_height = render_height
        self.camera = "front"
        self._renderer: Any = None
        self._highlight_geoms: list[int] = []

    # ------------------------------------------------------------------ physics
    def _physics_step(
        self,
        pos_target: FloatArray,
        rot_target: FloatArray,
        wrench: FloatArray | None = None,
        vel_target: FloatArray | None = None,
    ) -> None:
        """One 1 ms physics step with the controller's torques from the current state.

        ``rot_target`` is a unit quaternion; see :meth:`OperationalSpaceController.torques`.
        """
        model, data = self.model, self.data
        # mj_step1 computes positions, velocities and qfrc_bias; the controller reads them;
        # mj_step2 applies the torques and integrates.
        mujoco.mj_step1(model, data)
        data.ctrl[:7] = self.controller.torques(pos_target, rot_target, wrench, vel_target)
        mujoco.mj_step2(model, data)

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """Render the scene with MuJoCo: ``rgb_array`` returns an ``(H, W, 3)`` uint8 image.

        Offscreen rendering needs an OpenGL backend: on a machine without a display set
        ``MUJOCO_GL=egl`` before importing mujoco (see :func:`make_renderer`).
        """
        if not self._ready_to_render():
            return None
        if self._renderer is None:
            self._renderer = make_renderer(
                self.model, self.render_width, self.render_height, type(self).__name__
            )
        self._update_colours()
        self._renderer.update_scene(self.data, camera=self.camera)
        self._decorate(self._renderer.scene)
        frame: np.ndarray = self._renderer.render()
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _update_colours(self) -> None:
        """Set ``model.geom_rgba`` for the coming frame (violation highlights)."""
        rgba = RGBA_VIOLATION if self._last_cost > 0.0 else self._highlight_rgba
        for geom in self._highlight_geoms:
            self.model.geom_rgba[geom] = rgba

    def _decorate(self, scene: Any) -> None:
        """Add visual-only geoms (markers, constraint region) to the frame's ``MjvScene``."""

    def _show(self, frame: np.ndarray) -> None:
        from tcl_gym.envs.rendering import _import_pygame

        pg = _import_pygame()
        if self._window is None:
            pg.display.init()
            self._window = pg.display.set_mode((frame.shape[1], frame.shape[0]))
            self._clock = pg.time.Clock()
        self._window.blit(pg.surfarray.make_surface(np.swapaxes(frame, 0, 1)), (0, 0))
        pg.event.pump()
        pg.display.flip()
        self._clock.tick(self.metadata["render_fps"])

    def _make_canvas(self, canvas_cls: Any) -> Any:  # pragma: no cover - 3D rendering
        raise NotImplementedError("Panda environments render with MuJoCo, not a 2D canvas.")

    def _draw(self, canvas: Any) -> None:  # pragma: no cover - 3D rendering
        raise NotImplementedError("Panda environments render with MuJoCo, not a 2D canvas.")

    def __getstate__(self) -> dict[str, Any]:
        """The state without the renderer, which holds an OpenGL context (made again lazily)."""
        return {**super().__getstate__(), "_renderer": None}

    def close(self) -> None:
        """Free the renderer and close the human-mode window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()
