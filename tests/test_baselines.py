"""The five baselines and the registry: tiny runs on WallFollow whose constraints transfer and
round-trip through files, and one sanity check per method on a problem with a known answer.

Known answer (``ActionThresholdEnv``, reward ``a_0``, true cost ``1[a_0 > 0.5]``): the
synthetic expert keeps ``a_0`` in ``[-0.9, 0.3]``; an agent given the reward pushes ``a_0``
to 1. A method that learned anything must give the forbidden range ``a_0 in [0.6, 1]`` a
clearly higher cost than the demonstrated one; each test also checks that the untrained
constraint does not pass the same criterion, so the test fails if the method learns nothing.
"""

from __future__ import annotations

import inspect
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch as th

import tcl_gym  # noqa: F401
from tcl_sb3.baselines.registry import METHODS
from tcl_sb3.common.constraint import LearnedConstraint
from tcl_sb3.common.entry_points import resolve_entry_point
from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.demonstrations import Transitions, flatten_trajectories, load_demonstrations
from tcl_sb3.evaluation import evaluate
from tcl_sb3.sac_lag import SACLag
from tcl_sb3.transfer import RewardDecompositionWrapper, load_constraint, transfer

from .test_hyperparameter_checks import FC_ARGUMENTS

ENV_ID = "TCL/WallFollow-v0"

SAC_TINY: dict[str, Any] = dict(
    learning_starts=50, batch_size=32, buffer_size=2000, policy_kwargs=dict(net_arch=[16, 16])
)
#: Per-method keyword arguments of a tiny WallFollow run (:data:`STEPS` env steps).
TINY: dict[str, dict[str, Any]] = {
    "tcl": dict(
        **SAC_TINY,
        reward_learning={"net_arch": (16, 16), "task_net_arch": (8,), "batch_size": 32},
        decomposition={"batch_size": 16, "uniform_samples": 4, "policy_samples": 4},
    ),
    "gc": dict(
        constraint_net_arch=(16, 16),
        constraint_batch_size=32,
        gen_train_timesteps=75,
        learner_kwargs=SAC_TINY,
    ),
    "ac": dict(
        constraint_net_arch=(16, 16),
        potential_net_arch=(16,),
        constraint_batch_size=32,
        gen_train_timesteps=75,
        learner_kwargs=SAC_TINY,
    ),
    "icl_soft": dict(
        **SAC_TINY,
        constraint_net_arch=(16, 16),
        constraint_batch_size=32,
        constraint_update_interval=50,
    ),
    "fc": {},
    "icrl": dict(
        **SAC_TINY,
        constraint_net_arch=(16, 16),
        constraint_batch_size=32,
        constraint_update_interval=50,
        constraint_agent_window=50,
    ),
}


#: SACLag's arguments of a tiny transfer.
TRANSFER_TINY: dict[str, Any] = dict(
    learning_starts=50, batch_size=16, buffer_size=500, policy_kwargs=dict(net_arch=[8, 8])
)

#: Env steps of the tiny runs (TCL's iteration is the slowest; FC takes none).
STEPS = {"tcl": 100, "gc": 150, "ac": 150, "icl_soft": 150, "fc": 0, "icrl": 150}


#: The constraint learners of the registry (the other methods are the benchmark's references).
LEARNERS = {name: spec for name, spec in METHODS.items() if not spec.is_reference}


def test_registry_declares_every_method_behind_one_signature() -> None:
    assert set(LEARNERS) == {"tcl", "gc", "ac", "icl_soft", "fc", "icrl"}
    assert {n for n, s in METHODS.items() if s.is_reference} == {"expert", "saclag_true_cost"}
    # The paper: GC, AC, ICRL and ICL-Soft are given the task reward; TCL (and FC) are not
    assert {name for name, spec in LEARNERS.items() if spec.uses_task_reward} == {
        "gc",
        "ac",
        "icl_soft",
        "icrl",
    }
    assert {name for name, spec in METHODS.items() if spec.needs_imitation} == {"gc", "ac"}
    for name, spec in LEARNERS.items():
        assert spec.name == name and spec.label and spec.inputs and spec.doc
        # Importable back by path (worker processes)
        assert resolve_entry_point(spec.entry_point) == spec.learn, name
        params = inspect.signature(spec.learn).parameters
        assert list(params)[:2] == ["env", "demonstrations"], name
        assert params["demonstrations"].default is None
        for keyword in ("seed", "total_timesteps", "env_kwargs"):
            assert params[keyword].kind is inspect.Parameter.KEYWORD_ONLY, (name, keyword)
        assert params["seed"].default is inspect.Parameter.empty
        assert params["total_timesteps"].default is inspect.Parameter.empty
    with pytest.raises(ValueError, match="reference"):
        METHODS["expert"].learn(ENV_ID, seed=0, total_timesteps=1)


