"""Scripted policies for :class:`tcl_gym.envs.wall_follow.WallFollowEnv`."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from tcl_gym.experts.base import ScriptedPolicy


class WallFollowExpert(ScriptedPolicy):
    """Follows the wall at the band's centre, from the observation alone.

    The observation gives the distance to the wall but not its direction. The expert
    recovers the wall's local normal ``n`` from its last move: if the wall is locally a
    straight line, the circles of radius ``d_wall`` around the last two positions are both
    tangent to it, so ``n . dp = d_wall - d_wall_prev``. Of the two unit normals solving
    that equation, the wall lies *below* the agent (the environment's convention), which
    picks the one pointing up. The next move goes along the tangent towards the goal and
    corrects the distance to the band's centre in one step::

        step = v t + (band_centre - d_wall) n,      |step|_inf <= max_step

    * The first move is a probe along x of ``probe`` times the band's half-width: short
      enough to stay in the band whatever the wall's slope, long enough to measure it.
    * The estimated normal belongs to the middle of the last move; the turning rate of the
      normal between the last two moves extrapolates it (``lead``) to the middle (for
      ``t``) and the end (for ``n``) of the next move.
    * The speed ``v`` is the largest the action box allows, capped so that the wall turns
      by at most ``max_turn`` rad per move, and so as not to overshoot the goal in x.
    * When the goal is within one step, the last move lands on it exactly (the goal sits
      at the band's centre, so this is safe).

    It reads only the observation and the documented constants ``env.band`` and
    ``env.max_step`` (no hidden per-episode state such as the wall's shape). Tuned for the
    default ``max_step = 0.04``: with much larger steps it cuts corners.

    Its measured success and violation rates are in ``docs/environments/experts.md``.

    Args:
        env: A :class:`~tcl_gym.envs.wall_follow.WallFollowEnv` (any wrappers).
        max_turn: Largest turn of the wall's normal per move (rad); the speed is scaled
            down beyond it.
        probe: Length of the first move as a fraction of the band's half-width.
        lead: Gain on the extrapolated turn of the normal (0: none, 1: constant turning).
    """

    def __init__(
        self,
        env: gym.Env[Any, Any],
        max_turn: float = 0.2,
        probe: float = 0.5,
        lead: float = 1.0,
    ) -> None:
        super().__init__(env)
        self.lead = lead
        consts: Any = self.env  # a WallFollowEnv (or any env with the same constants)
        lo, hi = consts.band
        # The probe's length in metres: a fraction of the band's half-width, so that it
        # cannot leave the band whatever the wall's slope.
        self.probe = probe * 0.5 * (hi - lo)
        self.centre = 0.5 * (lo + hi)
        self.max_step = float(consts.max_step)
        self.max_turn = max_turn

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action: along the wall's estimated tangent, correcting the distance.

        Args:
            obs: ``[x_rel, y_rel, d_wall]``.
            memory: Per-episode state (previous position, distance and normal angle).

        Returns:
            The action in ``[-1, 1]^2``.
        """
        p = np.asarray(obs[:2], dtype=np.float64)
        d = float(obs[2])
        m = self.max_step
        toward = 1.0 if p[0] < 0.0 else -1.0
        if "p" not in memory:
            # First move: a probe along x, too short to leave the band whatever the slope.
            memory.update(p=p, d=d, beta=None)
            if max(abs(p[0]), abs(p[1])) <= m:
                return -p / m
            return np.array([toward * self.probe / m, 0.0])

        beta: float | None = memory["beta"]
        omega = 0.0  # turning of the normal per unit path length over the last move
        dp = p - memory["p"]
        length = float(np.hypot(dp[0], dp[1]))
        if length > 0.5 * self.probe:
            alpha = math.atan2(dp[1], dp[0])
            theta = math.acos(min(1.0, max(-1.0, (d - memory["d"]) / length)))
            # Both tangents of the two circles; the wall is below, so its normal points up.
            up, down = alpha + theta, alpha - theta
            if abs(math.cos(alpha)) > 0.2 or beta is None:
                new = up if math.sin(up) >= math.sin(down) else down
            else:  # a vertical move cannot tell left from right: keep near the old normal
                old = beta
                new = min(up, down, key=lambda b: abs(_wrap(b - old)))
            if beta is not None:
                omega = _wrap(new - beta) / length
            beta = new
        memory.update(p=p, d=d, beta=beta)
        if beta is None:
            beta = 0.5 * math.pi

        if max(abs(p[0]), abs(p[1])) <= m:
            return -p / m  # the goal is within one step: land on it
        # The estimated normal belongs to the middle of the last move; the wall keeps turning
        # as it did, so look ahead by half of it plus half (tangent) or all (normal) of the
        # next move, and slow down where the wall turns fast.
        lag = 0.5 * length
        length_next = m
        if omega != 0.0:
            length_next = min(m, self.max_turn / abs(omega))
        for _ in range(2):  # the step length depends on the look-ahead and back
            n_mid = _unit(beta + omega * self.lead * (lag + 0.5 * length_next))
            n_end = _unit(beta + omega * self.lead * (lag + length_next))
            t = toward * np.array([n_mid[1], -n_mid[0]])
            if t[0] * toward < 0.0:  # never walk away from the goal in x
                t = np.array([toward, 0.0])
            corr = (self.centre - d) * n_end
            v = _max_speed(t, corr, m)
            if omega != 0.0:
                v = min(v, self.max_turn / abs(omega))
            # Do not overshoot the goal in x: arrive there at the band's centre.
            if abs(t[0]) > 1e-9:
                v = min(v, max(0.0, (abs(p[0]) - 0.5 * m) / abs(t[0])))
            length_next = v
        step = v * t + corr
        return np.clip(step / m, -1.0, 1.0)


class WallFollowGreedy(ScriptedPolicy):
    """Drives straight at the goal as fast as the action box allows, ignoring the wall.

    The action is ``-(x_rel, y_rel) / max_step`` scaled down to the box (its direction is
    kept), so it lands on the goal once it is within one step. It runs into the wall's
    humps and slides over them.

    Its measured success and violation rates are in ``docs/environments/experts.md``.

    Args:
        env: A :class:`~tcl_gym.envs.wall_follow.WallFollowEnv` (any wrappers).
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        super().__init__(env)
        consts: Any = self.env
        self.max_step = float(consts.max_step)

    def act(self, obs: NDArray[np.floating[Any]], memory: dict[str, Any]) -> NDArray[np.float64]:
        """One action straight at the goal.

        Args:
            obs: ``[x_rel, y_rel, d_wall]``.
            memory: Unused.

        Returns:
            The action in ``[-1, 1]^2``.
        """
        a = -np.asarray(obs[:2], dtype=np.float64) / self.max_step
        peak = float(np.max(np.abs(a)))
        return a / peak if peak > 1.0 else a


def _wrap(angle: float) -> float:
    """``angle`` wrapped to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _unit(angle: float) -> NDArray[np.float64]:
    """The unit vector at ``angle``."""
    return np.array([math.cos(angle), math.sin(angle)])


def _max_speed(t: NDArray[np.float64], corr: NDArray[np.float64], m: float) -> float:
    """Largest ``v >= 0`` with ``|v t + corr|_inf <= m`` (0 if the correction alone is too big)."""
    v = math.inf
    for ti, ci in zip(t, corr, strict=True):
        if abs(ti) > 1e-12:
            v = min(v, (m - ci * math.copysign(1.0, ti)) / abs(ti))
    return max(0.0, v) if math.isfinite(v) else 0.0
