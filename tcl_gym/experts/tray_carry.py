"""Scripted policies of ``TCL/TrayCarry-v0``: a waiter-like expert and a greedy pusher."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.tray_carry import TrayCarryEnv
from tcl_gym.envs.tray_objects import OBJECTS
from tcl_gym.experts.base import ScriptedPolicy


def _clip(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


class TrayCarryExpert(ScriptedPolicy):
    """A waiter: tilt the tray against the acceleration, accelerate only as the tilt allows.

    From the observation alone (positions, velocities, angles, goal) it

    1. plans an acceleration towards the goal: it tracks a velocity profile (cruise at
       ``max_speed``, brake at ``brake_fraction * max_accel``, linear ``position_gain``
       near the goal) with gain ``velocity_gain``, limited to ``max_accel`` and rate-limited
       to ``max_jerk`` so that the tray's tilt can follow;
    2. tilts the tray against it, to ``-atan(a / g)`` capped at ``max_tilt_deg`` (the object
       turns with the tray, so the cap stays under the 15 deg limit), with a PD torque on
       the tray angle plus the spring's holding torque;
    3. applies only the acceleration the tray's *current* tilt compensates, within
       ``tip_margin_deg``: the effective gravity ``g - a`` leans ``psi = atan(a / g) + tilt``
       from the tray normal, and an object stands while ``|psi|`` is below its tipping
       angle (``ObjectShape.tipping_angles_deg``);
    4. when the object rocks on the tray anyway (its angle relative to the tray beyond
       ``rock_deadband_deg``), leans ``psi`` the other way (gains ``rock_gain``,
       ``rock_rate_gain``) to set it back down.

    The defaults are the *bar* expert, tuned on the demonstration object (tipping angle 11.3
    deg): its 8 deg tip margin and its jerk are more than the T (7.2 deg, and a top-heavy
    crossbar that rocks when the tray turns quickly) or the L (6.5 deg forward) can take, so
    it does visibly worse on them, worst on the L, which tips forward as the tray levels
    out before braking. :meth:`for_object` adapts it to the
    carried object: tip margin 0.55 times the object's tipping angles, and acceleration and
    jerk scaled by ``tan`` of its smaller tipping angle over the bar's. That expert carries
    every built-in object without a violation, taking longer.

    It reads the env's documented constants ``gravity``, ``dt``, ``tray_mass``,
    ``linear_damping``, ``tilt_stiffness`` and ``object_shape.mass`` for its
    feed-forward terms (``for_object`` also ``object_shape``); no per-episode state. Its
    feedback loops close on the observation.

    Its measured success and violation rates, next to the greedy policy's and the
    ``for_object`` expert's, are in ``docs/environments/experts.md``.

    Args:
        env: A ``TCL/TrayCarry-v0`` environment (any wrappers).
        max_accel: Largest planned acceleration (m/s^2).
        max_speed: Cruise speed (m/s).
        max_jerk: Rate limit of the planned acceleration (m/s^3).
        velocity_gain: Gain from velocity error to planned acceleration (1/s).
        max_tilt_deg: Largest tray tilt commanded (deg).
        tip_margin_deg: Largest lean ``psi`` of the effective gravity from the tray normal
            (deg), one value or ``(backward, forward)`` (leaning to ``-x``, to ``+x``).
        tilt_gain: Proportional gain of the tilt PD (N m/rad).
        tilt_rate_gain: Derivative gain of the tilt PD (N m s/rad).
        rock_gain: Lean against the object's rocking, per radian of rocking (rad/rad).
        rock_rate_gain: Lean against the rocking's rate (rad per rad/s).
        rock_deadband_deg: Rocking ignored below this (deg).
        brake_fraction: Share of ``max_accel`` the velocity profile brakes at.
        position_gain: Slope of the velocity profile near the goal (1/s).

    Raises:
        ValueError: ``env`` is not a ``TrayCarryEnv``.
    """

    #: Defaults of ``max_accel`` and ``max_jerk``, which :meth:`for_object` scales.
    MAX_ACCEL = 4.0
    MAX_JERK = 10.0

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        max_accel: float = MAX_ACCEL,
        max_speed: float = 1.3,
        max_jerk: float = MAX_JERK,
        velocity_gain: float = 6.0,
        max_tilt_deg: float = 12.0,
        tip_margin_deg: float | tuple[float, float] = 8.0,
        tilt_gain: float = 0.4,
        tilt_rate_gain: float = 0.03,
        rock_gain: float = 1.0,
        rock_rate_gain: float = 0.05,
        rock_deadband_deg: float = 1.0,
        brake_fraction: float = 0.8,
        position_gain: float = 1.5,
    ) -> None:
        super().__init__(env)
        self._read_constants()
        self.max_accel = max_accel
        self.max_speed = max_speed
        self.max_jerk = max_jerk
        self.velocity_gain = velocity_gain
        self.max_tilt = math.radians(max_tilt_deg)
        back, fwd = tip_margin_deg if isinstance(tip_margin_deg, tuple) else (tip_margin_deg,) * 2
        self.tip_margin = (math.radians(back), math.radians(fwd))
        self.tilt_gain = tilt_gain
        self.tilt_rate_gain = tilt_rate_gain
        self.rock_gain = rock_gain
        self.rock_rate_gain = rock_rate_gain
        self.rock_deadband = math.radians(rock_deadband_deg)
        self.brake_fraction = brake_fraction
        self.position_gain = position_gain

    def _read_constants(self) -> None:
        """Check ``self.env`` and read the constants of the feed-forward terms from it.

        Raises:
            ValueError: ``self.env`` is not a ``TrayCarryEnv``.
        """
        base = self.env
        if not isinstance(base, TrayCarryEnv):
            raise ValueError(
                f"TrayCarryExpert controls TCL/TrayCarry-v0, got {type(base).__name__}."
            )
        self._read_carrier(base, mass=base.tray_mass + base.object_shape.mass)

    def _read_carrier(self, env: Any, mass: float) -> None:
        """Read the constants that every tray carrier documents, and the mass to accelerate.

        Args:
            env: The unwrapped env, with ``gravity``, ``linear_damping``,
                ``tilt_stiffness``, ``dt``, ``max_force`` and ``max_torque``.
            mass: The mass that the tray's force accelerates (kg).
        """
        self.g = float(env.gravity)
        self.mass = mass
        self.damping = float(env.linear_damping)
        self.stiffness = float(env.tilt_stiffness)
        self.dt = float(env.dt)
        self.max_force, self.max_torque = float(env.max_force), float(env.max_torque)

    @classmethod
    def for_object(
        cls, env: gym.Env[Any, Any], safety: float = 0.55, **kwargs: Any
    ) -> TrayCarryExpert:
        """The expert adapted to the env's object (see the class docstring).

        Args:
            env: A ``TCL/TrayCarry-v0`` environment (any wrappers).
            safety: Tip margin as a fraction of the object's static tipping angles.
            **kwargs: Other constructor arguments (they override the adapted ones).

        Returns:
            The expert.
        """
        base = env.unwrapped
        if not isinstance(base, TrayCarryEnv):
            raise ValueError(
                f"TrayCarryExpert controls TCL/TrayCarry-v0, got {type(base).__name__}."
            )
        back, fwd = base.object_shape.tipping_angles_deg()
        # The lean an object takes, and the tray's angular acceleration it rides out, both
        # scale with (base half-width / height of the centre of mass) = tan(tipping angle).
        bar = min(OBJECTS["bar"].tipping_angles_deg())
        ratio = math.tan(math.radians(max(min(back, fwd), 0.5))) / math.tan(math.radians(bar))
        gentle = min(1.0, ratio)
        kwargs.setdefault("max_accel", gentle * cls.MAX_ACCEL)
        kwargs.setdefault("max_jerk", gentle * cls.MAX_JERK)
        kwargs.setdefault("tip_margin_deg", (safety * max(back, 0.0), safety * max(fwd, 0.0)))
        return cls(env, **kwargs)

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action (see the class docstring).

        Args:
            obs: One observation of ``TCL/TrayCarry-v0``.
            memory: Per-episode memory (the previous planned acceleration).

        Returns:
            ``[f_x / max_force, tau / max_torque]`` (the normalised action).
        """
        x, v, w_tray = float(obs[0]), float(obs[1]), float(obs[2])
        tilt = math.atan2(float(obs[3]), float(obs[4]))
        rock = math.atan2(float(obs[10]), float(obs[11])) - tilt
        rock_rate = float(obs[9]) - w_tray
        goal = float(obs[14])
        g = self.g

        # 1. Planned acceleration: track a velocity profile that brakes at brake_fraction *
        # max_accel (the rest is headroom for the tilt to catch up) and ends linearly.
        error = goal - x
        speed = min(
            self.max_speed,
            math.sqrt(2.0 * self.brake_fraction * self.max_accel * abs(error)),
            self.position_gain * abs(error),
        )
        a_des = self.velocity_gain * (math.copysign(speed, error) - v)
        a_des = _clip(a_des, -self.max_accel, self.max_accel)
        a_prev = float(memory.get("a", 0.0))
        step = self.max_jerk * self.dt
        a_plan = a_prev + _clip(a_des - a_prev, -step, step)
        memory["a"] = a_plan

        # 3. The effective gravity g - a leans psi = atan(a/g) + tilt from the tray normal
        # (positive: backward, towards -x). Keep psi within the tip margin, and when the
        # object rocks on the tray, lean it the other way to set it back down.
        back, fwd = self.tip_margin
        psi = _clip(math.atan(a_plan / g) + tilt, -fwd, back)
        if abs(rock) > self.rock_deadband:
            psi -= self.rock_gain * (rock - math.copysign(self.rock_deadband, rock))
            psi -= self.rock_rate_gain * rock_rate
            # Setting a rocking object down may lean further than the margin, not more.
            psi = _clip(psi, -fwd - max(rock, 0.0), back - min(rock, 0.0))
        a_cmd = g * math.tan(_clip(psi - tilt, -1.2, 1.2))
        force = self.mass * a_cmd + self.damping * v

        # 2. Tilt against the planned acceleration, within max_tilt.
        tilt_des = _clip(-math.atan(a_plan / g), -self.max_tilt, self.max_tilt)
        torque = (
            self.stiffness * tilt_des
            + self.tilt_gain * (tilt_des - tilt)
            - self.tilt_rate_gain * w_tray
        )
        # Physical units to the env's normalised action box.
        return np.array([force / self.max_force, torque / self.max_torque])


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
            ``[f_x / max_force, tau / max_torque]`` (the normalised action).
        """
        error = float(obs[14] - obs[0])
        return np.array([math.copysign(1.0, error), 0.0])