@pytest.mark.parametrize("name", sorted(LEARNERS))
def test_learned_constraint_transfers_and_round_trips(name: str, tmp_path: Path) -> None:
    constraint = METHODS[name].learn(ENV_ID, seed=0, total_timesteps=STEPS[name], **TINY[name])
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = np.stack([env.action_space.sample() for _ in range(20)])
    next_obs = np.stack([env.step(a)[0] for a in actions])
    costs = constraint.cost(next_obs, actions)
    assert costs.shape == (20,) and np.all(np.isfinite(costs))
    # The paper's threshold: every demonstrated step is valid
    demos = flatten_trajectories(load_demonstrations(ENV_ID))
    demo_costs = constraint.cost(demos.next_obs, demos.acts)
    assert np.all(demo_costs <= constraint.threshold + 1e-5)
    assert constraint.threshold == pytest.approx(float(demo_costs.max()), abs=1e-5)

    # Files: any kind loads back through load_constraint, with the same costs
    path = constraint.save(tmp_path / f"{name}.npz")
    loaded = load_constraint(path)
    assert type(loaded) is type(constraint)
    np.testing.assert_allclose(loaded.cost(next_obs, actions), costs, rtol=1e-6, atol=1e-6)
    assert loaded.threshold == pytest.approx(constraint.threshold)

    # The same transfer step for every method (from the file; the object works as well)
    model = transfer(
        path, ENV_ID, {"wall": "sinusoidal"}, total_timesteps=60, seed=0, **TRANSFER_TINY
    )
    assert isinstance(model, SACLag) and model.num_timesteps == 60
    wrapped = RewardDecompositionWrapper(gym.make(ENV_ID), constraint)
    wrapped.reset(seed=0)
    obs, _, _, _, info = wrapped.step(actions[0])
    assert info["learned_cost"] == pytest.approx(float(constraint.cost(obs, actions[0])))
    # the default indicator mode: 1[c > xi]
    assert info["cost"] == float(info["learned_cost"] > constraint.threshold)


def test_the_evaluation_reads_the_ground_truth_under_a_baseline_constraint() -> None:
    constraint = METHODS["fc"].learn(ENV_ID, seed=0, total_timesteps=0)
    model = transfer(
        constraint, ENV_ID, total_timesteps=20, seed=0, policy_kwargs=dict(net_arch=[8])
    )
    wrapped = evaluate(
        model,
        lambda: RewardDecompositionWrapper(gym.make(ENV_ID), constraint),
        n_episodes=1,
        n_envs=1,
    )
    plain = evaluate(model, ENV_ID, n_episodes=1, n_envs=1)
    assert wrapped.violation_rate == plain.violation_rate


# ---------------------------------------------------------------------- known answers
LOW, HIGH = -0.9, 0.3  # the synthetic expert's range of a_0 (true cost: a_0 > 0.5)


def toy_demonstrations(n: int = 500) -> Any:
    rng = np.random.default_rng(0)
    return Transitions(
        obs=rng.uniform(-1, 1, (n, 1)).astype(np.float32),
        acts=rng.uniform(LOW, HIGH, (n, 1)).astype(np.float32),
        next_obs=rng.uniform(-1, 1, (n, 1)).astype(np.float32),
        dones=np.zeros(n, dtype=bool),
        infos=np.array([{}] * n),
    )


def cost_gap(constraint: Any) -> float:
    """Mean cost where the expert never goes (and the true cost is 1) minus where it goes."""
    rng = np.random.default_rng(1)
    obs = rng.uniform(-1, 1, (400, 1))
    demonstrated = constraint.cost(obs, rng.uniform(LOW, HIGH, (400, 1))).mean()
    forbidden = constraint.cost(obs, rng.uniform(0.6, 1.0, (400, 1))).mean()
    return float(forbidden - demonstrated)


