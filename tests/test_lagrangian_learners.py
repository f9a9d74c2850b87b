"""The Lagrangian layer over three learners: SACLag, TQCLag, CrossQLag.

SB3's conventions for each (VecEnvs, callbacks, progress bar, tensorboard keys, save/load
and continued training, determinism under a seed, bad hyperparameters), that each one's
multiplier rises while the cost exceeds the limit and that each keeps a toy constraint
that the unconstrained learner violates, and the pieces TQC and CrossQ replace.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th
from sb3_contrib.common.utils import quantile_huber_loss

from tcl_sb3 import CrossQLag, SACLag, TQCLag
from tcl_sb3.common.envs import ActionThresholdEnv

from .helpers import (
    FAST_SACLAG,
    SAVE_LOAD_CONSTRAINT,
    TINY_SACLAG,
    assert_same_predictions,
    assert_same_state_dicts,
    learn_with_callbacks,
    make_toy,
    tensorboard_scalars,
)

LEARNERS = [SACLag, TQCLag, CrossQLag]
Learner = type[SACLag] | type[TQCLag] | type[CrossQLag]

TINY: dict[str, Any] = {**TINY_SACLAG, "seed": 0, "device": "cpu"}
#: Smaller TQC critics for the tiny runs
TINY_POLICY: dict[type, dict[str, Any]] = {TQCLag: dict(n_quantiles=5)}


def tiny(learner: Learner, **kwargs: Any) -> dict[str, Any]:
    policy_kwargs = {**TINY["policy_kwargs"], **TINY_POLICY.get(learner, {})}
    return {**TINY, "policy_kwargs": policy_kwargs, **kwargs}


@pytest.mark.parametrize("learner", LEARNERS)
def test_vec_env_callbacks_progress_bar_tensorboard(learner: Learner, tmp_path: Path) -> None:
    model, eval_callback, record = learn_with_callbacks(
        learner, make_toy(n_envs=2), make_toy(), tmp_path, **tiny(learner)
    )

    assert model.num_timesteps == 200
    assert len(record.lambdas) == 100  # one call per vectorised step
    # Random warm-up actions violate the limit 0.1: lambda rose, step after step
    assert model.lagrange_multiplier > 0.0
    assert record.lambdas[-1] > record.lambdas[len(record.lambdas) // 2] > 0.0
    assert eval_callback.last_mean_reward != -np.inf
    assert "rl_model_120_steps.zip" in {p.name for p in (tmp_path / "ckpt").iterdir()}

    run_dir, tags = tensorboard_scalars(tmp_path / "tb")
    assert run_dir.name.startswith(learner.__name__)
    for tag in (
        "train/lagrange_multiplier",
        "train/cost_critic_loss",
        "rollout/ep_cost_mean",
        "train/critic_loss",
        "train/actor_loss",
    ):
        assert tag in tags, f"{tag} not logged; got {sorted(tags)}"


@pytest.mark.parametrize("learner", LEARNERS)
def test_save_load_and_continue(learner: Learner, tmp_path: Path) -> None:
    model = learner(
        "MlpPolicy",
        make_toy(n_envs=2),
        lagrange_update="pid",
        **SAVE_LOAD_CONSTRAINT,
        **tiny(learner),
    )
    model.learn(120)
    model.save(tmp_path / "model.zip")
    loaded = learner.load(tmp_path / "model.zip", env=make_toy(n_envs=2))
    assert type(loaded) is learner

    assert_same_state_dicts(model.policy.state_dict(), loaded.policy.state_dict())
    assert any(key.startswith("cost_critic.") for key in loaded.policy.state_dict())
    for name in ("actor", "critic", "cost_critic"):
        original = getattr(model, name).optimizer.state_dict()
        assert_same_state_dicts(original, getattr(loaded, name).optimizer.state_dict())
    assert loaded.cost_critic is loaded.policy.cost_critic
    assert loaded.lagrange.value == model.lagrange.value > 0.0
    assert loaded.lagrange.integral == model.lagrange.integral
    assert (loaded.cost_limit, loaded.lagrange.max_value) == (0.05, 10.0)
    assert_same_predictions(model, loaded)

    loaded.learn(40, reset_num_timesteps=False)
    assert loaded.num_timesteps == 160
    assert loaded._n_updates > model._n_updates


@pytest.mark.parametrize("learner", LEARNERS)
def test_deterministic_under_a_seed(learner: Learner) -> None:
    def train() -> Any:
        return learner(
            "MlpPolicy", make_toy(n_envs=2), cost_limit=0.05, **tiny(learner, seed=7)
        ).learn(120)

    first, second = train(), train()
    assert_same_state_dicts(first.policy.state_dict(), second.policy.state_dict())
    assert first.lagrange.value == second.lagrange.value > 0.0
    np.testing.assert_array_equal(first.replay_buffer.costs, second.replay_buffer.costs)


@pytest.mark.parametrize("learner", LEARNERS)
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(cost_limit=-0.1), "cost_limit"),
        (dict(cost_limit_type="per_trajectory"), "cost_limit_type"),
        (dict(lagrange_update="adam"), "update"),
        (dict(cost_gamma=1.5), "cost_gamma"),
        (dict(cost_critic_reduction="min"), "cost_critic_reduction"),
        (dict(policy_kwargs=dict(n_cost_critics=0)), "n_cost_critics"),
        (dict(policy_kwargs=dict(n_cost_critics=-1)), "n_cost_critics"),
    ],
)
def test_bad_hyperparameters_raise(learner: Learner, kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        learner("MlpPolicy", make_toy(), **{"cost_limit": 0.1, **kwargs})


@pytest.mark.parametrize(
    ("learner", "kwargs", "match"),
    [
        (TQCLag, dict(top_quantiles_to_drop_per_net=-1), "top_quantiles_to_drop_per_net"),
        (TQCLag, dict(top_quantiles_to_drop_per_net=25), "n_quantiles"),
        (CrossQLag, dict(policy_delay=0), "policy_delay"),
    ],
)
def test_bad_learner_hyperparameters_raise(
    learner: Learner, kwargs: dict[str, Any], match: str
) -> None:
    with pytest.raises(ValueError, match=match):
        learner("MlpPolicy", make_toy(), **kwargs)


# ---------------------------------------------------------------------- keeping a constraint
COST_LIMIT = 0.1
STEPS = 1000
FAST: dict[str, Any] = {**FAST_SACLAG, "device": "cpu"}


def cost_rate(model: Any, steps: int = 1000) -> float:
    """The cost rate of the model's stochastic policy (the pi of E_pi[c])."""
    env = ActionThresholdEnv()
    obs, _ = env.reset(seed=123)
    costs = []
    for _ in range(steps):
        action, _ = model.predict(obs, deterministic=False)
        obs, _, _, truncated, info = env.step(action)
        costs.append(info["cost"])
        if truncated:
            obs, _ = env.reset()
    return float(np.mean(costs))


