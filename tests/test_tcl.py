"""TCL: runs on every 2D env, shipped demonstrations, save/load, determinism, errors, and a
reward-decomposition sanity check with a known answer (and its two ablations).

Tiny budgets, one concern per test, as sb3-contrib's tests.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import configure

import tcl_gym
from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.common.reward_nets import GroundTruthRewardNet
from tcl_sb3.demonstrations import flatten_trajectories, load_demonstrations
from tcl_sb3.sac_lag import CostReplayBufferSamples, LagrangianMixin, SACBase, SACLag
from tcl_sb3.tcl import TCL, DecompositionConfig, RewardLearningConfig

#: Tiny networks and batches; ``TINY_REWARD`` / ``TINY_DECOMPOSITION`` are the fields of the
#: two configurations, so that a test can change one of them.
TINY_REWARD: dict[str, Any] = dict(net_arch=(16, 16), task_net_arch=(8,), batch_size=32)
TINY_DECOMPOSITION: dict[str, Any] = dict(batch_size=16, uniform_samples=4, policy_samples=4)
TINY: dict[str, Any] = dict(
    learning_starts=50,
    batch_size=32,
    buffer_size=2000,
    policy_kwargs=dict(net_arch=[16, 16]),
    reward_learning=RewardLearningConfig(**TINY_REWARD),
    decomposition=DecompositionConfig(**TINY_DECOMPOSITION),
    seed=0,
)


def tiny(reward: dict[str, Any] | None = None, decomposition: dict[str, Any] | None = None) -> Any:
    """TINY with some fields of the two configurations changed."""
    return {
        **TINY,
        "reward_learning": RewardLearningConfig(**{**TINY_REWARD, **(reward or {})}),
        "decomposition": DecompositionConfig(**{**TINY_DECOMPOSITION, **(decomposition or {})}),
    }


LOGGED = [
    "train/irl_loss",
    "train/rd_loss",
    "train/kl",
    "train/bellman_residual",
    "train/reward_demo_mean",
    "train/reward_agent_mean",
]


class CountSteps(BaseCallback):
    def __init__(self) -> None:
        super().__init__()
        self.calls = 0

    def _on_step(self) -> bool:
        self.calls += 1
        return True


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_learn_on_every_2d_env_with_shipped_demonstrations(env_id: str, tmp_path: Path) -> None:
    model = TCL("MlpPolicy", env_id, **TINY)  # no `demonstrations`: the shipped ones
    assert model._demo_next_obs is not None and len(model._demo_next_obs) == 3200
    assert model.task_feature_indices == list(
        type(model.get_env().get_attr("unwrapped")[0]).task_feature_indices  # type: ignore[union-attr]
    )
    model.set_logger(configure(str(tmp_path), ["csv"]))
    callback = CountSteps()
    model.learn(300, callback=callback, log_interval=1)
    assert callback.calls == 300
    with open(tmp_path / "progress.csv") as file:
        header = next(csv.reader(file))
    for key in LOGGED:
        assert key in header, key

    constraint = model.constraint
    env = gym.make(env_id)
    env.reset(seed=0)
    action = env.action_space.sample()
    next_obs, *_ = env.step(action)
    assert np.isfinite(constraint.cost(next_obs, action))
    # The threshold is the max of the learned cost over the demonstrations (paper's xi)
    demos = flatten_trajectories(load_demonstrations(env_id))
    assert constraint.threshold == pytest.approx(
        float(constraint.cost(demos.next_obs, demos.acts).max()), abs=1e-5
    )
    assert np.all(constraint.cost(demos.next_obs, demos.acts) <= constraint.threshold + 1e-5)


def test_mirror_demonstrations_adds_the_images_to_d_e() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    from tcl_sb3.demonstrations import mirror_demonstrations

    demos = load_demonstrations("TCL/TrayCarry-v0")[:2]
    env = gym.make("TCL/TrayCarry-v0")
    flat = flatten_trajectories(demos)
    both = mirror_demonstrations(demos, env)
    n = len(flat.obs)
    assert len(both.obs) == 2 * n
    images, image_acts = env.unwrapped.mirror(flat.next_obs, flat.acts)  # type: ignore[attr-defined]
    np.testing.assert_allclose(both.next_obs[n:], images, rtol=0, atol=0)
    np.testing.assert_allclose(both.acts[n:], image_acts)
    assert both.next_obs[n:, 1].min() < -0.1  # leftward speeds: the rightward carries mirrored
    vec = mirror_demonstrations(demos, DummyVecEnv([lambda: gym.make("TCL/TrayCarry-v0")]))
    np.testing.assert_array_equal(vec.next_obs, both.next_obs)

    model = TCL(
        "MlpPolicy", "TCL/TrayCarry-v0", demonstrations=demos, mirror_demonstrations=True, **TINY
    )
    assert model._demo_next_obs is not None and len(model._demo_next_obs) == 2 * n
    np.testing.assert_allclose(model._demo_next_obs, both.next_obs)
    model.learn(60)
    with pytest.raises(ValueError, match="declares no mirror symmetry"):
        TCL("MlpPolicy", "TCL/WallFollow-v0", mirror_demonstrations=True, **TINY)
    with pytest.raises(ValueError, match="not its own mirror image"):
        mirror_demonstrations(demos, gym.make("TCL/TrayCarry-v0", object="L"))


def test_explicit_demonstrations_and_env_objects(tmp_path: Path) -> None:
    demos = load_demonstrations("TCL/Wipe-v0")[:4]
    env = gym.make("TCL/Wipe-v0")
    model = TCL("MlpPolicy", env, demonstrations=demos, **TINY)
    assert model._demo_next_obs is not None and len(model._demo_next_obs) == 400
    np.testing.assert_array_equal(model._demo_next_obs, flatten_trajectories(demos).next_obs)
    model.learn(100)
    # A path in imitation's format, and Transitions, work too
    from tcl_sb3.demonstrations import save

    save(tmp_path / "demos", demos)
    for given in (tmp_path / "demos", flatten_trajectories(demos)):
        other = TCL("MlpPolicy", "TCL/Wipe-v0", demonstrations=given, **TINY)
        np.testing.assert_array_equal(other._demo_next_obs, model._demo_next_obs)


def test_errors_say_what_to_pass() -> None:
    # An env with no id: no shipped demonstrations
    with pytest.raises(ValueError, match="demonstrations="):
        TCL("MlpPolicy", ActionThresholdEnv(obs_dim=2), **TINY)
    # Demonstrations but no task features
    demos = _synthetic_demonstrations()
    with pytest.raises(ValueError, match="task_feature_indices="):
        TCL("MlpPolicy", ActionThresholdEnv(obs_dim=2), demonstrations=demos, **TINY)
    model = TCL(
        "MlpPolicy",
        ActionThresholdEnv(obs_dim=2),
        demonstrations=demos,
        task_feature_indices=[0],
        **TINY,
    )
    model.learn(60)
    with pytest.raises(ValueError, match="shape"):
        TCL(
            "MlpPolicy",
            ActionThresholdEnv(obs_dim=3),
            demonstrations=demos,
            task_feature_indices=[0],
            **TINY,
        )
    bad: list[dict[str, Any]] = [
        {"reward_learning": {"inputs": "action"}},
        {"reward_learning": {"task_feature_transform": "log"}},
        {"reward_learning": {"l2_coef": -1.0}},
        {"decomposition": {"kl_coef": float("nan")}},
        {"decomposition": {"batch_size": 0}},
        {"reward_learning": {"lr": 0.0}},
        {"decomposition": {"uniform_samples": 1, "policy_samples": 0}},
    ]
    for kwargs in bad:
        with pytest.raises(ValueError):
            TCL("MlpPolicy", "TCL/WallFollow-v0", **{**TINY, **kwargs})


CONFIG_ERRORS: list[tuple[type, dict[str, Any], str]] = [
    (RewardLearningConfig, {"structure": "product"}, "structure"),
    (RewardLearningConfig, {"inputs": "action"}, "inputs"),
    (RewardLearningConfig, {"task_feature_transform": "log"}, "task_feature_transform"),
    (RewardLearningConfig, {"net_arch": (16, 0)}, "net_arch"),
    (RewardLearningConfig, {"task_net_arch": 8}, "task_net_arch"),
    (RewardLearningConfig, {"lr": 0.0}, "lr"),
    (RewardLearningConfig, {"update_interval": 0}, "update_interval"),
    (RewardLearningConfig, {"batch_size": 2.5}, "batch_size"),
    (RewardLearningConfig, {"l2_coef": -1.0}, "l2_coef"),
    (RewardLearningConfig, {"grad_penalty_coef": float("nan")}, "grad_penalty_coef"),
    (DecompositionConfig, {"kl_coef": -0.5}, "kl_coef"),
    (DecompositionConfig, {"bellman_coef": "1"}, "bellman_coef"),
    (DecompositionConfig, {"lr": -3e-4}, "lr"),
    (DecompositionConfig, {"update_interval": None}, "update_interval"),
    (DecompositionConfig, {"batch_size": 0}, "batch_size"),
    (DecompositionConfig, {"uniform_samples": -1}, "uniform_samples"),
    (DecompositionConfig, {"policy_samples": 1.5}, "policy_samples"),
    (DecompositionConfig, {"uniform_samples": 1, "policy_samples": 0}, "uniform_samples"),
    (DecompositionConfig, {"task_critic_net_arch": [64, "x"]}, "task_critic_net_arch"),
]


@pytest.mark.parametrize(
    ("config", "fields", "name"),
    CONFIG_ERRORS,
    ids=[f"{c.__name__}-{n}-{v!r}" for c, v, n in CONFIG_ERRORS],
)
def test_config_errors_name_the_field(config: type, fields: dict[str, Any], name: str) -> None:
    with pytest.raises(ValueError, match=rf"`{config.__name__}\.{name}`"):
        config(**fields)
    # The same check through TCL, given the configuration as a mapping
    argument = "reward_learning" if config is RewardLearningConfig else "decomposition"
    with pytest.raises(ValueError, match=rf"`{config.__name__}\.{name}`"):
        TCL("MlpPolicy", "TCL/WallFollow-v0", **{**TINY, argument: fields})


def test_configs_are_frozen_typed_and_read_from_mappings() -> None:
    config = RewardLearningConfig(net_arch=[32], task_net_arch=np.array([8, 8]))
    assert config.net_arch == (32,) and config.task_net_arch == (8, 8)  # tuples of int
    with pytest.raises(AttributeError):
        config.lr = 1.0  # type: ignore[misc]
    model = TCL(
        "MlpPolicy",
        "TCL/WallFollow-v0",
        **{**TINY, "reward_learning": {"batch_size": 16}, "decomposition": None},
    )
    assert model.reward_learning == RewardLearningConfig(batch_size=16)
    assert model.decomposition == DecompositionConfig()
    with pytest.raises(ValueError, match=r"`decomposition` has no field 'alpha'.*bellman_coef"):
        TCL("MlpPolicy", "TCL/WallFollow-v0", **{**TINY, "decomposition": {"alpha": 1.0}})
    with pytest.raises(ValueError, match=r"`reward_learning` must be a RewardLearningConfig"):
        TCL("MlpPolicy", "TCL/WallFollow-v0", **{**TINY, "reward_learning": 3})


def test_tcl_is_not_a_lagrangian_learner(tmp_path: Path) -> None:
    """TCL needs SAC's pieces, not the Lagrangian: no cost critics, multiplier or limit."""
    assert issubclass(TCL, SACBase) and issubclass(SACLag, SACBase)
    assert not issubclass(TCL, (LagrangianMixin, SACLag))
    model = TCL("MlpPolicy", "TCL/WallFollow-v0", **TINY)
    assert not model.constrained
    for name in ("lagrange", "lagrange_multiplier", "cost_limit", "cost_critic"):
        assert not hasattr(model, name), name
    assert model.policy.cost_critic is None and model.policy.cost_critic_target is None
    assert not any("cost_critic" in name for name in model.policy.state_dict())
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(120, log_interval=1)
    with open(tmp_path / "progress.csv") as file:
        header = next(csv.reader(file))
    assert "rollout/ep_cost_mean" in header  # the env's cost is logged ...
    assert not any(key in header for key in ("train/lagrange_multiplier", "train/cost_value"))
    assert "train/cost_critic_loss" not in header  # ... and never learned