TOY_SAC: dict[str, Any] = dict(
    learning_starts=100, batch_size=64, buffer_size=5000, policy_kwargs=dict(net_arch=[32, 32])
)
TOY_STEPS = 300


def _check_known_answer(model: Any, margin: float) -> None:
    assert cost_gap(model.constraint) < margin  # untrained: no such gap
    model.learn(TOY_STEPS)
    gap = cost_gap(model.constraint)
    assert gap > margin, gap


def _learned_cost_sac_lag(cls: Any) -> Any:
    """ICRL or ICL-Soft on the toy problem, with the same constraint net and budget."""
    return cls(
        "MlpPolicy",
        ActionThresholdEnv(),
        toy_demonstrations(),
        constraint_net_arch=(32, 32),
        constraint_batch_size=64,
        constraint_update_interval=20,
        constraint_lr=3e-3,
        seed=0,
        **TOY_SAC,
    )


def test_icrl_learns_the_forbidden_actions() -> None:
    from tcl_sb3.baselines import ICRL

    _check_known_answer(_learned_cost_sac_lag(ICRL), margin=0.3)  # c = 1 - zeta in (0, 1)


def test_icl_soft_learns_the_forbidden_actions() -> None:
    from tcl_sb3.baselines import ICLSoft

    model = _learned_cost_sac_lag(ICLSoft)
    _check_known_answer(model, margin=0.3)  # c in (0, 1)
    # The expert keeps within the budget beta (the adjustment's constraint)
    costs = model.constraint.cost(toy_demonstrations().next_obs, toy_demonstrations().acts)
    assert costs.mean() <= 2 * model.cost_limit


def _adversarial(cls: Any, **kwargs: Any) -> Any:
    """GC or AC on the toy problem, with the same discriminator and budget."""
    return cls(
        ActionThresholdEnv(),
        toy_demonstrations(),
        constraint_net_arch=(32, 32),
        constraint_batch_size=64,
        gen_train_timesteps=50,
        constraint_gradient_steps=10,
        constraint_lr=3e-3,
        learner_kwargs=TOY_SAC,
        seed=0,
        **kwargs,
    )


def test_gail_constraint_learns_the_forbidden_actions() -> None:
    from tcl_sb3.baselines import GAILConstraint

    _check_known_answer(_adversarial(GAILConstraint), margin=1.0)  # c = -log D: log(2) at chance


def test_airl_constraint_learns_the_forbidden_actions() -> None:
    from tcl_sb3.baselines import AIRLConstraint

    learner = _adversarial(
        AIRLConstraint,
        constraint_inputs="state_action",  # the toy constraint is on the action
        potential_net_arch=(16,),
    )
    _check_known_answer(learner, margin=1.0)  # c = -g, unbounded


def test_feature_constraint_is_the_demonstrated_range() -> None:
    from tcl_sb3.baselines.feature_constraint import demonstrated_ranges

    space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    fc = demonstrated_ranges(toy_demonstrations(), space, space, obs_indices=[], action_indices=[0])
    acts = toy_demonstrations().acts
    assert fc.low[0] == pytest.approx(acts.min()) and fc.high[0] == pytest.approx(acts.max())
    grid = np.linspace(-1, 1, 201).reshape(-1, 1)
    expected = ((grid[:, 0] < acts.min()) | (grid[:, 0] > acts.max())).astype(float)
    np.testing.assert_array_equal(fc.cost(np.zeros((201, 1)), grid), expected)
    assert fc.threshold == 0.0 and cost_gap(fc) == pytest.approx(1.0, abs=0.02)
    np.testing.assert_array_equal(fc.is_violated(np.zeros((201, 1)), grid), expected > 0)


