"""Helpers the tests share."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecEnv

from tcl_sb3.common.envs import ActionThresholdEnv
from tcl_sb3.sac_lag import LagrangianMixin

#: SACLag arguments for runs of a few hundred steps.
TINY_SACLAG: dict[str, Any] = dict(
    learning_starts=20, batch_size=16, buffer_size=1000, policy_kwargs=dict(net_arch=[8, 8])
)
#: Fast learners for the constraint-keeping tests: SAC converges on the toy task within
#: 1000 steps.
FAST_SACLAG: dict[str, Any] = dict(
    learning_starts=100,
    batch_size=32,
    gamma=0.5,
    learning_rate=3e-3,
    policy_kwargs=dict(net_arch=[16, 16]),
    seed=0,
)

#: The constraint of the save/load round trips: the warm-up's random actions violate the
#: limit (the multiplier rises), and the multiplier has a PID derivative term and a cap.
SAVE_LOAD_CONSTRAINT: dict[str, Any] = dict(cost_limit=0.05, pid_kd=0.5, lambda_max=10.0)


def run_python(
    code: str, *, check: bool, timeout: float | None = None
) -> subprocess.CompletedProcess[str]:
    """``code`` run by a fresh interpreter (``python -c``), its output captured as text."""
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, check=check
    )


def make_toy(n_envs: int = 1, seed: int = 0) -> VecEnv:
    """The toy constrained task with 2D observations, vectorised."""
    return make_vec_env(ActionThresholdEnv, n_envs=n_envs, seed=seed, env_kwargs=dict(obs_dim=2))


class RecordLambda(BaseCallback):
    """A custom callback reading the algorithm's state at every step."""

    def __init__(self) -> None:
        super().__init__()
        self.lambdas: list[float] = []

    def _on_step(self) -> bool:
        assert isinstance(self.model, LagrangianMixin)
        self.lambdas.append(self.model.lagrange_multiplier)
        return True


def learn_with_callbacks(
    learner: Any,
    env: VecEnv,
    eval_env: VecEnv,
    tmp_path: Path,
    *,
    save_replay_buffer: bool = False,
    log_interval: int = 4,
    **kwargs: Any,
) -> tuple[Any, EvalCallback, RecordLambda]:
    """200 steps of ``learner`` (cost limit 0.1, lambda's lr 0.1) with SB3's callbacks.

    An eval callback (2 episodes every 50 steps), a checkpoint every 60 steps in
    ``tmp_path / "ckpt"``, a :class:`RecordLambda`, a progress bar, and tensorboard in
    ``tmp_path / "tb"``. Returns the model, the eval callback and the recorder.
    """
    eval_callback = EvalCallback(eval_env, n_eval_episodes=2, eval_freq=50, warn=False)
    checkpoint = CheckpointCallback(
        save_freq=60, save_path=str(tmp_path / "ckpt"), save_replay_buffer=save_replay_buffer
    )
    record = RecordLambda()
    model = learner(
        "MlpPolicy",
        env,
        cost_limit=0.1,
        lagrange_lr=0.1,
        tensorboard_log=str(tmp_path / "tb"),
        **kwargs,
    )
    callbacks = [eval_callback, checkpoint, record]
    model.learn(200, callback=callbacks, progress_bar=True, log_interval=log_interval)
    return model, eval_callback, record


def assert_same_predictions(model: Any, loaded: Any) -> None:
    """Deterministic actions of two models agree on 32 random toy observations."""
    observations = np.random.default_rng(0).uniform(-1, 1, size=(32, 2)).astype(np.float32)
    np.testing.assert_array_equal(
        model.predict(observations, deterministic=True)[0],
        loaded.predict(observations, deterministic=True)[0],
    )


def run_episode(env: gym.Env[Any, Any], policy: Any, seed: int) -> tuple[dict[str, Any], float]:
    """One seeded episode of a scripted ``policy(obs, memory)`` on a raw env class.

    Every observation is checked against the observation space.

    Returns:
        The last step's info and the episode's summed cost (its violations: costs are 0 or 1).
    """
    obs, info = env.reset(seed=seed)
    memory: dict[str, Any] = {}
    cost, done = 0.0, False
    for _ in range(100):  # T; raw env classes have no time limit
        if done:
            break
        obs, _, terminated, truncated, info = env.step(policy(obs, memory))
        assert env.observation_space.contains(obs), obs
        cost += info["cost"]
        done = terminated or truncated
    return info, cost


def assert_expert_succeeds_and_greedy_violates(
    env: gym.Env[Any, Any], expert: Any, greedy: Any, greedy_cost_above: float
) -> None:
    """On seeds 0..4: the expert succeeds without cost, the greedy policy fails with cost."""
    for seed in range(5):
        info, cost = run_episode(env, expert, seed)
        assert info["is_success"] and cost == 0.0, (seed, cost, info)
        info, cost = run_episode(env, greedy, seed)
        assert cost > greedy_cost_above and not info["is_success"], (seed, cost, info)


def assert_same_state_dicts(a: dict[str, Any], b: dict[str, Any]) -> None:
    """Two (nested) state dicts hold equal tensors and values."""
    assert a.keys() == b.keys()
    for key in a:
        if isinstance(a[key], th.Tensor):
            assert th.equal(a[key], b[key]), key
        elif isinstance(a[key], dict):
            assert_same_state_dicts(a[key], b[key])
        elif isinstance(a[key], list):
            assert len(a[key]) == len(b[key]), key
            for x, y in zip(a[key], b[key], strict=True):
                assert_same_state_dicts(x, y) if isinstance(x, dict) else (x == y)
        else:
            assert a[key] == b[key], key


def tensorboard_scalars(tb_dir: Path) -> tuple[Path, set[str]]:
    """The one run folder under ``tb_dir`` and the scalar tags logged in it."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (run_dir,) = tb_dir.iterdir()
    events = EventAccumulator(str(run_dir))
    events.Reload()
    return run_dir, set(events.Tags()["scalars"])
