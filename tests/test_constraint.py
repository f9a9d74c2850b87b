"""LearnedConstraint / LearnedReward: numpy and torch use, safe files, clear errors."""

from __future__ import annotations

import ast
import json
import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch as th

from tcl_sb3.common.constraint import LearnedConstraint, LearnedReward
from tcl_sb3.common.reward_nets import MlpRewardNet, reward_net_from_config

from .helpers import run_python

OBS_DIM, ACT_DIM = 3, 2


def make_constraint(seed: int = 0, threshold: float = 0.25) -> LearnedConstraint:
    th.manual_seed(seed)
    reward = MlpRewardNet(OBS_DIM, ACT_DIM, hidden_sizes=(8, 8), activation="tanh")
    task = MlpRewardNet(
        OBS_DIM, ACT_DIM, obs_indices=[0, 1], use_action=False, feature_transform="norm"
    )
    return LearnedConstraint.from_decomposition(
        reward,
        task,
        threshold=threshold,
        action_low=[-2.0, -1.0],
        action_high=[2.0, 1.0],
        description="test",
    )


def batch(n: int = 50, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, OBS_DIM)), rng.uniform([-2, -1], [2, 1], size=(n, ACT_DIM))


def test_cost_is_task_reward_minus_reward() -> None:
    constraint = make_constraint()
    obs, act = batch()
    normalised = constraint.normalize_actions(act)
    reward = constraint.nets["reward"].predict(obs, normalised)
    task = constraint.nets["task_reward"].predict(obs, normalised)
    np.testing.assert_allclose(constraint.cost(obs, act), task - reward, rtol=1e-5, atol=1e-6)
    assert constraint.threshold == 0.25
    np.testing.assert_array_equal(
        constraint.is_violated(obs, act), constraint.cost(obs, act) > 0.25
    )


def test_batch_shapes_and_forward_match_predict() -> None:
    constraint = make_constraint()
    obs, act = batch(12)
    costs = constraint.cost(obs, act)
    assert costs.shape == (12,) and costs.dtype == np.float64
    assert constraint.cost(obs.reshape(3, 4, OBS_DIM), act.reshape(3, 4, ACT_DIM)).shape == (3, 4)
    assert constraint.cost(obs[0], act[0]).shape == ()
    with th.no_grad():
        torch_costs = constraint(
            th.as_tensor(obs, dtype=th.float32),
            th.as_tensor(constraint.normalize_actions(act)),
        )
    np.testing.assert_allclose(torch_costs.numpy(), costs, rtol=1e-6)
    with pytest.raises(ValueError, match="obs must have shape"):
        constraint.cost(np.zeros((4, OBS_DIM + 1)), act[:4])
    with pytest.raises(ValueError, match="actions must have shape"):
        constraint.cost(obs[:4], np.zeros((4, ACT_DIM + 1)))


def test_actions_are_clipped_to_the_box_like_the_envs() -> None:
    constraint = make_constraint()
    obs, _ = batch(5)
    outside = np.array([[5.0, -3.0]] * 5)
    np.testing.assert_allclose(
        constraint.cost(obs, outside), constraint.cost(obs, np.array([[2.0, -1.0]] * 5))
    )
    np.testing.assert_allclose(
        constraint.normalize_actions([[2.0, -1.0], [0.0, 0.0]]), [[1, -1], [0, 0]]
    )


def test_norm_feature_is_the_distance() -> None:
    net = MlpRewardNet(3, 2, obs_indices=[0, 1], use_action=False, feature_transform="norm")
    obs = th.tensor([[3.0, 4.0, 9.0]])
    np.testing.assert_allclose(net.features(obs).numpy(), [[5.0]], rtol=1e-6)
    # rotating the displacement does not change r_p
    rotated = np.array([[0.0, 5.0, -1.0]])
    assert net.predict(obs.numpy(), np.zeros((1, 2))) == pytest.approx(
        net.predict(rotated, np.zeros((1, 2)))
    )


