"""SACLag runs: VecEnvs, callbacks, progress bar, tensorboard, modes, hooks and errors.

In the style of sb3-contrib's ``test_run.py``: tiny budgets, one concern per test.
"""

from __future__ import annotations

import math
import subprocess
import sys
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3 import SAC
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.env_checker import check_env
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.vec_env import DummyVecEnv
from stable_baselines3.sac.policies import Actor

from tcl_sb3 import SACLag
from tcl_sb3.common.envs import ActionThresholdEnv, CostWrapper
from tcl_sb3.sac_lag import CostReplayBufferSamples, SACLagPolicy
from tcl_sb3.sac_lag.sac_lag import twin_critic_loss

from .helpers import TINY_SACLAG, RecordLambda, learn_with_callbacks, tensorboard_scalars

TINY: dict[str, Any] = {**TINY_SACLAG, "seed": 0}


def make_toy(n_envs: int = 1, **kwargs: Any) -> DummyVecEnv:
    return make_vec_env(ActionThresholdEnv, n_envs=n_envs, seed=0, env_kwargs=kwargs)


def test_import_is_light() -> None:
    code = "import sys, tcl_sb3; assert 'torch' not in sys.modules; tcl_sb3.SACLag"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_env_ids_work_without_importing_tcl_gym() -> None:
    # Gymnasium 1.x loads no plugin entry points: a TCL/ id given to the library must
    # work in a fresh interpreter that never imported tcl_gym itself.
    code = (
        "from tcl_sb3 import SACLag\n"
        "from tcl_sb3.evaluation import decomposition_correlations\n"
        "model = SACLag('MlpPolicy', 'TCL/WallFollow-v0', learning_starts=10)\n"
        "assert model.env.observation_space.shape == (3,)\n"
        "class ZeroCost:\n"
        "    def cost(self, obs, actions):\n"
        "        return [0.0] * len(obs)\n"
        "decomposition_correlations(ZeroCost(), 'TCL/Wipe-v0', n_scenarios=1,"
        " samples_per_scenario=2)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_toy_env_passes_checks() -> None:
    env = ActionThresholdEnv(action_dim=2, obs_dim=3)
    check_env(env, warn=True)
    gym_check_env(env, skip_render_check=True)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.7, 0.0], dtype=np.float32))
    assert reward == pytest.approx(0.7) and info["cost"] == 1.0
    _, reward, _, _, info = env.step(np.array([0.3, 0.0], dtype=np.float32))
    assert reward == pytest.approx(0.3) and info["cost"] == 0.0


def test_vec_env_callbacks_progress_bar_tensorboard(tmp_path: Any) -> None:
    model, eval_callback, record = learn_with_callbacks(
        SACLag,
        make_toy(n_envs=2),
        make_toy(),
        tmp_path,
        save_replay_buffer=True,
        log_interval=1,
        **TINY,
    )

    assert model.num_timesteps == 200
    assert len(record.lambdas) == 100  # one call per vectorised step
    assert model.lagrange_multiplier > 0.0  # random warm-up actions violate 0.1
    assert eval_callback.last_mean_reward != -np.inf
    saved = {p.name for p in (tmp_path / "ckpt").iterdir()}
    assert {"rl_model_120_steps.zip", "rl_model_replay_buffer_120_steps.pkl"} <= saved
    assert model.ep_cost_buffer is not None and len(model.ep_cost_buffer) == 20

    _, tags = tensorboard_scalars(tmp_path / "tb")
    for tag in (
        "train/lagrange_multiplier",
        "train/cost_critic_loss",
        "train/cost_value",
        "rollout/ep_cost_mean",
        "train/critic_loss",
        "train/actor_loss",
    ):
        assert tag in tags, f"{tag} not logged; got {sorted(tags)}"


