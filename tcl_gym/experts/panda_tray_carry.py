"""Scripted policy of ``TCL/PandaTrayCarry-v0``: the 2D waiter, on the Panda's dynamics."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from tcl_gym.experts.tray_carry import TrayCarryExpert

#: The arguments of :class:`TrayCarryExpert` that ``**kwargs`` passes on (the others are
#: this expert's own, with the Panda's defaults).
_PASSED_ON = (
    "max_tilt_deg",
    "rock_gain",
    "rock_rate_gain",
    "rock_deadband_deg",
    "brake_fraction",
    "position_gain",
)


class PandaTrayCarryExpert(TrayCarryExpert):
    """:class:`~tcl_gym.experts.tray_carry.TrayCarryExpert`'s waiter on the Panda.

    The same four steps (plan an acceleration, tilt the tray against it, apply only what
    the current tilt compensates, set a rocking object back down), with the Panda's
    constants: the mass it accelerates is the arm's Cartesian inertia along the rail at
    the tray's position (``env.rail_mass(x_tray)``, a documented model property) plus the
    object's; the damping is the controller's ``linear_damping``, the tilt spring its
    ``tilt_stiffness``. The tilt PD gains scale with that spring (the 2D expert's are 2 and
    0.15 times its spring).

    It reads only the observation and the env's documented constants; no per-episode
    state. Its measured success and violation rates are in
    ``docs/environments/panda_tray_carry.md``.

    Args:
        env: A ``TCL/PandaTrayCarry-v0`` environment (any wrappers).
        max_accel: Largest planned acceleration (m/s^2).
        max_speed: Cruise speed (m/s).
        max_jerk: Rate limit of the planned acceleration (m/s^3).
        tip_margin_deg: Largest lean of the effective gravity from the tray normal (deg),
            one value or ``(backward, forward)``.
        tilt_gain: Proportional gain of the tilt PD, per N m/rad of ``tilt_stiffness``.
        tilt_rate_gain: Derivative gain of the tilt PD, per N m/rad of ``tilt_stiffness``.
        **kwargs: The other arguments of :class:`TrayCarryExpert`.

    Raises:
        ValueError: ``env`` is not a ``PandaTrayCarryEnv``.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        max_accel: float = 2.5,
        max_speed: float = 0.6,
        max_jerk: float = 10.0,
        tip_margin_deg: float | tuple[float, float] = 8.0,
        tilt_gain: float = 1.0,
        tilt_rate_gain: float = 0.0,
        velocity_gain: float = 4.0,
        **kwargs: Any,
    ) -> None:
        base: Any = env.unwrapped
        if type(base).__name__ != "PandaTrayCarryEnv":
            raise ValueError(
                f"PandaTrayCarryExpert controls TCL/PandaTrayCarry-v0, got {type(base).__name__}."
            )
        unknown = sorted(set(kwargs) - set(_PASSED_ON))
        if unknown:
            raise ValueError(f"PandaTrayCarryExpert: unknown arguments {unknown}.")
        # The tilt PD's gains are given per N m/rad of the controller's tilt spring; the
        # 2D expert takes them in N m/rad.
        stiffness = float(base.tilt_stiffness)
        super().__init__(
            env,
            tilt_gain=tilt_gain * stiffness,
            tilt_rate_gain=tilt_rate_gain * stiffness,
            max_accel=max_accel,
            max_speed=max_speed,
            max_jerk=max_jerk,
            tip_margin_deg=tip_margin_deg,
            velocity_gain=velocity_gain,
            **kwargs,
        )

    def _read_constants(self) -> None:
        """Read the Panda's constants: the arm's inertia, the controller's gains."""
        consts: Any = self.env
        self._rail_mass = consts.rail_mass
        self.object_mass = float(consts.object_shape.mass)
        self._read_carrier(consts, mass=0.0)  # the mass: set from the tray position each step

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action: the 2D waiter's, with the arm's inertia at the tray's position.

        Args:
            obs: One observation of ``TCL/PandaTrayCarry-v0``.
            memory: Per-episode memory (the previous planned acceleration).

        Returns:
            ``[f_x / max_force, tau / max_torque]`` (the normalised action).
        """
        self.mass = float(self._rail_mass(float(obs[0]))) + self.object_mass
        return super().act(obs, memory)