@pytest.mark.parametrize("learner", [TQCLag, CrossQLag])
def test_keeps_a_constraint_the_unconstrained_learner_violates(learner: Learner) -> None:
    # (SACLag: tests/test_sac_lag_constraint.py)
    unconstrained = learner("MlpPolicy", ActionThresholdEnv(), cost_limit=None, **FAST)
    constrained = learner(
        "MlpPolicy",
        ActionThresholdEnv(),
        cost_limit=COST_LIMIT,
        lagrange_lr=0.05,
        cost_window_steps=200,
        **FAST,
    )
    unconstrained_rate = cost_rate(unconstrained.learn(STEPS))
    rate = cost_rate(constrained.learn(STEPS))
    assert unconstrained_rate > 0.5
    assert constrained.lagrange_multiplier > 0.0
    assert rate <= COST_LIMIT + 0.05, (rate, constrained.lagrange)


# ---------------------------------------------------------------------- the replaced pieces
def test_tqc_critic_loss_is_sb3_contribs() -> None:
    model = TQCLag("MlpPolicy", make_toy(), cost_limit=0.1, **tiny(TQCLag)).learn(60)
    batch = model.replay_buffer.sample(16)
    next_actions, next_log_prob = model.actor.action_log_prob(batch.next_observations)
    next_log_prob = next_log_prob.reshape(-1, 1)
    ent_coef = th.tensor(0.3)
    loss = model.critic_loss(batch, batch.rewards, next_actions, next_log_prob, ent_coef)
    # sb3-contrib TQC.train's computation, written out
    with th.no_grad():
        quantiles = model.critic_target(batch.next_observations, next_actions)
        n_keep = model.critic.quantiles_total - model.top_quantiles_to_drop_per_net * 2
        quantiles = th.sort(quantiles.reshape(16, -1))[0][:, :n_keep]
        target = batch.rewards + (1 - batch.dones) * model.gamma * (
            quantiles - ent_coef * next_log_prob
        )
    current = model.critic(batch.observations, batch.actions)
    expected = quantile_huber_loss(current, target.unsqueeze(1), sum_over_quantiles=False)
    assert th.allclose(loss, expected)
    value = model.actor_q_value(batch.observations, batch.actions)
    assert value.shape == (16, 1)
    assert th.allclose(value, current.mean(dim=(1, 2)).reshape(-1, 1))


def test_crossq_has_no_targets_and_delays_the_actor() -> None:
    model = CrossQLag("MlpPolicy", make_toy(), cost_limit=0.1, policy_delay=3, **tiny(CrossQLag))
    assert model.policy.cost_critic_target is None and model.critic_target is model.critic

    def unchanged(before: list[th.Tensor], module: th.nn.Module) -> bool:
        return all(th.equal(a, b) for a, b in zip(before, module.parameters(), strict=True))

    actor_before = [p.detach().clone() for p in model.actor.parameters()]
    critic_before = [p.detach().clone() for p in model.critic.parameters()]
    model.learn(22)  # two gradient steps: the critics change, the actor not yet
    assert model._n_updates == 2
    assert unchanged(actor_before, model.actor)
    assert not unchanged(critic_before, model.critic)
    model.learn(1, reset_num_timesteps=False)  # the third: the actor's turn
    assert not unchanged(actor_before, model.actor)