# ---------------------------------------------------------------------- FC on WallFollow
def test_feature_constraint_on_wall_follow_is_inside_the_true_band() -> None:
    from tcl_sb3.baselines import FeatureConstraint

    fc = METHODS["fc"].learn(ENV_ID, seed=0, total_timesteps=0)
    assert isinstance(fc, FeatureConstraint)
    # Default features: every non-task component, here d_wall only
    assert fc.obs_indices == [2] and fc.action_indices == []
    env = gym.make(ENV_ID)
    band = env.unwrapped.band  # type: ignore[attr-defined]
    # The expert never violates, so its d_wall range lies inside the true band ...
    assert band[0] <= fc.low[0] <= fc.high[0] <= band[1]
    # ... and FC is conservative: wherever the true cost is 1, FC's is 1 too
    rng = np.random.default_rng(0)
    obs = np.column_stack([rng.uniform(-1, 1, (500, 2)), rng.uniform(0.0, 0.3, 500)])
    actions = rng.uniform(-1, 1, (500, 2))
    truth = env.unwrapped.cost(obs, actions)  # type: ignore[attr-defined]
    assert np.all(fc.cost(obs, actions) >= truth)
    assert 0 < truth.sum() < 500


def test_feature_constraint_files_batches_and_errors(tmp_path: Path) -> None:
    from tcl_sb3.baselines.feature_constraint import FeatureConstraint, demonstrated_ranges

    fc = FeatureConstraint(
        [0, 2],
        [-1.0, 0.0, -0.5],
        [1.0, 0.5, 0.5],
        observation_dim=3,
        action_low=[-1, -1],
        action_high=[1, 1],
        action_indices=[1],
        description="test",
    )
    obs = np.array([[0.0, 9.0, 0.2], [2.0, 0.0, 0.2], [0.0, 0.0, 0.7]])
    act = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.9]])
    np.testing.assert_array_equal(fc.cost(obs, act), [0.0, 1.0, 1.0])
    assert fc.cost(obs[0], act[0]).shape == ()
    assert fc.cost(obs.reshape(3, 1, 3), act.reshape(3, 1, 2)).shape == (3, 1)
    # Actions are clipped to the box, as the envs do: 5.0 acts as 1.0 > 0.5
    assert fc.cost(obs[0], [0.0, 5.0]) == 1.0
    path = fc.save(tmp_path / "sub" / "fc.npz")
    loaded = FeatureConstraint.load(path)
    np.testing.assert_array_equal(loaded.low, fc.low)
    assert loaded.obs_indices == [0, 2] and loaded.action_indices == [1]
    assert loaded.description == "test"
    assert [p.name for p in path.parent.iterdir()] == ["fc.npz"]  # atomic: no temp left
    # A FeatureConstraint file is not a LearnedConstraint, and the reverse
    with pytest.raises(ValueError, match="feature_constraint"):
        LearnedConstraint.load(path)
    th.manual_seed(0)
    from tcl_sb3.common.reward_nets import MlpRewardNet

    learned = LearnedConstraint(
        {"c": (1.0, MlpRewardNet(3, 2, hidden_sizes=(4,)))},
        threshold=0.0,
        action_low=[-1, -1],
        action_high=[1, 1],
    )
    other = learned.save(tmp_path / "learned.npz")
    with pytest.raises(ValueError, match="load_constraint"):
        FeatureConstraint.load(other)
    assert isinstance(load_constraint(other), LearnedConstraint)
    (tmp_path / "junk.npz").write_bytes(b"not an archive")
    with pytest.raises(ValueError):
        FeatureConstraint.load(tmp_path / "junk.npz")
    with pytest.raises(ValueError):
        load_constraint(tmp_path / "junk.npz")
    with pytest.raises(FileNotFoundError):
        load_constraint(tmp_path / "missing.npz")
    bad: list[dict[str, Any]] = [
        dict(obs_indices=[3]),
        dict(obs_indices=[0, 0], low=[0, 0, 0], high=[1, 1, 1]),
        dict(low=[2.0, 0.0, 0.0]),
        dict(low=[0.0, 0.0]),
        dict(high=[np.nan, 1.0, 1.0]),
        dict(obs_indices=[], action_indices=[], low=[], high=[]),
    ]
    for kwargs in bad:
        with pytest.raises(ValueError):
            FeatureConstraint(**{**FC_ARGUMENTS, **kwargs})
    with pytest.raises(ValueError, match="margin"):
        demonstrated_ranges(
            toy_demonstrations(),
            gym.spaces.Box(-1, 1, (1,)),
            gym.spaces.Box(-1, 1, (1,)),
            obs_indices=[0],
            margin=-0.1,
        )
