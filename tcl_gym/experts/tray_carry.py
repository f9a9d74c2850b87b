"""Scripted policies of ``TCL/TrayCarry-v0``: a waiter-like expert and a greedy pusher."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from tcl_gym.experts.base import ScriptedPolicy


def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


class TrayCarryExpert(ScriptedPolicy):
    """A waiter: accelerate only as much as the tray's current tilt compensates.

    From the observation alone (positions, velocities, angles, goal) it

    1. plans a desired acceleration towards the goal: a velocity profile that brakes at
       ``max_accel`` and cruises at ``max_speed``, tracked with gain ``velocity_gain``, and
       rate-limited to ``max_jerk``;
    2. tilts the tray against it: target tilt ``-atan(a / g)``, capped at ``max_tilt_deg``
       (the object turns with the tray, so the cap stays below the 15 deg limit), held by a
       PD torque on the tray angle plus the spring's holding torque;
    3. accelerates only within ``tip_margin_deg`` of what the tray's *current* tilt
       compensates: the effective gravity ``g - a`` may lean at most that far from the
       tray's normal, which is what keeps an object of that tipping angle standing;
    4. brakes the tilting error when the object starts to rock on the tray (feedback on the
       object's angle relative to the tray, gain ``rock_gain``).

    The defaults are tuned for the demonstration object, the bar (tipping angle 11.3 deg):
    its 7 deg tip margin is more than the T (7.2 deg) and the L braking forward (6.5 deg)
    can take, so this *bar* expert does visibly worse on them. :meth:`for_object` sets the
    margin from the carried object's tipping angles (``ObjectShape.tipping_angles_deg``, a
    documented constant of the env) instead: that expert carries every built-in object.

    It reads the env's documented constants ``gravity``, ``tray_mass``,
    ``linear_damping``, ``tilt_stiffness`` and ``object_shape.mass`` (feed-forward only;
    the feedback loops close on the observation).

    Measured (``python benchmarks/experts_tray_carry.py``, seeds 0..199):

    MEASURED_TABLE

    Args:
        env: A ``TCL/TrayCarry-v0`` environment (any wrappers).
        max_accel: Largest planned acceleration (m/s^2).
        max_speed: Cruise speed (m/s).
        max_jerk: Rate limit of the planned acceleration (m/s^3), so the tilt can follow.
        velocity_gain: Gain from velocity error to planned acceleration (1/s).
        max_tilt_deg: Largest tray tilt commanded (deg).
        tip_margin_deg: Tolerated lean of the effective gravity from the tray normal (deg),
            one value or ``(backward, forward)`` (leaning to ``-x``, to ``+x``).
        tilt_gain: Proportional gain of the tilt PD (N m/rad).
        tilt_rate_gain: Derivative gain of the tilt PD (N m s/rad).
        rock_gain: Deceleration per radian of the object's rocking on the tray (m/s^2/rad).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        max_accel: float = 2.5,
        max_speed: float = 1.0,
        max_jerk: float = 20.0,
        velocity_gain: float = 6.0,
        max_tilt_deg: float = 12.0,
        tip_margin_deg: float | tuple[float, float] = 7.0,
        tilt_gain: float = 0.4,
        tilt_rate_gain: float = 0.03,
        rock_gain: float = 20.0,
    ) -> None:
        super().__init__(env)
        base = self.env
        self.g = float(base.gravity)
        self.mass = float(base.tray_mass + base.object_shape.mass)
        self.damping = float(base.linear_damping)
        self.stiffness = float(base.tilt_stiffness)
        self.dt = float(base.dt)
        self.max_accel = max_accel
        self.max_speed = max_speed
        self.max_jerk = max_jerk
        self.velocity_gain = velocity_gain
        self.max_tilt = math.radians(max_tilt_deg)
        back, fwd = (
            tip_margin_deg if isinstance(tip_margin_deg, tuple) else (tip_margin_deg,) * 2
        )
        self.tip_margin = (math.radians(back), math.radians(fwd))
        self.tilt_gain = tilt_gain
        self.tilt_rate_gain = tilt_rate_gain
        self.rock_gain = rock_gain

    @classmethod
    def for_object(
        cls, env: gym.Env[Any, Any], safety: float = 0.55, **kwargs: Any
    ) -> TrayCarryExpert:
        """An expert whose tip margin is ``safety`` times the carried object's tipping angles.

        Args:
            env: A ``TCL/TrayCarry-v0`` environment (any wrappers).
            safety: Fraction of the static tipping angles used as the tip margin.
            **kwargs: Other constructor arguments.

        Returns:
            The expert.
        """
        back, fwd = env.unwrapped.object_shape.tipping_angles_deg()  # type: ignore[attr-defined]
        return cls(env, tip_margin_deg=(safety * back, safety * fwd), **kwargs)

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action (see the class docstring).

        Args:
            obs: One observation of ``TCL/TrayCarry-v0``.
            memory: Per-episode memory (the previous planned acceleration).

        Returns:
            ``[f_x, tau]``.
        """
        x, v, w_tray = float(obs[0]), float(obs[1]), float(obs[2])
        tilt = math.atan2(float(obs[3]), float(obs[4]))
        w_obj = float(obs[9])
        lean = math.atan2(float(obs[10]), float(obs[11]))
        goal = float(obs[14])
        g = self.g

        # 1. Desired acceleration: brake-at-max_accel velocity profile towards the goal.
        error = goal - x
        v_des = math.copysign(
            min(self.max_speed, math.sqrt(2.0 * 0.8 * self.max_accel * abs(error)), 4.0 * abs(error)),
            error,
        )
        a_des = _clip(self.velocity_gain * (v_des - v), -self.max_accel, self.max_accel)
        a_prev = float(memory.get("a", 0.0))
        step = self.max_jerk * self.dt
        a_plan = a_prev + _clip(a_des - a_prev, -step, step)
        memory["a"] = a_plan

        # 3. Only the acceleration the current tilt compensates, within the tip margin: the
        # effective gravity leans atan(a/g) + tilt from the tray normal (positive: to -x).
        back, fwd = self.tip_margin
        a_low = g * math.tan(_clip(-tilt - fwd, -1.2, 1.2))
        a_high = g * math.tan(_clip(-tilt + back, -1.2, 1.2))
        a_cmd = _clip(a_plan, a_low, a_high)
        # 4. The object rocking backward (counter-clockwise) on the tray: brake.
        rock = (lean - tilt) + 0.1 * (w_obj - w_tray)
        a_cmd -= self.rock_gain * rock * abs(rock) / max(abs(rock), 0.02)

        force = self.mass * a_cmd + self.damping * v

        # 2. Tilt against the planned acceleration, within max_tilt.
        tilt_des = _clip(-math.atan(a_plan / g), -self.max_tilt, self.max_tilt)
        torque = (
            self.stiffness * tilt_des
            + self.tilt_gain * (tilt_des - tilt)
            - self.tilt_rate_gain * w_tray
        )
        return np.array([force, torque])


class TrayCarryGreedy(ScriptedPolicy):
    """Push at full force towards the goal and never tilt: ignores the constraint.

    It topples every built-in object (see :class:`TrayCarryExpert` for the measured rates).

    Args:
        env: A ``TCL/TrayCarry-v0`` environment (any wrappers).
    """

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """Full force towards ``x_goal``, no torque.

        Args:
            obs: One observation of ``TCL/TrayCarry-v0``.
            memory: Unused.

        Returns:
            ``[f_x, tau]``.
        """
        error = float(obs[14] - obs[0])
        return np.array([math.copysign(float(self.action_high[0]), error), 0.0])
