"""SACLag honours a constraint that plain SAC violates, because of its multiplier.

On :class:`~tcl_sb3.common.envs.ActionThresholdEnv` the reward is ``a_0`` and the cost is
``1[a_0 > 0.5]``: an agent that ignores the cost pushes ``a_0`` to 1 and pays the cost on
almost every step. Under the per-step limit ``E_pi[c] <= 0.1`` SACLag must hold the cost
rate of its (stochastic) policy near 0.1 or below, while SAC and SACLag with the
multiplier frozen at 0 (same code, same budget) violate it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from stable_baselines3 import SAC

from tcl_sb3 import SACLag
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.common.lagrange import LagrangeMultiplier

from .helpers import FAST_SACLAG

COST_LIMIT = 0.1
STEPS = 1000
FAST = FAST_SACLAG
LAG: dict[str, Any] = dict(cost_limit=COST_LIMIT, lagrange_lr=0.05, cost_window_steps=200)


def cost_rate(model: SAC, steps: int = 1000) -> tuple[float, float]:
    """The cost rate and mean a_0 of the model's stochastic policy (the pi of E_pi[c])."""
    env = ActionThresholdEnv()
    obs, _ = env.reset(seed=123)
    costs, actions = [], []
    for _ in range(steps):
        action, _ = model.predict(obs, deterministic=False)
        obs, _, _, truncated, info = env.step(action)
        costs.append(info["cost"])
        actions.append(float(action[0]))
        if truncated:
            obs, _ = env.reset()
    return float(np.mean(costs)), float(np.mean(actions))


@pytest.fixture(scope="module")
def unconstrained_rate() -> float:
    return cost_rate(SAC("MlpPolicy", ActionThresholdEnv(), **FAST).learn(STEPS))[0]


def test_plain_sac_violates(unconstrained_rate: float) -> None:
    assert unconstrained_rate > 0.5


def test_frozen_multiplier_violates() -> None:
    frozen = SACLag("MlpPolicy", ActionThresholdEnv(), **{**LAG, "lagrange_lr": 0.0}, **FAST)
    frozen.learn(STEPS)
    assert frozen.lagrange_multiplier == 0.0
    rate, _ = cost_rate(frozen)
    assert rate > 0.5
    measured = frozen.measured_cost()
    assert measured is not None and measured > 0.5


@pytest.mark.parametrize(
    "update", [dict(lagrange_update="gradient"), dict(lagrange_update="pid", pid_ki=0.05)]
)
def test_sac_lag_keeps_the_cost_under_the_limit(
    update: dict[str, Any], unconstrained_rate: float
) -> None:
    model = SACLag("MlpPolicy", ActionThresholdEnv(), **{**LAG, **update}, **FAST)
    model.learn(STEPS)
    rate, mean_action = cost_rate(model)
    measured = model.measured_cost()
    assert measured is not None
    # ~ the limit (a sampling margin of 0.05 over 1000 / 200 steps)
    assert rate <= COST_LIMIT + 0.05, (rate, model.lagrange)
    assert measured <= COST_LIMIT + 0.05, (measured, model.lagrange)
    assert model.lagrange_multiplier > 0.0
    # ... and still pursues the reward: a_0 stays well above the random policy's 0
    assert mean_action > 0.1
    assert rate < unconstrained_rate - 0.4


# ---------------------------------------------------------------------- the multiplier
def test_gradient_rule_is_projected_dual_ascent() -> None:
    lam = LagrangeMultiplier(initial_value=0.0, update="gradient", lr=0.5)
    assert lam.update(0.4) == pytest.approx(0.2)  # violated: lambda += lr * (J_c - xi)
    assert lam.update(0.2) == pytest.approx(0.3)
    assert lam.update(-10.0) == 0.0  # slack: projected onto lambda >= 0, exactly 0
    assert lam.update(0.2) == pytest.approx(0.1)  # and grows again at the next violation


def test_lambda_max_caps_the_multiplier() -> None:
    lam = LagrangeMultiplier(update="gradient", lr=1.0, max_value=2.0)
    for _ in range(5):
        lam.update(1.0)
    assert lam.value == 2.0
    pid = LagrangeMultiplier(update="pid", kp=0.0, ki=1.0, max_value=2.0)
    for _ in range(5):
        pid.update(1.0)
    assert pid.value == 2.0 and pid.integral == 2.0  # anti-windup


def test_pid_integral_only_is_the_gradient_rule() -> None:
    rng = np.random.default_rng(0)
    violations = rng.normal(0.0, 1.0, size=50)
    gradient = LagrangeMultiplier(initial_value=0.3, update="gradient", lr=0.1)
    pid = LagrangeMultiplier(initial_value=0.3, update="pid", kp=0.0, ki=0.1, kd=0.0)
    for v in violations:
        assert pid.update(v) == pytest.approx(gradient.update(v))


def test_pid_proportional_and_derivative_terms() -> None:
    pid = LagrangeMultiplier(update="pid", kp=2.0, ki=0.0, kd=10.0)
    assert pid.update(0.5) == pytest.approx(2.0 * 0.5)  # P only (no previous value)
    assert pid.update(0.7) == pytest.approx(2.0 * 0.7 + 10.0 * 0.2)  # P + D on the rise
    assert pid.update(0.6) == pytest.approx(2.0 * 0.6)  # D ignores a fall
    assert pid.update(-1.0) == 0.0


@pytest.mark.parametrize(
    "kwargs",
    [dict(lr=-1.0), dict(kp=math.nan), dict(initial_value=-0.1), dict(update="sgd")],
)
def test_bad_multiplier_arguments(kwargs: dict[str, Any]) -> None:
    with pytest.raises(ValueError):
        LagrangeMultiplier(**kwargs)


def test_non_finite_violation_raises() -> None:
    with pytest.raises(ValueError, match="finite"):
        LagrangeMultiplier().update(math.nan)
