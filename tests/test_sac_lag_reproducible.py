"""SACLag's seeded CPU runs against checksums of their final networks.

``RECORDED`` holds, for four short seeded runs (gradient and PID multiplier, per-step and
per-episode limits, max and mean cost-critic reduction, unconstrained), SHA-256 prefixes
of the final actor, reward critics and cost critics and the final multiplier, recorded on
the machine described by ``SIGNATURE``. Any change in the arithmetic of SACLag's update
(an operation reordered, a random draw added or moved) changes them. torch's float32 CPU
kernels round differently across CPU models and instruction sets, so on another machine
the comparison is skipped; the checksums themselves are recomputed there by running this
file's ``CASES``.
"""

from __future__ import annotations

import hashlib
import platform
from collections.abc import Iterator
from typing import Any

import pytest
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from tcl_sb3 import SACLag
from tcl_sb3.common.envs import ActionThresholdEnv

#: The runs: SACLag arguments beyond the shared tiny ones below.
CASES: dict[str, dict[str, Any]] = {
    "grad_step": dict(cost_limit=0.1, lagrange_lr=0.1),
    "pid_episode": dict(
        cost_limit=0.5,
        cost_limit_type="per_episode",
        lagrange_update="pid",
        pid_kp=1.0,
        pid_ki=0.1,
        pid_kd=0.5,
        lambda_max=3.0,
        ent_coef=0.2,
    ),
    "mean_unconstrained": dict(cost_limit=None),
    "mean_reduction": dict(
        cost_limit=0.05,
        cost_critic_reduction="mean",
        cost_gamma=0.9,
        gradient_steps=2,
        target_update_interval=2,
    ),
}

#: Where ``RECORDED`` was measured (see :func:`signature`).
SIGNATURE = {
    "machine": "x86_64",
    "vendor": "AuthenticAMD",
    "family": "25",
    "model": "1",
    "stepping": "1",
    "torch": "2.13.0+cpu",
    "torch_capability": "AVX2",
}

RECORDED: dict[str, dict[str, str]] = {
    "grad_step": {
        "actor": "07bc38d56228a608",
        "critic": "fc61fcd4f7fc81ec",
        "cost": "8bff5ccf970a7312",
        "lam": "4.012218971555534",
    },
    "pid_episode": {
        "actor": "2bd76ed2e7713580",
        "critic": "f08f8548b30e8f2a",
        "cost": "92b6657b099eac96",
        "lam": "3.0",
    },
    "mean_unconstrained": {
        "actor": "8e97d2c9be6f21f1",
        "critic": "9e82f25faad2421c",
        "cost": "f5d75e4993c6ef56",
        "lam": "0.0",
    },
    "mean_reduction": {
        "actor": "8ef92f4d606e832d",
        "critic": "688668a775fe1341",
        "cost": "b88f5865903c99d9",
        "lam": "0.44044528617800893",
    },
}


def signature() -> dict[str, str]:
    """The CPU (``/proc/cpuinfo``'s first processor), torch build and torch's kernel set."""
    keys = {"vendor_id": "vendor", "cpu family": "family", "model": "model", "stepping": "stepping"}
    found = {"machine": platform.machine()}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if not line.strip():
                    break
                key, _, value = line.partition(":")
                if key.strip() in keys:
                    found.setdefault(keys[key.strip()], value.strip())
    except OSError:
        pass
    found["torch"] = th.__version__
    found["torch_capability"] = str(th.backends.cpu.get_cpu_capability())
    return found


def digest(module: th.nn.Module) -> str:
    """SHA-256 prefix of a module's state dict (names and raw bytes, in name order)."""
    h = hashlib.sha256()
    for name, value in sorted(module.state_dict().items()):
        h.update(name.encode())
        h.update(value.detach().cpu().numpy().tobytes())
    return h.hexdigest()[:16]


def run(case: str) -> dict[str, str]:
    """The checksums of one run of ``CASES[case]`` (400 env steps, 2 envs, seed 0, CPU)."""
    env = make_vec_env(ActionThresholdEnv, n_envs=2, seed=0, env_kwargs=dict(obs_dim=2))
    model = SACLag(
        "MlpPolicy",
        env,
        learning_starts=50,
        batch_size=32,
        buffer_size=2000,
        policy_kwargs=dict(net_arch=[16, 16]),
        seed=0,
        device="cpu",
        **CASES[case],
    )
    model.learn(400)
    return {
        "actor": digest(model.actor),
        "critic": digest(model.critic),
        "cost": digest(model.cost_critic),
        "lam": repr(model.lagrange_multiplier),
    }


@pytest.fixture
def one_thread() -> Iterator[None]:
    threads = th.get_num_threads()
    th.set_num_threads(1)
    try:
        yield
    finally:
        th.set_num_threads(threads)


@pytest.mark.parametrize("case", sorted(CASES))
def test_seeded_run_matches_the_recorded_checksums(case: str, one_thread: None) -> None:
    if signature() != SIGNATURE:
        pytest.skip(f"checksums recorded on {SIGNATURE}, this machine is {signature()}")
    assert run(case) == RECORDED[case]
