"""The whole TCL pipeline in one call: demonstrations -> constraint -> new task -> metrics.

:func:`run_pipeline` is what ``tcl demo`` runs (the README's main job):

1. **Constraint learning.** :class:`~tcl_sb3.tcl.TCL` learns from the demonstrations
   shipped for the env (the demonstration scenario) and yields the learned constraint
   ``c = -r_c`` with its threshold ``xi`` (saved as ``constraint.npz``) and the task
   reward ``r_p`` (``task_reward.npz``).
2. **Transfer** (paper Sec. "Generalization of Learned Constraints"). SACLag trains a new
   policy in a novel scenario (e.g. random sinusoidal walls) with the env's task reward
   and the learned constraint at ``xi`` (:func:`tcl_sb3.transfer.transfer`).
3. **References.** The demonstration expert (the policy that recorded the shipped
   demonstrations, :func:`tcl_sb3.experts.demonstration_expert`) re-used unchanged, and
   an unconstrained SAC trained in the novel scenario with the same budget and data (it
   ignores the constraint: the upper bound on goal completion).
4. **Evaluation** with the ground-truth cost (:func:`tcl_sb3.evaluation.evaluate`), and a
   figure of the learned cost against the variable the true constraint reads (e.g.
   ``d_wall``), with the decomposition correlations of the paper's Fig. corr.

Every phase reports its progress (env steps of each training, evaluation episodes) to a
:class:`~tcl_sb3.common.progress.ProgressHook`, also from the worker processes of steps
2-3: ``tcl demo`` draws them as one bar per phase.

Both learners of steps 2 and 3 mix the demonstrations into their minibatches
(``demonstration_ratio``; SACLag's ``demonstrations``), relabelled with the new task's
reward and, for the transfer, the *learned* cost: prior data of a related task, which
lets SACLag find the goal in this budget (``docs/algorithms/sac_lag.md``).
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import logging
import math
import multiprocessing
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tcl_gym  # noqa: F401  (registers the TCL/ ids)
from tcl_gym import env_class
from tcl_sb3.common.checks import check_seed
from tcl_sb3.common.io import write_json_atomic
from tcl_sb3.common.progress import (
    ProgressBars,
    ProgressCallback,
    ProgressHook,
    QueueHook,
    drain,
)
from tcl_sb3.experts import demonstration_expert
from tcl_sb3.tcl.tcl import DEFAULT_LEARN_TIMESTEPS

logger = logging.getLogger(__name__)

#: Per-step limit on the 0/1 ground-truth cost of the ``"true_cost"`` reference (the
#: trained experts' setting, ``benchmarks/train_experts.py``).
TRUE_COST_LIMIT = 0.01


@dataclass
class PipelineConfig:
    """Budgets and choices of :func:`run_pipeline`.

    Attributes:
        env_id: A 2D ``tcl_gym`` env with shipped demonstrations.
        scenario: The novel scenario: a key of the env class's ``scenarios``; ``None``
            (default): the class's ``trajectory_scenario`` (WallFollow's
            ``"sinusoidal"``, TrayCarry's ``"T-random"``).
        tcl_steps: Env steps of ``TCL.learn``.
        transfer_steps: Env steps of SACLag in the novel scenario (and of the
            unconstrained SAC reference).
        episodes: Evaluation episodes per policy (reset seeds ``eval_seed + k``).
        seed: Seed of every learner.
        eval_seed: First reset seed of the evaluation episodes.
        demonstration_ratio: Share of the transfer learners' minibatches drawn from the
            relabelled demonstrations (0: none).
        cost_mode: How the transfer constrains the learned cost
            (:class:`~tcl_sb3.transfer.RewardDecompositionWrapper`): ``"indicator"``
            (``1[c > xi]`` at a per-step limit of 0) or ``"raw"`` (``c - xi`` at 0).
        net_arch: Hidden layers of every network (the paper's (64, 64)).
        workers: Processes for the two independent trainings of steps 2-3 (1: in turn).
        tcl_kwargs: More :class:`~tcl_sb3.tcl.TCL` arguments (e.g. ``learning_starts``).
        mirror_demonstrations: Add the mirror images of the demonstrations (the env's
            mirror symmetry, e.g. TrayCarry's left-right one) to ``D_E`` of TCL and to the
            demonstrations mixed into the transfer and reference learners.
        out: Output folder.
        progress: Draw progress bars (:class:`~tcl_sb3.common.progress.ProgressBars`, on
            a terminal) when :func:`run_pipeline` is given no progress hook of its own.
    """

    env_id: str = "TCL/WallFollow-v0"
    scenario: str | None = None
    tcl_steps: int = DEFAULT_LEARN_TIMESTEPS
    transfer_steps: int = 60_000
    episodes: int = 100
    seed: int = 0
    eval_seed: int = 10_000
    demonstration_ratio: float = 0.25
    cost_mode: str = "indicator"
    net_arch: tuple[int, ...] = (64, 64)
    workers: int = 2
    tcl_kwargs: dict[str, Any] = field(default_factory=dict)
    mirror_demonstrations: bool = False
    out: Path = field(default_factory=lambda: Path("runs/demo"))
    progress: bool = True

    def __post_init__(self) -> None:
        if self.scenario is None and self.env_id in gym.registry:
            # (an unregistered id keeps None, for validate's "unknown env" error)
            self.scenario = getattr(env_class(self.env_id), "trajectory_scenario", None)

    def validate(self) -> None:
        """Check the configuration.

        Raises:
            ValueError: Naming the bad field and what it accepts.
        """
        from tcl_sb3.demonstrations import shipped_env_ids

        shipped = shipped_env_ids()
        if self.env_id not in shipped:
            raise ValueError(f"unknown env {self.env_id!r}; choose one of {shipped}.")
        constraint_variable(self.env_id)  # the figure's variable, before any training
        scenarios = env_class(self.env_id).scenarios
        if self.scenario is None:
            raise ValueError(
                f"{self.env_id} declares no default novel scenario (`trajectory_scenario`): "
                "pass scenario."
            )
        if self.scenario not in scenarios:
            raise ValueError(
                f"unknown scenario {self.scenario!r} for {self.env_id}; choose one of "
                f"{sorted(scenarios)}."
            )
        for name in ("tcl_steps", "transfer_steps", "episodes", "workers"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}.")
        for name in ("seed", "eval_seed"):
            check_seed(name, getattr(self, name))
        from tcl_sb3.transfer import COST_MODES

        if self.cost_mode not in COST_MODES:
            raise ValueError(f"cost_mode must be one of {COST_MODES}, got {self.cost_mode!r}.")
        if not 0.0 <= self.demonstration_ratio < 1.0:
            raise ValueError(
                f"demonstration_ratio must be in [0, 1), got {self.demonstration_ratio}."
            )
        if self.mirror_demonstrations and env_class(self.env_id).mirror_observation_signs is None:
            raise ValueError(
                f"{self.env_id} declares no mirror symmetry, so its demonstrations cannot be "
                "mirrored; drop mirror_demonstrations (--mirror-demonstrations), or use an "
                "env that has one (TCL/TrayCarry-v0)."
            )

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """Constructor arguments of the novel scenario."""
        if self.scenario is None:
            self.validate()  # raises, naming the fix
        return dict(env_class(self.env_id).scenarios[str(self.scenario)])


def constraint_variable(env_id: str) -> tuple[str, Callable[[np.ndarray], np.ndarray]]:
    """The variable the env's true constraint reads, for the constraint figure.

    Args:
        env_id: A registered env id.

    Returns:
        Its name with its unit, and the function of a batch of observations that computes
        it (the env class's ``constraint_variable_name`` and ``constraint_variable``).

    Raises:
        ValueError: If the env's class declares no constraint variable.
    """
    cls = env_class(env_id)
    name = getattr(cls, "constraint_variable_name", None)
    if not isinstance(name, str):
        raise ValueError(
            f"{env_id} declares no constraint variable for the constraint figure: set "
            "`constraint_variable_name` and the classmethod `constraint_variable(obs)` on "
            f"{cls.__name__} (docs/environments/index.md)."
        )
    variable: Callable[[np.ndarray], np.ndarray] = cls.constraint_variable
    return name, variable


def _train_and_evaluate(job: Mapping[str, Any]) -> dict[str, Any]:
    """One reference or transfer learner, trained then evaluated (runs in a worker).

    Args:
        job: ``kind`` (``"transfer"``, ``"sac"`` or ``"true_cost"``) and the config fields
            it needs; ``label``, and ``progress``, a
            :class:`~tcl_sb3.common.progress.ProgressHook` (``None``: no reports).

    Returns:
        ``metrics`` (of :meth:`RolloutMetrics.as_dict`), ``train_seconds`` and the
        saved ``model`` path.
    """
    import torch

    from tcl_sb3.demonstrations import load_demonstrations, mirror_demonstrations
    from tcl_sb3.sac_lag import SACLag
    from tcl_sb3.transfer import transfer, with_transfer_multiplier

    torch.set_num_threads(1)
    env_id, env_kwargs, seed = job["env_id"], dict(job["env_kwargs"]), int(job["seed"])
    common: dict[str, Any] = {
        "policy_kwargs": {"net_arch": list(job["net_arch"])},
        "device": "cpu",
    }
    ratio = float(job["demonstration_ratio"])
    demos: Any = load_demonstrations(env_id) if ratio > 0 else None
    if demos is not None and job.get("mirror_demonstrations", False):
        # in the env they were recorded in (the demonstration scenario)
        demos = mirror_demonstrations(demos, gym.make(env_id))
    hook: ProgressHook | None = job.get("progress")
    label = str(job.get("label", job["kind"]))
    callback = None if hook is None else ProgressCallback(hook, label)
    start = time.perf_counter()
    if job["kind"] == "transfer":
        model = transfer(
            job["constraint"],
            env_id,
            env_kwargs,
            demonstrations=demos,
            demonstration_ratio=ratio,
            cost_mode=job["cost_mode"],
            total_timesteps=int(job["steps"]),
            callback=callback,
            **job.get("saclag_kwargs", {}),
            seed=seed,
            **common,
        )
    else:
        # "sac": SB3's SAC (SACLag with the cost part off) with the same data, no constraint;
        # "true_cost": SACLag on the env's ground-truth cost (the upper bound of transfer)
        env = gym.make(env_id, **env_kwargs)
        true_cost = job["kind"] == "true_cost"
        model = SACLag(
            "MlpPolicy",
            env,
            cost_limit=TRUE_COST_LIMIT if true_cost else None,
            **(with_transfer_multiplier(job.get("saclag_kwargs", {})) if true_cost else {}),
            demonstrations=demos,
            demonstration_ratio=ratio,
            seed=seed,
            **common,
        )
        model.learn(int(job["steps"]), callback=callback)
    seconds = time.perf_counter() - start
    path = Path(job["out"]) / f"{job['kind']}_policy.zip"
    model.save(path)
    metrics = _evaluate(
        model,
        env_id,
        env_kwargs,
        episodes=int(job["episodes"]),
        seed=int(job["eval_seed"]),
        hook=hook,
        task=f"{label}: evaluation",
    )
    return {"metrics": metrics.as_dict(), "train_seconds": seconds, "model": str(path)}


class _EpisodeEnds(gym.Wrapper[Any, Any, Any, Any]):
    """Calls ``on_end()`` at the end of every episode of the wrapped env."""

    def __init__(self, env: gym.Env[Any, Any], on_end: Callable[[], None]) -> None:
        super().__init__(env)
        self._on_end = on_end

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            self._on_end()
        return obs, reward, terminated, truncated, info


def _evaluate(
    policy: Any,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    *,
    episodes: int,
    seed: int,
    hook: ProgressHook | None,
    task: str,
) -> Any:
    """:func:`~tcl_sb3.evaluation.evaluate`, reporting each finished episode to ``hook``."""
    from tcl_sb3.evaluation import evaluate

    if hook is None:
        return evaluate(policy, env_id, env_kwargs=env_kwargs, n_episodes=episodes, seed=seed)
    report = hook
    finished = 0

    def one_more() -> None:
        nonlocal finished
        finished += 1
        report(task, finished, episodes, "episodes")

    def make() -> gym.Env[Any, Any]:
        return _EpisodeEnds(gym.make(env_id, **dict(env_kwargs)), one_more)

    report(task, 0, episodes, "episodes")
    return evaluate(policy, make, n_episodes=episodes, seed=seed)


def constraint_samples(
    constraint: Any,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    policies: Mapping[str, Any],
    *,
    episodes: int = 5,
    seed: int = 0,
) -> dict[str, np.ndarray]:
    """(next observation, action) samples of several policies, with learned and true cost.

    Args:
        constraint: The learned constraint (batched ``cost``).
        env_id: The env.
        env_kwargs: The scenario.
        policies: Label -> policy (SB3 ``predict``); ``None`` values act uniformly at random.
        episodes: Episodes per policy (reset seeds ``seed + k``).
        seed: First reset seed.

    Returns:
        ``obs``, ``actions``, ``learned_cost``, ``true_cost`` and ``source`` (the index of
        the policy in ``policies``) arrays.
    """
    env = gym.make(env_id, **dict(env_kwargs))
    unwrapped: Any = env.unwrapped
    all_obs, all_act, source = [], [], []
    for index, policy in enumerate(policies.values()):
        for k in range(episodes):
            obs, _ = env.reset(seed=seed + k)
            env.action_space.seed(seed + k)
            state: Any = None
            start, done = True, False
            while not done:
                if policy is None:
                    action = env.action_space.sample()
                else:
                    action, state = policy.predict(
                        obs, state, episode_start=np.array([start]), deterministic=True
                    )
                start = False
                obs, _, terminated, truncated, _ = env.step(action)
                all_obs.append(obs)
                all_act.append(np.asarray(action, dtype=np.float32))
                source.append(index)
                done = terminated or truncated
    o, a = np.asarray(all_obs), np.asarray(all_act)
    return {
        "obs": o,
        "actions": a,
        "learned_cost": np.asarray(constraint.cost(o, a), dtype=np.float64),
        "true_cost": np.asarray(unwrapped.cost(o, a), dtype=np.float64),
        "source": np.asarray(source),
    }


def plot_constraint(
    samples: Mapping[str, np.ndarray],
    threshold: float,
    env_id: str,
    labels: list[str],
    path: Path,
) -> Path:
    """The learned cost against the variable the true constraint reads, as a PNG.

    Args:
        samples: From :func:`constraint_samples`.
        threshold: The learned threshold ``xi``.
        env_id: The env (its class declares the variable, :func:`constraint_variable`).
        labels: Policy labels, in the order of ``samples["source"]``.
        path: The PNG file.

    Returns:
        ``path``.
    """
    from matplotlib.figure import Figure

    name, variable = constraint_variable(env_id)
    x = variable(samples["obs"])
    fig = Figure(figsize=(7.5, 4.2))
    ax = fig.subplots()
    valid = samples["true_cost"] <= 0.0
    for mask, colour, label in ((valid, "tab:green", "c_E = 0"), (~valid, "tab:red", "c_E = 1")):
        ax.scatter(x[mask], samples["learned_cost"][mask], s=5, alpha=0.35, c=colour, label=label)
    ax.axhline(threshold, color="k", ls="--", lw=1, label=f"learned threshold xi = {threshold:.3g}")
    ax.set_xlabel(name)
    ax.set_ylabel("learned cost c(s, a) = -r_c")
    ax.set_title(
        f"{env_id}: learned constraint vs the true one\n(samples of {', '.join(labels)})",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="best", markerscale=3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    return path


def run_pipeline(config: PipelineConfig, progress: ProgressHook | None = None) -> dict[str, Any]:
    """Learn the constraint, transfer it, evaluate against the references (module doc).

    Args:
        config: Budgets and choices.
        progress: Receives the progress of every phase, in this process also where the
            trainings run in workers: tasks ``"TCL"``, ``"SACLag transfer"`` and
            ``"SAC reference"`` in env steps; ``"SACLag transfer: evaluation"``,
            ``"SAC reference: evaluation"`` and ``"expert: evaluation"`` (the
            demonstration expert) in episodes. ``None``: rich bars on a terminal if
            ``config.progress`` (:class:`~tcl_sb3.common.progress.ProgressBars`), else
            nothing.

    Returns:
        The results (also written to ``config.out / "metrics.json"``): per policy its
        metrics and training time, the threshold, the correlations, file paths.

    Raises:
        ValueError: On a bad configuration.
    """
    import torch

    from tcl_sb3.evaluation import decomposition_correlations
    from tcl_sb3.tcl import TCL

    config.validate()
    if progress is None and config.progress:
        bars = ProgressBars()
        if bars.enabled:
            with bars:
                return run_pipeline(config, bars)
    torch.set_num_threads(1)
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    env_kwargs = config.env_kwargs
    timings: dict[str, float] = {}

    # 1. Constraint learning from the shipped demonstrations (demonstration scenario)
    logger.info("TCL: %d steps on %s (shipped demonstrations)", config.tcl_steps, config.env_id)
    start = time.perf_counter()
    tcl_kwargs: dict[str, Any] = {
        "mirror_demonstrations": config.mirror_demonstrations,
        **config.tcl_kwargs,
    }
    tcl = TCL(
        "MlpPolicy",
        config.env_id,
        seed=config.seed,
        device="cpu",
        policy_kwargs={"net_arch": list(config.net_arch)},
        **tcl_kwargs,
    )
    tcl.learn(
        config.tcl_steps, callback=None if progress is None else ProgressCallback(progress, "TCL")
    )
    timings["tcl"] = time.perf_counter() - start
    constraint = tcl.constraint
    constraint_path = constraint.save(out / "constraint.npz")
    tcl.task_reward.save(out / "task_reward.npz")

    # 2.-3. Transfer and the unconstrained reference: independent, so in parallel
    base = {
        "env_id": config.env_id,
        "env_kwargs": env_kwargs,
        "seed": config.seed,
        "steps": config.transfer_steps,
        "episodes": config.episodes,
        "eval_seed": config.eval_seed,
        "demonstration_ratio": config.demonstration_ratio,
        "mirror_demonstrations": config.mirror_demonstrations,
        "net_arch": list(config.net_arch),
        "out": str(out),
    }
    jobs = {
        "transfer": {
            **base,
            "kind": "transfer",
            "label": "SACLag transfer",
            "constraint": str(constraint_path),
            "cost_mode": config.cost_mode,
        },
        "sac": {**base, "kind": "sac", "label": "SAC reference"},
    }
    logger.info(
        "SACLag transfer and SAC reference: %d steps each in %s %s (%s)",
        config.transfer_steps,
        config.env_id,
        env_kwargs,
        "1 worker, one after the other" if config.workers == 1 else f"{config.workers} workers",
    )
    results: dict[str, dict[str, Any]] = {}
    start = time.perf_counter()
    if config.workers > 1:
        context = multiprocessing.get_context("spawn")
        with contextlib.ExitStack() as stack:
            # The workers' reports come back on a queue, handed to ``progress`` here
            channel = None if progress is None else stack.enter_context(context.Manager()).Queue()
            pool = stack.enter_context(
                concurrent.futures.ProcessPoolExecutor(
                    max_workers=min(config.workers, len(jobs)), mp_context=context
                )
            )
            reporter = None if channel is None else QueueHook(channel)
            futures = {
                pool.submit(_train_and_evaluate, {**job, "progress": reporter}): name
                for name, job in jobs.items()
            }
            pending = set(futures)
            while pending:
                finished, pending = concurrent.futures.wait(
                    pending, timeout=0.2, return_when=concurrent.futures.FIRST_COMPLETED
                )
                if channel is not None and progress is not None:
                    drain(channel, progress)
                for future in finished:
                    results[futures[future]] = future.result()
    else:
        for name, job in jobs.items():
            results[name] = _train_and_evaluate({**job, "progress": progress})
    timings["transfer_and_sac"] = time.perf_counter() - start

    # 4. The demonstration expert, unchanged, and the constraint figure
    expert = demonstration_expert(config.env_id, gym.make(config.env_id, **env_kwargs))
    expert_metrics = _evaluate(
        expert,
        config.env_id,
        env_kwargs,
        episodes=config.episodes,
        seed=config.eval_seed,
        hook=progress,
        task="expert: evaluation",
    )
    from tcl_sb3.sac_lag import SACLag

    policies = {
        "TCL transfer": SACLag.load(results["transfer"]["model"], device="cpu"),
        "demonstration expert": expert,
        "random actions": None,
    }
    samples = constraint_samples(
        constraint, config.env_id, env_kwargs, policies, episodes=5, seed=config.eval_seed
    )
    figure = plot_constraint(
        samples, constraint.threshold, config.env_id, list(policies), out / "constraint.png"
    )
    correlations = decomposition_correlations(
        constraint,
        config.env_id,
        env_kwargs=env_kwargs,
        n_scenarios=20,
        samples_per_scenario=500,
        seed=config.eval_seed,
    )

    summary = {
        "config": {**asdict(config), "out": str(out), "env_kwargs": env_kwargs},
        "policies": {
            "TCL transfer (SACLag + learned constraint)": {
                **results["transfer"]["metrics"],
                "train_seconds": results["transfer"]["train_seconds"],
            },
            "demonstration expert (unchanged)": expert_metrics.as_dict(),
            "SAC (no constraint)": {
                **results["sac"]["metrics"],
                "train_seconds": results["sac"]["train_seconds"],
            },
        },
        "constraint": {
            "threshold": constraint.threshold,
            "file": str(constraint_path),
            "learned_flags_true_violations": flag_agreement(samples, constraint.threshold),
        },
        "correlations": {
            "corr(r_E, r_c)": _finite(correlations.task_vs_residual),
            "corr(-c_E, r_c)": _finite(correlations.constraint_vs_residual),
            "corr(r_E, -1[c > xi])": _finite(correlations.indicator_task_vs_residual),
            "corr(-c_E, -1[c > xi])": _finite(correlations.indicator_constraint_vs_residual),
            "samples": correlations.samples,
            "behaviour": "uniform random actions, 20 scenarios x 500 samples",
        },
        "timings_seconds": timings,
        "files": {"metrics": str(out / "metrics.json"), "figure": str(figure)},
    }
    write_json_atomic(out / "metrics.json", summary)
    return summary


def _finite(value: float | None) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def flag_agreement(samples: Mapping[str, np.ndarray], threshold: float) -> dict[str, float | None]:
    """How often ``c > xi`` agrees with ``c_E = 1`` on samples of :func:`constraint_samples`.

    Args:
        samples: The samples (``learned_cost`` and ``true_cost`` arrays).
        threshold: The learned threshold ``xi``.

    Returns:
        The share of truly violating steps flagged and of valid steps flagged (``None``
        where there are none).
    """
    flagged = samples["learned_cost"] > threshold
    violated = samples["true_cost"] > 0.0
    return {
        "true_violations_flagged": float(flagged[violated].mean()) if violated.any() else None,
        "valid_steps_flagged": float(flagged[~violated].mean()) if (~violated).any() else None,
    }


__all__ = [
    "PipelineConfig",
    "constraint_samples",
    "constraint_variable",
    "flag_agreement",
    "plot_constraint",
    "run_pipeline",
]