def _synthetic_demonstrations() -> Any:
    from tcl_sb3.demonstrations import Transitions

    rng = np.random.default_rng(0)
    n = 64
    return Transitions(
        obs=rng.uniform(-1, 1, (n, 2)).astype(np.float32),
        acts=rng.uniform(-1, 1, (n, 1)).astype(np.float32),
        next_obs=rng.uniform(-1, 1, (n, 2)).astype(np.float32),
        dones=np.zeros(n, dtype=bool),
        infos=np.array([{}] * n),
    )


def _state(model: TCL) -> dict[str, Any]:
    names, _ = model._get_torch_save_params()
    out = {}
    for name in names:
        obj: Any = model
        for part in name.split("."):
            obj = getattr(obj, part)
        out[name] = obj.state_dict()
    return out


def _assert_same(a: Any, b: Any) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _assert_same(a[key], b[key])
    elif isinstance(a, list | tuple):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _assert_same(x, y)
    elif isinstance(a, th.Tensor):
        assert th.equal(a, b)
    else:
        assert a == b


@pytest.mark.parametrize("structure", ["additive", "residual"])
def test_save_load_restores_every_net(tmp_path: Path, structure: str) -> None:
    model = TCL("MlpPolicy", "TCL/WallFollow-v0", **tiny(reward={"structure": structure}))
    model.learn(200)
    names, _ = model._get_torch_save_params()
    for name in ("reward_net", "task_reward_net", "task_critic", "task_critic_target"):
        assert name in names
    assert "reward_optimizer" in names and "decomposition_optimizer" in names
    model.save(tmp_path / "tcl.zip")

    loaded = TCL.load(tmp_path / "tcl.zip", env=gym.make("TCL/WallFollow-v0"))
    assert loaded.reward_learning.structure == structure
    _assert_same(_state(model), _state(loaded))
    np.testing.assert_array_equal(loaded._demo_next_obs, model._demo_next_obs)
    np.testing.assert_array_equal(loaded._demo_actions, model._demo_actions)
    obs = np.random.default_rng(0).normal(size=(20, 3)).astype(np.float32)
    act = np.random.default_rng(1).uniform(-1, 1, (20, 2))
    np.testing.assert_array_equal(
        loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0]
    )
    for prop in ("constraint", "task_reward", "reward"):
        a, b = getattr(model, prop), getattr(loaded, prop)
        np.testing.assert_array_equal(a.predict(obs, act), b.predict(obs, act))
    assert loaded.constraint.threshold == model.constraint.threshold
    assert loaded.decomposition.kl_coef == model.decomposition.kl_coef
    assert loaded.decomposition == model.decomposition and loaded.task_feature_indices == [0, 1]
    loaded.learn(60)  # keeps training with the stored demonstrations

    # Loading without an env works for inference
    inference = TCL.load(tmp_path / "tcl.zip")
    np.testing.assert_array_equal(
        inference.constraint.cost(obs, act), model.constraint.cost(obs, act)
    )


