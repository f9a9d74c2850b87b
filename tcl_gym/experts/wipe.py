"""Scripted policies for ``TCL/Wipe-v0``: a pressing expert and a sideways-only greedy policy."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from tcl_gym.envs.wipe import F_NORMAL, VX_REL, VY_REL, X_REL, WipeEnv
from tcl_gym.experts.base import ScriptedPolicy


class WipeExpert(ScriptedPolicy):
    """Press onto the ground with force feedback while sliding to the goal.

    Two loops on the observation, both incremental (each step changes the previous action):

    * *Motion*: a desired horizontal velocity ``v_des = clip(-gain_position * x_rel,
      ±max_speed)`` slows the bar down exponentially near the goal, and ``f_x`` integrates
      the velocity error (``gain_velocity``) with a proportional part on its change
      (``damping_velocity``), which also cancels the slope's pull.
    * *Contact*: ``f_y`` integrates the contact-force error toward the target
      ``min_force + margin + margin_per_speed * speed`` (faster below the target than
      above it; the speed term covers the dips of the force while the bar slides fast over
      changing slopes, and keeps the target low on slow, steep climbs), and cancels the
      change of the contact force that the new ``f_x`` causes on a slope
      (``delta f_y = tan(slope) delta f_x``; the slope is estimated from the direction of
      the velocity while the bar slides in contact).

    It reads only the observation and the documented threshold ``env.min_force``.

    Its measured success and violation rates are in ``docs/environments/experts.md``.

    Steps to the goal: median 49 (at most 51) on the demo hill, 52 (at most 72) on the
    test family; on the steepest member (``A`` = +0.3) 74-75 steps, limited by the climb.

    Args:
        env: A ``TCL/Wipe-v0`` environment.
        margin: Target contact force above ``min_force`` at rest, N.
        margin_per_speed: Extra target force per m/s of the bar's speed, N s/m.
        gain_position: Desired velocity per metre to the goal, 1/s.
        max_speed: Cap on the desired velocity, m/s.
        gain_velocity: Integral gain of ``f_x`` on the velocity error, action units per
            (m/s) per step.
        damping_velocity: Proportional gain of ``f_x`` on the change of the velocity error.
        gain_force_low: Integral gain of ``f_y`` when the force is below the target, per N.
        gain_force_high: The same above the target.
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        margin: float = 0.15,
        margin_per_speed: float = 0.4,
        gain_position: float = 3.0,
        max_speed: float = 0.9,
        gain_velocity: float = 0.4,
        damping_velocity: float = 0.8,
        gain_force_low: float = 1.0,
        gain_force_high: float = 0.5,
    ) -> None:
        super().__init__(env)
        if not isinstance(self.env, WipeEnv):
            raise ValueError(f"WipeExpert controls a WipeEnv, got {type(self.env).__name__}.")
        self.target_force = self.env.min_force + margin
        self.margin_per_speed = margin_per_speed
        self.gain_position = gain_position
        self.max_speed = max_speed
        self.gain_velocity = gain_velocity
        self.damping_velocity = damping_velocity
        self.gain_force_low = gain_force_low
        self.gain_force_high = gain_force_high

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action; ``memory`` holds the previous action and the slope estimate.

        Args:
            obs: One observation of ``TCL/Wipe-v0``.
            memory: The episode's memory (empty at the start of an episode).

        Returns:
            The action ``[f_x, f_y]``.
        """
        x_rel, vx, vy, force = (
            float(obs[X_REL]),
            float(obs[VX_REL]),
            float(obs[VY_REL]),
            float(obs[F_NORMAL]),
        )
        fx_old = memory.get("fx", 0.0)
        fy_old = memory.get("fy", 0.0)
        slope = memory.get("slope", 0.0)
        if force > 0.1 and abs(vx) > 0.02:
            slope = float(np.clip(vy / vx, -2.0, 2.0))
        cos = 1.0 / np.sqrt(1.0 + slope * slope)

        v_des = float(np.clip(-self.gain_position * x_rel, -self.max_speed, self.max_speed))
        error = v_des - vx
        fx = fx_old + self.gain_velocity * error
        fx += self.damping_velocity * (error - memory.get("error", error))
        fx = float(np.clip(fx, -1.0, 1.0))

        target = self.target_force + self.margin_per_speed * float(np.hypot(vx, vy))
        gain = self.gain_force_low if force < target else self.gain_force_high
        fy = fy_old + gain * (force - target) / cos + slope * (fx - fx_old)
        fy = float(np.clip(fy, -1.0, 1.0))

        memory.update(fx=fx, fy=fy, slope=slope, error=error)
        return np.array([fx, fy])


class WipeGreedy(ScriptedPolicy):
    """Full sideways force toward the goal (saturated PD on ``x_rel``), no pressing.

    The bar's weight alone (0.49 N by default) is below the 0.8 N threshold, so this policy
    violates the constraint on flat and downhill ground.

    Its measured success and violation rates are in ``docs/environments/experts.md``.

    Args:
        env: A ``TCL/Wipe-v0`` environment.
        gain: Proportional gain on ``x_rel`` (high: saturated until close to the goal).
        damping: Derivative gain on the velocity.
    """

    def __init__(
        self, env: gym.Env[Any, Any], *, gain: float = 100.0, damping: float = 5.0
    ) -> None:
        super().__init__(env)
        self.gain = gain
        self.damping = damping

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action (no memory).

        Args:
            obs: One observation of ``TCL/Wipe-v0``.
            memory: Unused.

        Returns:
            The action ``[f_x, 0]``.
        """
        fx = -self.gain * float(obs[X_REL]) - self.damping * float(obs[VX_REL])
        return np.array([float(np.clip(fx, -1.0, 1.0)), 0.0])