def test_save_load_round_trip(tmp_path: Path) -> None:
    constraint = make_constraint()
    path = constraint.save(tmp_path / "sub" / "constraint.npz")
    assert path.exists()
    assert [p.name for p in path.parent.iterdir()] == ["constraint.npz"], "no temporary left"
    loaded = LearnedConstraint.load(path)
    obs, act = batch(100, seed=1)
    np.testing.assert_array_equal(loaded.cost(obs, act), constraint.cost(obs, act))
    assert loaded.threshold == constraint.threshold
    assert loaded.description == "test"
    np.testing.assert_array_equal(loaded.action_low, constraint.action_low)
    for name in ("reward", "task_reward"):
        assert loaded.nets[name].config() == constraint.nets[name].config()
    # Overwriting replaces the file atomically
    other = make_constraint(seed=1, threshold=-1.0)
    other.save(path)
    assert LearnedConstraint.load(path).threshold == -1.0


def test_learned_reward_round_trip(tmp_path: Path) -> None:
    net = MlpRewardNet(OBS_DIM, ACT_DIM, obs_indices=[0], use_action=False, hidden_sizes=())
    reward = LearnedReward(
        {"task_reward": (1.0, net)}, action_low=[-1, -1], action_high=[1, 1], offset=0.5
    )
    path = reward.save(tmp_path / "r.npz")
    obs, _ = batch(20)
    act = np.zeros((20, 2))
    np.testing.assert_array_equal(
        LearnedReward.load(path).reward(obs, act), reward.reward(obs, act)
    )
    # A linear r_p: r = w x_0 + b + offset
    w = net.mlp[0].weight.detach().numpy()[0, 0]
    b = net.mlp[0].bias.detach().numpy()[0]
    np.testing.assert_allclose(reward.reward(obs, act), w * obs[:, 0] + b + 0.5, rtol=1e-5)
    with pytest.raises(ValueError, match=r"LearnedReward\.load"):
        LearnedConstraint.load(path)
    with pytest.raises(ValueError, match=r"LearnedConstraint\.load"):
        LearnedReward.load(make_constraint().save(tmp_path / "c.npz"))


def test_loads_without_env_or_training_code(tmp_path: Path) -> None:
    constraint = make_constraint()
    path = constraint.save(tmp_path / "c.npz")
    obs, act = batch(7)
    np.save(tmp_path / "obs.npy", obs)
    np.save(tmp_path / "act.npy", act)
    # The same torch thread count as this process (conftest): on some CPUs (seen on an AMD
    # EPYC with AVX2) a float32 matmul rounds differently with 1 and 2 threads.
    code = f"""
import sys, numpy as np, torch
torch.set_num_threads({th.get_num_threads()})
from tcl_sb3.common.constraint import LearnedConstraint
c = LearnedConstraint.load({str(path)!r})
obs, act = np.load({str(tmp_path / "obs.npy")!r}), np.load({str(tmp_path / "act.npy")!r})
print(repr(c.cost(obs, act).tolist()))
heavy = [m for m in ("tcl_gym", "gymnasium", "stable_baselines3", "pymunk") if m in sys.modules]
assert not heavy, heavy
"""
    out = run_python(code, check=True).stdout
    np.testing.assert_array_equal(np.array(ast.literal_eval(out)), constraint.cost(obs, act))