@pytest.mark.parametrize("cost_limit_type", ["per_step", "per_episode"])
@pytest.mark.parametrize("lagrange_update", ["gradient", "pid"])
def test_modes_run(cost_limit_type: str, lagrange_update: str) -> None:
    model = SACLag(
        "MlpPolicy",
        make_toy(),
        cost_limit=0.0,
        cost_limit_type=cost_limit_type,  # type: ignore[arg-type]
        lagrange_update=lagrange_update,  # type: ignore[arg-type]
        lagrange_lr=1.0,
        pid_ki=1.0,
        pid_kd=1.0,
        lambda_max=0.5,
        **TINY,
    )
    model.learn(100)
    measured = model.measured_cost()
    assert measured is not None and measured > 0.0
    # Always violated (limit 0, random actions): lambda rose to the cap
    assert model.lagrange_multiplier == pytest.approx(0.5)
    if cost_limit_type == "per_episode":
        assert measured == pytest.approx(np.mean(list(model.ep_cost_buffer or [])[-10:]))


def test_per_episode_multiplier_steps_once_per_finished_episode() -> None:
    record = RecordLambda()
    model = SACLag(
        "MlpPolicy",
        make_toy(episode_length=10),
        cost_limit=0.0,
        cost_limit_type="per_episode",
        lagrange_lr=0.01,
        **TINY,
    )
    model.learn(100, callback=record)
    changes = sum(a != b for a, b in zip(record.lambdas, record.lambdas[1:], strict=False))
    # training starts after step 20: episodes 3..10 end while it runs
    assert 5 <= changes <= 8