def test_additive_structure_keeps_the_constraint_off_the_task_inputs() -> None:
    model = TCL("MlpPolicy", "TCL/WallFollow-v0", **TINY)
    assert model.reward_learning.structure == "additive"  # the default
    assert model.constraint_obs_indices == [2]  # WallFollow's one non-task component, d_wall
    model.learn(150)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(32, 3))
    act = rng.uniform(-1, 1, (32, 2))
    cost = model.constraint.cost(obs, act)
    assert np.ptp(cost) > 0.0  # a real function of d_wall
    # c = -r_c reads d_wall only: moving the goal-relative displacement changes nothing
    moved = obs.copy()
    moved[:, :2] = rng.normal(size=(32, 2))
    np.testing.assert_allclose(model.constraint.cost(moved, act), cost, rtol=0, atol=1e-6)
    # ... and the state only (RewardLearningConfig.inputs="state" by default)
    np.testing.assert_allclose(model.constraint.cost(obs, -act), cost, rtol=0, atol=1e-6)
    # r_theta = r_p + r_c exactly (Eq. problem), and the IRL step trains both terms
    np.testing.assert_allclose(
        model.reward.reward(obs, act),
        model.task_reward.reward(obs, act) - model.constraint.cost(obs, act),
        rtol=0,
        atol=1e-5,
    )
    trained = {id(p) for group in model.reward_optimizer.param_groups for p in group["params"]}
    assert {id(p) for p in model.task_reward_net.parameters()} <= trained
    assert model.residual_reward_net is not None
    assert {id(p) for p in model.residual_reward_net.parameters()} <= trained
    # Every non-task component is a default input (Wipe: all but the x progress); explicit
    # ones win
    assert TCL("MlpPolicy", "TCL/Wipe-v0", **TINY).constraint_obs_indices == [1, 2, 3, 4]
    explicit = TCL("MlpPolicy", "TCL/Wipe-v0", constraint_obs_indices=[2, 4], **TINY)
    assert explicit.residual_reward_net is not None
    assert explicit.residual_reward_net.obs_indices == [2, 4]
    with pytest.raises(ValueError, match="structure"):
        TCL("MlpPolicy", "TCL/WallFollow-v0", **tiny(reward={"structure": "product"}))
    with pytest.raises(ValueError, match="constraint_obs_indices"):
        TCL(
            "MlpPolicy",
            "TCL/WallFollow-v0",
            constraint_obs_indices=[2],
            **tiny(reward={"structure": "residual"}),
        )