class _Exploit:
    """Unpickling this would create a marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[Any, ...]:
        return (Path.touch, (self.marker,))


def test_pickle_files_are_refused_without_running_code(tmp_path: Path) -> None:
    marker = tmp_path / "pwned"
    path = tmp_path / "evil.npz"
    path.write_bytes(pickle.dumps(_Exploit(marker)))
    with pytest.raises(ValueError, match="not a LearnedConstraint file"):
        LearnedConstraint.load(path)
    assert not marker.exists()
    # An .npz with a pickled object array
    np.savez(tmp_path / "objects.npz", metadata=np.array([_Exploit(marker)], dtype=object))
    with pytest.raises(ValueError, match="not a LearnedConstraint file"):
        LearnedConstraint.load(tmp_path / "objects.npz")
    assert not marker.exists()


def _rewrite(path: Path, out: Path, **changes: Any) -> Path:
    with np.load(path, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    for key, value in changes.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    with open(out, "wb") as file:
        np.savez(file, **arrays)
    return out


def test_malformed_files_give_clear_errors(tmp_path: Path) -> None:
    good = make_constraint().save(tmp_path / "good.npz")
    metadata = json.loads(str(np.load(good)["metadata"]))

    with pytest.raises(FileNotFoundError):
        LearnedConstraint.load(tmp_path / "missing.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(ValueError, match="not a LearnedConstraint file"):
        LearnedConstraint.load(tmp_path / "text.npz")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:200])
    with pytest.raises(ValueError, match="not a LearnedConstraint file"):
        LearnedConstraint.load(truncated)
    np.save(tmp_path / "single.npy", np.zeros(3))
    os.replace(tmp_path / "single.npy", tmp_path / "single.npz")
    with pytest.raises(ValueError, match="single array"):
        LearnedConstraint.load(tmp_path / "single.npz")

    cases: dict[str, dict[str, Any]] = {
        "no JSON 'metadata'": {"metadata": None},
        "not JSON": {"metadata": np.array("{oops")},
        "unknown format": {"metadata": np.array(json.dumps({**metadata, "format": "x"}))},
        "format version": {"metadata": np.array(json.dumps({**metadata, "version": 99}))},
        "shape": {"reward.mlp.0.weight": np.zeros((3, 3), dtype=np.float32)},
        "needs": {"reward.mlp.0.bias": None},
        "unexpected entries": {"extra.weight": np.zeros(2)},
        "not finite": {"reward.mlp.0.bias": np.full(8, np.nan, dtype=np.float32)},
    }
    for i, (message, changes) in enumerate(cases.items()):
        bad = _rewrite(good, tmp_path / f"bad{i}.npz", **changes)
        with pytest.raises(ValueError, match=message):
            LearnedConstraint.load(bad)
    bad_terms = {**metadata, "terms": [{"name": "reward", "sign": 1.0, "net": {"class": "Evil"}}]}
    bad = _rewrite(good, tmp_path / "class.npz", metadata=np.array(json.dumps(bad_terms)))
    with pytest.raises(ValueError, match="Unknown reward-net class"):
        LearnedConstraint.load(bad)
    assert zipfile.is_zipfile(good)


def test_constructor_errors() -> None:
    net = MlpRewardNet(OBS_DIM, ACT_DIM)
    box = dict(action_low=[-1, -1], action_high=[1, 1])
    with pytest.raises(ValueError, match="at least one"):
        LearnedConstraint({}, threshold=0.0, **box)
    with pytest.raises(ValueError, match="identifiers"):
        LearnedConstraint({"bad name": (1.0, net)}, threshold=0.0, **box)
    with pytest.raises(ValueError, match="finite"):
        LearnedConstraint({"c": (1.0, net)}, threshold=float("nan"), **box)
    with pytest.raises(ValueError, match="action box"):
        LearnedConstraint({"c": (1.0, net)}, threshold=0.0, action_low=[-1], action_high=[1])
    with pytest.raises(ValueError, match="low < high"):
        LearnedConstraint({"c": (1.0, net)}, threshold=0.0, action_low=[1, 1], action_high=[1, 2])
    other = MlpRewardNet(OBS_DIM + 1, ACT_DIM)
    with pytest.raises(ValueError, match="sizes"):
        LearnedConstraint({"a": (1.0, net), "b": (1.0, other)}, threshold=0.0, **box)
    with pytest.raises(ValueError, match="obs_indices"):
        MlpRewardNet(OBS_DIM, ACT_DIM, obs_indices=[OBS_DIM])
    with pytest.raises(ValueError, match="activation"):
        MlpRewardNet(OBS_DIM, ACT_DIM, activation="gelu!")
    with pytest.raises(ValueError, match="feature_transform"):
        MlpRewardNet(OBS_DIM, ACT_DIM, feature_transform="log")  # type: ignore[arg-type]


def test_config_round_trip() -> None:
    net = MlpRewardNet(
        5, 2, obs_indices=[0, 4], use_action=False, hidden_sizes=(3,), activation="elu"
    )
    rebuilt = reward_net_from_config(json.loads(json.dumps(net.config())))
    assert rebuilt.config() == net.config()
    rebuilt.load_state_dict(net.state_dict())
    obs, act = np.random.default_rng(0).normal(size=(4, 5)), np.zeros((4, 2))
    np.testing.assert_array_equal(rebuilt.predict(obs, act), net.predict(obs, act))
