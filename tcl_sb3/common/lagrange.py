"""The Lagrange multiplier of a constrained RL problem and its two update rules.

The paper's constrained RL problem (Eq. crl, and its transfer form in Sec.
"Generalization of Learned Constraints") is the Lagrangian dual

    min_{lambda >= 0} max_pi  E_pi[ R(tau) - lambda * (C(tau) - xi) ].

The policy is optimised by the inner ``max`` (the actor loss of
:class:`tcl_sb3.sac_lag.SACLag`); this module implements the outer ``min`` over ``lambda``
from a *measured* constraint value ``J_c`` (the left-hand side of the constraint,
``E_pi[c(s, a)]`` or ``E_pi[C(tau)]``):

* ``"gradient"``: projected dual (sub)gradient descent. ``d/d lambda`` of the Lagrangian is
  ``-(J_c - xi)``, so ``lambda <- max(0, lambda + lr * (J_c - xi))``.
* ``"pid"``: the PID Lagrangian of Stooke, Achiam and Abbeel, "Responsive Safety in
  Reinforcement Learning by PID Lagrangian Methods", ICML 2020 (their Algorithm 2). The
  plain gradient rule is its integral-only special case (``kp = kd = 0``, ``ki = lr``); the
  proportional term reacts to a violation at once and the derivative term to a rising cost,
  which damps the oscillations of the integral-only rule.

``lambda >= 0`` is kept by *projection* (clipping at zero), not by a softplus or exp
parametrisation: the projected rule is the exact dual update, ``lambda`` reaches exactly 0
when the constraint is slack (the agent is then plain SAC, and the cost term can be
skipped), and it starts growing again at the first violation, whereas a softplus'
gradient vanishes as ``lambda -> 0`` and makes the multiplier slow to react.

Everything here is plain Python floats: the measured value comes from the rollouts on
the CPU, so updating ``lambda`` never synchronises with an accelerator, and the state is
saved with the model as plain numbers.
"""

from __future__ import annotations

import math
from typing import Literal

from tcl_sb3.common.checks import check_non_negative

LagrangeUpdate = Literal["gradient", "pid"]
LAGRANGE_UPDATES: tuple[LagrangeUpdate, ...] = ("gradient", "pid")


def _check_non_negative(name: str, value: float) -> float:
    check_non_negative(**{name: value})
    return float(value)


class LagrangeMultiplier:
    """A non-negative Lagrange multiplier updated from a measured constraint value.

    The multiplier sees only the constraint's violation ``J_c - xi`` (the threshold stays
    with the algorithm).

    Args:
        initial_value: The multiplier before the first update.
        update: ``"gradient"`` (projected gradient step) or ``"pid"`` (PID Lagrangian).
        lr: Step size of the ``"gradient"`` rule.
        kp: Proportional gain of the ``"pid"`` rule.
        ki: Integral gain of the ``"pid"`` rule.
        kd: Derivative gain of the ``"pid"`` rule (acts on increases of ``J_c`` only).
        max_value: An optional cap on the multiplier (``None``: no cap). The PID integral
            is clipped to it as well (anti-windup).

    Raises:
        ValueError: On a negative or non-finite argument, an unknown ``update`` or an
            ``initial_value`` above ``max_value``.
    """

    def __init__(
        self,
        initial_value: float = 0.0,
        update: LagrangeUpdate = "gradient",
        lr: float = 0.01,
        kp: float = 0.0,
        ki: float = 0.01,
        kd: float = 0.0,
        max_value: float | None = None,
    ) -> None:
        if update not in LAGRANGE_UPDATES:
            raise ValueError(
                f"Unknown Lagrange multiplier update {update!r}; valid ones are {LAGRANGE_UPDATES}."
            )
        self.update_rule: LagrangeUpdate = update
        self.lr = _check_non_negative("lagrange_lr", lr)
        self.kp = _check_non_negative("pid_kp", kp)
        self.ki = _check_non_negative("pid_ki", ki)
        self.kd = _check_non_negative("pid_kd", kd)
        self.max_value = None if max_value is None else _check_non_negative("lambda_max", max_value)
        initial_value = _check_non_negative("initial_lagrange_multiplier", initial_value)
        if self.max_value is not None and initial_value > self.max_value:
            raise ValueError(
                f"`initial_lagrange_multiplier` ({initial_value}) is above `lambda_max` "
                f"({self.max_value}); lower it or raise the cap."
            )
        self.value = initial_value
        # PID state: the integral starts at the initial multiplier so that "pid" with
        # kp = kd = 0 starts where "gradient" does.
        self.integral = initial_value
        self.previous_violation: float | None = None

    def _clip(self, value: float) -> float:
        value = max(0.0, value)
        return value if self.max_value is None else min(value, self.max_value)

    def update(self, violation: float) -> float:
        """One step of the outer ``min_{lambda >= 0}`` of Eq. (crl).

        Args:
            violation: ``J_c - xi``, the measured constraint value of the current policy
                minus the threshold (> 0: violated).

        Returns:
            The updated multiplier.
        """
        error = float(violation)
        if not math.isfinite(error):
            raise ValueError(f"The constraint violation must be finite, got {error}.")
        if self.update_rule == "gradient":
            # lambda <- Proj_[0, lambda_max](lambda + lr * (J_c - xi))
            self.value = self._clip(self.value + self.lr * error)
        else:
            # Stooke et al. 2020, Algorithm 2: I <- (I + ki * delta)+,
            # D = (J_c - J_c,prev)+, lambda <- (kp * delta + I + kd * D)+.
            self.integral = self._clip(self.integral + self.ki * error)
            rise = 0.0
            if self.previous_violation is not None:
                rise = max(0.0, error - self.previous_violation)  # = (J_c - J_c,prev)+
            self.previous_violation = error
            self.value = self._clip(self.kp * error + self.integral + self.kd * rise)
        return self.value

    def __repr__(self) -> str:
        return f"LagrangeMultiplier(value={self.value:.6g}, update={self.update_rule!r})"