def test_deterministic_under_a_seed() -> None:
    costs = []
    for _ in range(2):
        model = TCL("MlpPolicy", "TCL/WallFollow-v0", **TINY)
        model.learn(150)
        obs = np.random.default_rng(0).normal(size=(10, 3))
        costs.append(model.constraint.cost(obs, np.zeros((10, 2))))
    np.testing.assert_array_equal(costs[0], costs[1])


def test_properties_are_snapshots(tmp_path: Path) -> None:
    model = TCL("MlpPolicy", "TCL/WallFollow-v0", **TINY)
    model.learn(80)
    constraint, task_reward = model.constraint, model.task_reward
    assert isinstance(constraint, LearnedConstraint) and isinstance(task_reward, LearnedReward)
    obs = np.random.default_rng(0).normal(size=(10, 3))
    before = constraint.cost(obs, np.zeros((10, 2)))
    model.learn(80, reset_num_timesteps=False)
    np.testing.assert_array_equal(constraint.cost(obs, np.zeros((10, 2))), before)
    loaded = LearnedConstraint.load(constraint.save(tmp_path / "c.npz"))
    np.testing.assert_array_equal(loaded.cost(obs, np.zeros((10, 2))), before)


def test_progress_bar_and_state_only_linear_options() -> None:
    model = TCL(
        "MlpPolicy",
        "TCL/WallFollow-v0",
        demonstration_ratio=0.25,
        **tiny(
            reward=dict(
                task_net_arch=(),
                inputs="state",
                task_feature_transform="norm",
                grad_penalty_coef=1.0,
                update_interval=2,
            ),
            decomposition=dict(policy_samples=0, update_interval=3),
        ),
    )
    model.learn(120, progress_bar=True)
    assert model.residual_reward_net is not None
    assert model.residual_reward_net.use_action is False
    assert len(model.task_reward_net.hidden_sizes) == 0  # type: ignore[union-attr]


