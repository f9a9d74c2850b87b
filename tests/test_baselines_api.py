"""The baselines' plumbing: ICRL/ICL-Soft as SB3 algorithms (learned cost in info, logs,
save/load, errors), GC/AC's generator reward and the optional imitation dependency, and the
squashed reward net the constraints are stored with. Tiny budgets, one concern per test.
"""

from __future__ import annotations

import csv
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3.common.logger import configure

import tcl_gym  # noqa: F401
from tcl_sb3.baselines.common.learned_cost import LearnedCostVecEnvWrapper
from tcl_sb3.common.constraint import LearnedConstraint
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.common.reward_nets import MlpRewardNet, TransformedRewardNet, reward_net_from_config
from tcl_sb3.demonstrations import Transitions

from .helpers import run_python

ENV_ID = "TCL/WallFollow-v0"
SAC_TINY: dict[str, Any] = dict(
    learning_starts=30, batch_size=16, buffer_size=1000, policy_kwargs=dict(net_arch=[8, 8])
)
NET_TINY: dict[str, Any] = dict(
    constraint_net_arch=(8,), constraint_batch_size=16, constraint_update_interval=20, seed=0
)


def toy_demonstrations(n: int = 64, obs_dim: int = 1) -> Any:
    rng = np.random.default_rng(0)
    return Transitions(
        obs=rng.uniform(-1, 1, (n, obs_dim)).astype(np.float32),
        acts=rng.uniform(-0.9, 0.3, (n, 1)).astype(np.float32),
        next_obs=rng.uniform(-1, 1, (n, obs_dim)).astype(np.float32),
        dones=np.zeros(n, dtype=bool),
        infos=np.array([{}] * n),
    )


def learned_cost_classes() -> list[Any]:
    from tcl_sb3.baselines import ICRL, ICLSoft

    return [ICRL, ICLSoft]


# ---------------------------------------------------------------------- ICRL / ICL-Soft
@pytest.mark.parametrize("cls", learned_cost_classes(), ids=lambda c: c.__name__)
def test_forward_step_sees_the_learned_cost_and_keeps_the_true_one(cls: Any) -> None:
    model = cls("MlpPolicy", ENV_ID, **NET_TINY, **SAC_TINY)
    env = model.get_env()
    assert isinstance(env, LearnedCostVecEnvWrapper)
    obs = env.reset()
    constraint = model.constraint
    truth = gym.make(ENV_ID).unwrapped
    for _ in range(3):
        action = np.random.default_rng(0).uniform(-1, 1, (1, 2)).astype(np.float32)
        obs, _, _, infos = env.step(action)
        # the forward step's cost is the current learned c(s', a); the env's own is kept
        assert infos[0]["cost"] == pytest.approx(
            float(constraint.cost(obs[0], action[0])), abs=1e-5
        )
        assert infos[0]["true_cost"] == float(truth.cost(obs[0], action[0]))  # type: ignore[attr-defined]


@pytest.mark.parametrize("cls", learned_cost_classes(), ids=lambda c: c.__name__)
def test_learn_logs_save_load_and_continue(cls: Any, tmp_path: Path) -> None:
    model = cls("MlpPolicy", ActionThresholdEnv(), toy_demonstrations(), **NET_TINY, **SAC_TINY)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    model.learn(100, log_interval=1)
    assert model._n_constraint_updates == (100 - 30) // 20
    with open(tmp_path / "progress.csv") as file:
        header = next(csv.reader(file))
    for key in ("train/constraint_loss", "train/lagrange_multiplier", "train/n_constraint_updates"):
        assert key in header, key
    model.save(tmp_path / "model.zip")

    loaded = cls.load(tmp_path / "model.zip", env=ActionThresholdEnv())
    assert isinstance(loaded.get_env(), LearnedCostVecEnvWrapper)
    for a, b in zip(
        model.constraint_net.state_dict().values(),
        loaded.constraint_net.state_dict().values(),
        strict=True,
    ):
        assert th.equal(a, b)
    np.testing.assert_array_equal(loaded._expert_next_obs, model._expert_next_obs)
    obs = np.random.default_rng(0).uniform(-1, 1, (10, 1))
    act = np.random.default_rng(1).uniform(-1, 1, (10, 1))
    np.testing.assert_allclose(loaded.constraint.cost(obs, act), model.constraint.cost(obs, act))
    assert loaded.constraint.threshold == pytest.approx(model.constraint.threshold)
    assert loaded.lagrange.value == model.lagrange.value
    loaded.learn(40, reset_num_timesteps=False)
    assert loaded.num_timesteps == 140