def test_episode_cost_statistics_match_the_rollouts() -> None:
    class CollectCosts(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.running = np.zeros(2)
            self.episodes: list[float] = []
            self.steps: list[float] = []

        def _on_step(self) -> bool:
            for i, (info, done) in enumerate(
                zip(self.locals["infos"], self.locals["dones"], strict=True)
            ):
                self.running[i] += info["cost"]
                self.steps.append(info["cost"])
                if done:
                    self.episodes.append(self.running[i])
                    self.running[i] = 0.0
            return True

    collect = CollectCosts()
    model = SACLag(
        "MlpPolicy",
        make_toy(n_envs=2, episode_length=7),
        cost_limit=0.2,
        cost_window_steps=50,
        **{**TINY, "learning_starts": 1000},  # random actions only: no training needed
    )
    model.learn(140, callback=collect)
    assert list(model.ep_cost_buffer or []) == pytest.approx(collect.episodes)
    assert model.measured_cost() == pytest.approx(np.mean(collect.steps[-50:]))


def test_predict() -> None:
    env = make_toy(n_envs=2, obs_dim=3, action_dim=2)
    model = SACLag("MlpPolicy", env, cost_limit=0.1, **TINY).learn(50)
    obs = env.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (2, 2) and np.all(np.abs(actions) <= 1.0)
    single, _ = model.predict(obs[0], deterministic=True)
    assert single.shape == (2,)
    np.testing.assert_allclose(single, actions[0], rtol=1e-6)


def test_unconstrained_is_sb3_sac_bit_for_bit() -> None:
    """With SB3's own modules, SACLag's update loop is SAC's, bit for bit."""
    kwargs: dict[str, Any] = dict(
        learning_starts=30,
        batch_size=16,
        policy_kwargs=dict(net_arch=[8, 8], optimizer_kwargs={"fused": True}),
        seed=3,
    )
    sb3_modules = dict(actor_class=Actor, critic_class=ContinuousCritic)
    lag_kwargs = {**kwargs, "policy_kwargs": {**kwargs["policy_kwargs"], **sb3_modules}}
    lag_kwargs["policy_kwargs"]["optimizer_class"] = th.optim.Adam
    sac = SAC("MlpPolicy", make_toy(n_envs=2), **kwargs).learn(120)
    lag = SACLag("MlpPolicy", make_toy(n_envs=2), cost_limit=None, **lag_kwargs).learn(120)
    sac_params = sac.policy.state_dict()
    lag_params = lag.policy.state_dict()
    assert set(sac_params) < set(lag_params)
    for name, value in sac_params.items():
        assert th.equal(value, lag_params[name]), name
    assert sac.log_ent_coef is not None and lag.log_ent_coef is not None
    assert th.equal(sac.log_ent_coef, lag.log_ent_coef)


def test_unconstrained_accepts_envs_without_cost() -> None:
    model = SACLag("MlpPolicy", "Pendulum-v1", cost_limit=None, **TINY).learn(60)
    assert model.ep_cost_buffer is not None and len(model.ep_cost_buffer) == 0
    assert np.isnan(model.replay_buffer.costs[:60]).all()


def test_missing_cost_raises_at_the_first_step() -> None:
    model = SACLag("MlpPolicy", "Pendulum-v1", cost_limit=0.1, **TINY)
    with pytest.raises(ValueError, match=r"no 'cost' key.*CostWrapper"):
        model.learn(50)
    assert model.num_timesteps == 1


def test_cost_wrapper_provides_the_cost() -> None:
    env = CostWrapper(gym.make("Pendulum-v1"), lambda obs, action: float(abs(obs[2]) > 1.0))
    model = SACLag("MlpPolicy", env, cost_limit=0.1, **TINY).learn(30)
    buffer = model.replay_buffer
    # The stored costs are the wrapper's: 1 exactly where |theta_dot| > 1 after the step.
    expected = (np.abs(buffer.next_observations[:30, 0, 2]) > 1.0).astype(np.float32)
    np.testing.assert_array_equal(buffer.costs[:30, 0], expected)
    assert 0 < expected.sum() < 30, "the check needs both costs in the sample"


class _BadCostEnv(ActionThresholdEnv):
    def step(self, action: Any) -> Any:
        obs, reward, terminated, truncated, _ = super().step(action)
        return obs, reward, terminated, truncated, {"cost": math.nan}


def test_non_finite_cost_raises() -> None:
    with pytest.raises(ValueError, match=r"of env 0 is .*not finite"):
        SACLag("MlpPolicy", _BadCostEnv(), cost_limit=0.1, **TINY).learn(10)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(cost_limit=-0.1), "cost_limit"),
        (dict(cost_limit=math.nan), "cost_limit"),
        (dict(cost_limit=math.inf), "cost_limit"),
        (dict(cost_limit_type="per_trajectory"), "cost_limit_type"),
        (dict(lagrange_update="adam"), "update"),
        (dict(lagrange_lr=-1.0), "lagrange_lr"),
        (dict(initial_lagrange_multiplier=-1.0), "initial_lagrange_multiplier"),
        (dict(initial_lagrange_multiplier=2.0, lambda_max=1.0), "lambda_max"),
        (dict(pid_kp=math.nan), "pid_kp"),
        (dict(cost_gamma=1.5), "cost_gamma"),
        (dict(cost_critic_reduction="min"), "cost_critic_reduction"),
        (dict(cost_window_steps=0), "cost_window_steps"),
        (dict(replay_buffer_class=ReplayBuffer), "CostReplayBuffer"),
    ],
)
def test_bad_hyperparameters_raise(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        SACLag("MlpPolicy", make_toy(), **{"cost_limit": 0.1, **kwargs})  # type: ignore[arg-type]


def test_dict_observations_raise() -> None:
    env = gym.wrappers.TransformObservation(
        ActionThresholdEnv(),
        lambda obs: {"x": obs},
        gym.spaces.Dict({"x": gym.spaces.Box(-1.0, 1.0, (1,), np.float32)}),
    )
    with pytest.raises(ValueError, match=r"(?i)dict"):
        SACLag("MlpPolicy", env, cost_limit=0.1)


@pytest.mark.parametrize("optimize_memory_usage", [False, True])
def test_replay_buffer_costs_align_with_transitions(optimize_memory_usage: bool) -> None:
    # In the toy env cost = 1[a_0 > 0.5] and reward = a_0: each sample must agree
    model = SACLag(
        "MlpPolicy",
        make_toy(n_envs=2),
        cost_limit=0.1,
        optimize_memory_usage=optimize_memory_usage,
        replay_buffer_kwargs=dict(handle_timeout_termination=not optimize_memory_usage),
        **{**TINY, "learning_starts": 1000},
    )
    model.learn(100)
    batch = model.replay_buffer.sample(64)
    assert isinstance(batch, CostReplayBufferSamples)
    assert batch.costs.shape == batch.rewards.shape == (64, 1)
    assert th.equal(batch.costs, (batch.rewards > 0.5).float())


def test_hooks_feed_the_losses() -> None:
    """A subclass replaces the reward and cost the critics learn (TCL's use)."""

    class ZeroRewardSACLag(SACLag):
        calls: dict[str, int]

        def _rewards(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
            self.calls["rewards"] += 1
            return th.zeros_like(replay_data.rewards)

        def _costs(self, replay_data: CostReplayBufferSamples) -> th.Tensor:
            self.calls["costs"] += 1
            return th.full_like(replay_data.costs, 2.0)

    model = ZeroRewardSACLag(
        "MlpPolicy", make_toy(), cost_limit=0.1, cost_gamma=0.0, **{**TINY, "learning_rate": 1e-2}
    )
    model.calls = {"rewards": 0, "costs": 0}
    model.learn(120)
    assert model.calls == {"rewards": 100, "costs": 100}
    # With cost_gamma = 0 the cost critics regress on the hook's constant cost 2
    batch = model.replay_buffer.sample(32)
    q_c = th.cat(model.cost_critic(batch.observations, batch.actions), dim=1)
    assert q_c.mean().item() > 0.5

    model.cost_limit = None  # unconstrained: the cost hook is not called
    model.calls = {"rewards": 0, "costs": 0}
    model.learn(10, reset_num_timesteps=False)
    assert model.calls == {"rewards": 10, "costs": 0}


def test_loss_pieces() -> None:
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.1, **TINY).learn(40)
    batch = model.replay_buffer.sample(16)
    obs = batch.observations
    actions_pi, log_prob = model.actor.action_log_prob(obs)
    log_prob = log_prob.reshape(-1, 1)
    alpha = th.tensor(0.2)
    lam = 3.0
    q_r = th.min(*model.critic(obs, actions_pi))
    q_c = th.max(*model.cost_critic(obs, actions_pi))
    expected = (alpha * log_prob - (q_r - lam * q_c)).mean() / (1 + lam)
    actual = model.actor_loss(obs, actions_pi, log_prob, alpha, lam)
    assert th.allclose(actual, expected)
    sac_loss = (alpha * log_prob - q_r).mean()
    assert th.allclose(model.actor_loss(obs, actions_pi, log_prob, alpha, 0.0), sac_loss)

    # Cost critic target: c + cost_gamma * (1 - d) * max_j Q_c,j^target(s', a')
    with th.no_grad():
        next_actions, _ = model.actor.action_log_prob(batch.next_observations)
        target = batch.costs + (1 - batch.dones) * model.cost_gamma * th.max(
            *model.cost_critic_target(batch.next_observations, next_actions)
        )
    expected_loss = twin_critic_loss(model.cost_critic, obs, batch.actions, target)
    assert th.allclose(model.cost_critic_loss(batch, batch.costs, next_actions), expected_loss)


def test_policy_structure() -> None:
    model = SACLag("MlpPolicy", make_toy(), cost_limit=0.1, **TINY)
    assert isinstance(model.policy, SACLagPolicy)
    assert model.cost_critic.n_critics == 2
    assert model.cost_critic.optimizer is not model.critic.optimizer
    for p, q in zip(
        model.cost_critic.parameters(), model.cost_critic_target.parameters(), strict=True
    ):
        assert th.equal(p, q)
    single = SACLag(
        "MlpPolicy",
        make_toy(),
        cost_limit=0.1,
        **{**TINY, "policy_kwargs": dict(net_arch=[8, 8], n_cost_critics=1)},
    )
    assert single.cost_critic.n_critics == 1
    single.learn(30)