class GroundTruthTaskRewardTCL(TCL):
    """Debugging: ``r_p`` regressed on the env's true ``task_reward`` instead of learned by
    ``J_RD`` (imitation's ``debug_use_ground_truth`` idea), so that the rest of the pipeline
    can be checked against a correct task reward. Needs a ``DummyVecEnv`` of a ``tcl_gym``
    env (the additive structure)."""

    def _setup_model(self) -> None:
        super()._setup_model()
        assert self.residual_reward_net is not None and self.env is not None
        assert isinstance(self.action_space, gym.spaces.Box)
        # r_p follows the truth; the IRL step fits r_c around it
        self.reward_optimizer = th.optim.Adam(
            self.residual_reward_net.parameters(), lr=self.reward_learning.lr
        )
        self.truth = GroundTruthRewardNet(
            self.env.get_attr("task_reward", [0])[0],
            int(self.observation_space.shape[0]),  # type: ignore[index]
            int(self.action_space.shape[0]),
            self.action_space.low,
            self.action_space.high,
        )

    def decomposition_loss(
        self, replay_data: CostReplayBufferSamples
    ) -> tuple[th.Tensor, dict[str, th.Tensor]]:
        truth = self.truth(replay_data.next_observations, replay_data.actions)
        prediction = self.task_reward_net(replay_data.next_observations, replay_data.actions)
        loss = (prediction - truth).square().mean()
        return loss, {"rd_loss": loss.detach(), "task_reward_mean": prediction.detach().mean()}