def test_same_seed_same_constraint() -> None:
    from tcl_sb3.baselines import ICLSoft

    costs = []
    for _ in range(2):
        model = ICLSoft(
            "MlpPolicy", ActionThresholdEnv(), toy_demonstrations(), **NET_TINY, **SAC_TINY
        )
        model.learn(60)
        costs.append(model.constraint.cost(np.zeros((5, 1)), np.linspace(-1, 1, 5)[:, None]))
    np.testing.assert_array_equal(costs[0], costs[1])


def test_learned_cost_errors_say_what_to_pass() -> None:
    from tcl_sb3.baselines import ICRL, ICLSoft

    with pytest.raises(ValueError, match="demonstrations="):
        ICRL("MlpPolicy", ActionThresholdEnv(), **SAC_TINY)  # no id: nothing shipped
    with pytest.raises(ValueError, match="shape"):
        ICRL("MlpPolicy", ActionThresholdEnv(obs_dim=2), toy_demonstrations(), **SAC_TINY)
    bad: list[tuple[Any, dict[str, Any]]] = [
        (ICRL, {"regularizer_coef": 1.0}),
        (ICRL, {"max_forward_kl": 0.0}),
        (ICRL, {"constraint_update_interval": 0}),
        (ICRL, {"constraint_inputs": "action"}),
        (ICRL, {"constraint_activation": "nope"}),
        (ICRL, {"constraint_lr": -1.0}),
        (ICLSoft, {"cost_limit": 1.5}),
        (ICLSoft, {"cost_limit_type": "per_episode"}),
        (ICLSoft, {"penalty_coef": 0.0}),
    ]
    for cls, kwargs in bad:
        with pytest.raises(ValueError):
            cls("MlpPolicy", ActionThresholdEnv(), toy_demonstrations(), **{**SAC_TINY, **kwargs})


# ---------------------------------------------------------------------- GC / AC
def adversarial_classes() -> list[Any]:
    from tcl_sb3.baselines import AIRLConstraint, GAILConstraint

    return [GAILConstraint, AIRLConstraint]


ADV_TINY: dict[str, Any] = dict(
    constraint_inputs="state_action",
    constraint_net_arch=(8,),
    constraint_batch_size=16,
    gen_train_timesteps=20,
    learner_kwargs=SAC_TINY,
    seed=0,
)


@pytest.mark.parametrize("cls", adversarial_classes(), ids=lambda c: c.__name__)
def test_generator_reward_is_the_task_reward_plus_the_learned_term(cls: Any) -> None:
    learner = cls(ActionThresholdEnv(), toy_demonstrations(), **ADV_TINY)
    venv = learner.trainer.venv_train
    obs = venv.reset()
    action = np.array([[0.7]], dtype=np.float32)
    next_obs, reward, done, infos = venv.step(action)
    learned = learner.trainer.reward_train.predict_processed(obs, action, next_obs, done)
    assert infos[0]["original_env_rew"] == pytest.approx(0.7)  # ActionThresholdEnv: a_0
    assert reward[0] == pytest.approx(0.7 + learned[0], rel=1e-5)
    if cls.__name__ == "GAILConstraint":  # r + log D with D = sigmoid(L(s', a))
        with th.no_grad():
            logit = learner.constraint_net(th.tensor(next_obs), th.tensor(action))
        assert learned[0] == pytest.approx(float(th.nn.functional.logsigmoid(logit)), abs=1e-5)

    # imitation's debugging flag, set by a subclass: the task reward alone
    class GroundTruth(cls):
        _debug_use_ground_truth = True

    debug = GroundTruth(ActionThresholdEnv(), toy_demonstrations(), **ADV_TINY)
    debug.trainer.venv_train.reset()
    _, reward, _, _ = debug.trainer.venv_train.step(action)
    assert reward[0] == pytest.approx(0.7)


@pytest.mark.parametrize("cls", adversarial_classes(), ids=lambda c: c.__name__)
def test_adversarial_learn_and_constraint_threshold(cls: Any) -> None:
    learner = cls(ActionThresholdEnv(), toy_demonstrations(), **ADV_TINY)
    calls: list[int] = []
    learner.learn(50, callback=calls.append)  # two rounds of 20, the rest not run
    assert calls == [0, 1] and learner.num_timesteps == 40
    constraint = learner.constraint
    assert isinstance(constraint, LearnedConstraint)
    demos = toy_demonstrations()
    assert constraint.threshold == pytest.approx(
        float(constraint.cost(demos.next_obs, demos.acts).max())
    )
    with pytest.raises(ValueError, match="gen_train_timesteps"):
        learner.learn(10)


def test_adversarial_errors() -> None:
    from stable_baselines3 import SAC

    from tcl_sb3.baselines import AIRLConstraint, GAILConstraint

    env = ActionThresholdEnv()
    with pytest.raises(ValueError, match="demonstrations="):
        GAILConstraint(env, **ADV_TINY)
    bad: list[dict[str, Any]] = [
        {"constraint_inputs": "action"},
        {"constraint_activation": "nope"},
        {"constraint_batch_size": 1000},
        {"gen_train_timesteps": 0},
        {"constraint_lr": 0.0},
        {"gen_algo": SAC("MlpPolicy", env)},  # together with learner_kwargs
        {"env_kwargs": {"threshold": 0.2}},  # kwargs need an env id
    ]
    for kwargs in bad:
        with pytest.raises(ValueError):
            GAILConstraint(env, toy_demonstrations(), **{**ADV_TINY, **kwargs})
    with pytest.raises(ValueError, match="potential_net_arch"):
        AIRLConstraint(env, toy_demonstrations(), potential_net_arch=(0,), **ADV_TINY)


def test_missing_imitation_names_the_install_command(monkeypatch: pytest.MonkeyPatch) -> None:
    from tcl_sb3.baselines import AIRLConstraint, GAILConstraint

    for name in ("imitation.algorithms.adversarial.airl", "imitation.algorithms.adversarial.gail"):
        monkeypatch.setitem(sys.modules, name, None)
    for cls in (GAILConstraint, AIRLConstraint):
        with pytest.raises(ImportError, match=r"pip install --no-deps imitation==1\.0\.1"):
            cls(ActionThresholdEnv(), toy_demonstrations(), **ADV_TINY)


def test_baselines_import_without_imitation() -> None:
    code = (
        "import sys; sys.modules['imitation'] = None\n"
        "from tcl_sb3.baselines.registry import METHODS\n"
        "from tcl_sb3.baselines import GAILConstraint, AIRLConstraint, ICRL, FeatureConstraint\n"
        "c = METHODS['fc'].learn('TCL/WallFollow-v0', seed=0, total_timesteps=0)\n"
        "try:\n"
        "    METHODS['gc'].learn('TCL/WallFollow-v0', seed=0, total_timesteps=10)\n"
        "except ImportError as e:\n"
        "    assert 'pip install --no-deps imitation==1.0.1' in str(e), e\n"
        "    print('ok')\n"
    )
    out = run_python(code, check=False, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().endswith("ok")


# ---------------------------------------------------------------------- registry budgets
def test_registry_budgets() -> None:
    from tcl_sb3.baselines.registry import METHODS

    for name in ("tcl", "icrl", "icl_soft", "gc", "ac"):
        with pytest.raises(ValueError, match="total_timesteps"):
            METHODS[name].learn(ENV_ID, seed=0, total_timesteps=0)
    with pytest.raises(ValueError, match="total_timesteps"):
        METHODS["fc"].learn(ENV_ID, seed=0, total_timesteps=-1)
    # env_kwargs make the env; FC reads its spaces and the shipped demonstrations
    fc = METHODS["fc"].learn(ENV_ID, seed=0, total_timesteps=0, env_kwargs={"band": (0.09, 0.11)})
    assert fc.obs_indices == [2]


# ---------------------------------------------------------------------- squashed nets
def test_transformed_reward_net_config_round_trip_and_errors() -> None:
    th.manual_seed(0)
    base = MlpRewardNet(3, 2, hidden_sizes=(4,))
    x, a = th.randn(5, 3), th.rand(5, 2) * 2 - 1
    for transform, fn in (("sigmoid", th.sigmoid), ("log_sigmoid", th.nn.functional.logsigmoid)):
        net = TransformedRewardNet(base, transform)  # type: ignore[arg-type]
        assert th.allclose(net(x, a), fn(base(x, a)))
        rebuilt = reward_net_from_config(net.config())
        rebuilt.load_state_dict(net.state_dict())
        assert th.allclose(rebuilt(x, a), net(x, a))
    with pytest.raises(ValueError, match="transform"):
        TransformedRewardNet(base, "tanh")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="MlpRewardNet"):
        TransformedRewardNet(TransformedRewardNet(base, "sigmoid"), "sigmoid")  # type: ignore[arg-type]
    config = TransformedRewardNet(base, "sigmoid").config()
    nested = {**config, "base": config}
    with pytest.raises(ValueError, match="base"):
        reward_net_from_config(nested)
    with pytest.raises(ValueError, match="transform"):
        reward_net_from_config({**config, "transform": "exp"})