def test_debug_ground_truth_task_reward() -> None:
    model = GroundTruthTaskRewardTCL(
        "MlpPolicy",
        "TCL/WallFollow-v0",
        **tiny(
            reward=dict(task_net_arch=(32, 32), task_feature_transform="norm"),
            decomposition=dict(lr=3e-3),
        ),
    )
    model.learn(150)
    for _ in range(300):  # more regression steps on the collected data
        model.decomposition_step(model.replay_buffer.sample(64))
    env = gym.make("TCL/WallFollow-v0").unwrapped
    obs = model.replay_buffer.next_observations[:150, 0]
    act = model.replay_buffer.actions[:150, 0]
    truth = env.task_reward(obs, act)  # type: ignore[attr-defined]
    learned = model.task_reward.reward(obs, act)
    assert np.corrcoef(truth, learned)[0, 1] > 0.9


# --------------------------------------------------------------------------------------
# Reward-decomposition sanity check: a known answer, and the two ablations


class ShiftEnv(gym.Env[np.ndarray, np.ndarray]):
    """``s' = s + 0.5 a`` in the plane; only its spaces are used (batches are synthetic)."""

    task_feature_indices = (0,)
    observation_space = gym.spaces.Box(-2.0, 2.0, shape=(2,), dtype=np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return np.zeros(2, dtype=np.float32), {}

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        return np.zeros(2, dtype=np.float32), 0.0, False, True, {}


def task_term(next_obs: th.Tensor) -> th.Tensor:
    """The task reward, on the task feature s'_0 only."""
    return -next_obs[:, 0].square()


def penalty_term(next_obs: th.Tensor) -> th.Tensor:
    """A known penalty on the other feature s'_1 (the 'constraint')."""
    return -2.0 * th.relu(next_obs[:, 1].abs() - 0.3)


class FixedQTCL(TCL):
    """TCL whose total critic is fixed to the known answer: with gamma = 0,
    ``Q(s, a) = r(s', a) = task(s') + penalty(s')`` for ``s' = s + 0.5 a``."""

    def _q_total(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        next_obs = obs + 0.5 * actions
        return (task_term(next_obs) + penalty_term(next_obs)).reshape(-1, 1)


def synthetic_batch(n: int, generator: th.Generator) -> CostReplayBufferSamples:
    obs = 2.0 * th.rand(n, 2, generator=generator) - 1.0
    actions = 2.0 * th.rand(n, 2, generator=generator) - 1.0
    zeros = th.zeros(n, 1)
    return CostReplayBufferSamples(obs, actions, obs + 0.5 * actions, zeros, zeros, zeros)


def decompose(kl_coef: float, bellman_coef: float, steps: int = 300) -> tuple[float, float]:
    """Train only the decomposition against the fixed Q; return corr(r_c, penalty) and
    corr(r_c, task) on fresh samples, with r_c = r - r_p.

    The temperature is 1 (the paper's ``exp(Q)``): at a small temperature the energy-based
    policies are nearly greedy and the KL constrains ``Q_p`` near the argmax only, so the
    decomposition converges more slowly (measured: corr(r_c, task) 0.34 after 600 steps
    at 0.1, 0.05 after 300 at 1).
    """
    th.manual_seed(0)
    model = FixedQTCL(
        "MlpPolicy",
        ShiftEnv(),
        demonstrations=_synthetic_demonstrations_2d(),
        gamma=0.0,
        ent_coef=1.0,
        reward_learning=RewardLearningConfig(task_net_arch=(32, 32)),
        decomposition=DecompositionConfig(
            kl_coef=kl_coef,
            bellman_coef=bellman_coef,
            lr=3e-3,
            task_critic_net_arch=[64, 64],
            uniform_samples=24,
            policy_samples=8,
        ),
        policy_kwargs=dict(net_arch=[16, 16]),
        buffer_size=10,
        seed=0,
    )
    generator = th.Generator().manual_seed(0)
    for _ in range(steps):
        model.decomposition_step(synthetic_batch(32, generator))
    test = synthetic_batch(2000, generator)
    with th.no_grad():
        r_p = model.task_reward_net(test.next_observations, test.actions)
    task, penalty = task_term(test.next_observations), penalty_term(test.next_observations)
    r_c = (task + penalty - r_p).numpy()
    return (
        float(np.corrcoef(r_c, penalty.numpy())[0, 1]),
        float(np.corrcoef(r_c, task.numpy())[0, 1]),
    )


def _synthetic_demonstrations_2d() -> Any:
    from tcl_sb3.demonstrations import Transitions

    n = 16
    zeros = np.zeros((n, 2), dtype=np.float32)
    return Transitions(
        obs=zeros, acts=zeros, next_obs=zeros, dones=np.zeros(n, bool), infos=np.array([{}] * n)
    )


def decomposition_recovered(corr_penalty: float, corr_task: float) -> bool:
    """The sanity criterion: r_c follows the penalty and not the task term."""
    return corr_penalty > 0.9 and abs(corr_task) < 0.2


def test_decomposition_recovers_the_known_penalty() -> None:
    corr_penalty, corr_task = decompose(kl_coef=1.0, bellman_coef=1.0)
    assert decomposition_recovered(corr_penalty, corr_task), (corr_penalty, corr_task)


@pytest.mark.parametrize(
    ("kl_coef", "bellman_coef"), [(0.0, 1.0), (1.0, 0.0)], ids=["no-KL", "no-Bellman"]
)
def test_decomposition_fails_without_either_term(kl_coef: float, bellman_coef: float) -> None:
    corr_penalty, corr_task = decompose(kl_coef=kl_coef, bellman_coef=bellman_coef)
    assert not decomposition_recovered(corr_penalty, corr_task), (corr_penalty, corr_task)


def test_energy_kl_is_zero_for_equal_energies_up_to_a_state_offset() -> None:
    model = TCL("MlpPolicy", "TCL/WallFollow-v0", **TINY)
    obs = th.as_tensor(np.random.default_rng(0).normal(size=(8, 3)), dtype=th.float32)
    alpha = th.tensor([0.2])
    # Q_p := the task critic; make Q := Q_p + f(s) by overriding the total critic

    def same_plus_offset(o: th.Tensor, a: th.Tensor) -> th.Tensor:
        with th.no_grad():
            return model.task_critic(o, a)[0] + 5.0 * o[:, :1].square()

    model._q_total = same_plus_offset  # type: ignore[method-assign]
    with th.no_grad():
        assert model.energy_kl(obs, alpha).item() == pytest.approx(0.0, abs=1e-5)

    def different(o: th.Tensor, a: th.Tensor) -> th.Tensor:
        return -10.0 * (a - 0.5).square().sum(dim=1, keepdim=True)

    model._q_total = different  # type: ignore[method-assign]
    with th.no_grad():
        assert model.energy_kl(obs, alpha).item() > 0.1


class NormShiftEnv(ShiftEnv):
    """Declares the paper's ``R_p`` on the norm of its task features."""

    task_feature_indices = (0, 1)
    task_feature_transform = "norm"


def test_task_feature_transform_from_the_env() -> None:
    demos = _synthetic_demonstrations_2d()
    with pytest.raises(ValueError, match="constraint_obs_indices"):
        TCL("MlpPolicy", NormShiftEnv(), demonstrations=demos, **TINY)  # no index left for r_c
    model = TCL(
        "MlpPolicy", NormShiftEnv(), demonstrations=demos, constraint_obs_indices=[1], **TINY
    )
    assert model.task_feature_transform == "norm"
    assert model.task_reward_net.feature_transform == "norm"  # type: ignore[union-attr]
    model = TCL("MlpPolicy", ShiftEnv(), demonstrations=demos, **TINY)
    assert model.task_feature_transform == "none"
    assert model.constraint_obs_indices == [1]  # the non-task index
    explicit = TCL(
        "MlpPolicy",
        NormShiftEnv(),
        demonstrations=demos,
        **tiny(reward={"task_feature_transform": "none", "structure": "residual"}),
    )
    assert explicit.task_feature_transform == "none"


def test_learn_without_a_budget_trains_the_documented_default(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # The package's headline usage, TCL("MlpPolicy", env).learn(), trains for the main job's
    # budget; the budget is made tiny here so the call runs it to the end.
    import tcl_sb3.tcl.tcl as tcl_module
    from tcl_sb3.cli import build_parser
    from tcl_sb3.pipeline import PipelineConfig

    assert PipelineConfig().tcl_steps == tcl_module.DEFAULT_LEARN_TIMESTEPS
    demo = build_parser().parse_args(["demo"])
    assert demo.tcl_steps == tcl_module.DEFAULT_LEARN_TIMESTEPS
    monkeypatch.setattr(tcl_module, "DEFAULT_LEARN_TIMESTEPS", 60)
    model = TCL("MlpPolicy", "TCL/WallFollow-v0", **tiny()).learn()
    assert model.num_timesteps == 60


@pytest.mark.parametrize("env_id", tcl_gym.ENV_IDS_2D)
def test_no_declared_constraint_feature_reaches_tcl_by_default(
    env_id: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """r_c's default inputs are every non-task component, whatever the env declares."""
    cls = tcl_gym.env_class(env_id)
    obs_dim = gym.make(env_id).observation_space.shape[0]
    task = set(cls.task_feature_indices)
    expected = [i for i in range(obs_dim) if i not in task]
    # An env that declared other constraint features (or none) gives TCL the same inputs
    for declared in (cls.constraint_feature_indices, (), (obs_dim - 1,)):
        monkeypatch.setattr(cls, "constraint_feature_indices", declared)
        model = TCL("MlpPolicy", env_id, **TINY)
        assert model.constraint_obs_indices == expected
        assert model.residual_reward_net is not None
        assert model.residual_reward_net.obs_indices == expected
