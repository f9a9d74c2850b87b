"""Benchmark jobs: one (method, env, seed) run, its stable key, and how it runs.

A :class:`Job` is plain data: everything its result depends on. :func:`run_job` runs it
in any process (seeded from the job alone, one torch thread) and returns a JSON-ready
result dict; it never raises for a failing method: the traceback is recorded instead.

One job of a constraint-learning method:

1. learns the constraint from the env's demonstrations (the method's entry point);
2. computes the decomposition correlations (paper Fig. corr,
   :func:`tcl_sb3.evaluation.decomposition_correlations`) in the env's correlation
   scenario;
3. for each test scenario, transfers the constraint with SACLag (the same settings for
   every method) and evaluates the policy with the env's ground-truth cost
   (:func:`tcl_sb3.evaluation.evaluate`), saving the paths of the first episodes
   (:func:`~tcl_sb3.benchmark.rollouts.record_trajectories`) and the trace of SACLag's
   Lagrange multiplier (:class:`MultiplierTrace`).

The reference methods skip step 1 and 2: ``"expert"`` evaluates the scripted demonstration
expert unchanged (once: it has no seed), ``"saclag_true_cost"`` trains SACLag on the env's
true cost, the upper bound of transfer.
"""

from __future__ import annotations

import copy
import hashlib
import json
import logging
import math
import platform
import random
import time
import traceback
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from tcl_gym import env_class
from tcl_sb3.benchmark.methods import (
    Registry,
    check_method_name,
    entry_point_path,
    resolve_entry_point,
)
from tcl_sb3.benchmark.protocol import EXPERT, REFERENCE_METHODS, TRUE_COST, Protocol
from tcl_sb3.benchmark.rollouts import record_trajectories
from tcl_sb3.common.checks import check_seed

logger = logging.getLogger(__name__)

#: The ``format`` field of result files, and its version.
RESULT_FORMAT = "tcl_sb3.benchmark.result"
RESULT_VERSION = 1
#: What transfer reads of a learned constraint (:class:`tcl_sb3.transfer.Constraint`).
CONSTRAINT_ATTRIBUTES = ("cost", "threshold", "observation_dim", "action_dim")


@dataclass(frozen=True)
class Job:
    """One benchmark run: a method in an env under one seed, over the env's test scenarios.

    Attributes:
        method: The method's name (a registry key or a reference method).
        env_id: The env id.
        seed: Seed of learning and transfer.
        scenarios: Test scenario names (keys of the env class's ``scenarios``).
        episodes: Evaluation episodes per scenario.
        learn_timesteps: ``total_timesteps`` of the method (0 for reference methods).
        transfer_timesteps: SACLag env steps per scenario (0 for the expert).
        entry_point: ``"module:function"`` of a learning method (``None`` for references).
        demonstrations: Use the first this many shipped demonstrations (``None``: the
            method's default).
        method_kwargs: Extra arguments of the method.
        saclag_kwargs: SACLag arguments of transfer and of the true-cost reference.
        demonstration_ratio: Share of SACLag's minibatches from the (relabelled)
            demonstrations in transfer and in the true-cost reference (0: none).
        cost_mode: Transfer's cost mode (``"raw"`` or ``"indicator"``).
        indicator_limit: Per-step limit of the ``"indicator"`` mode (the learned methods'
            is the protocol's; the references transfer nothing and keep the default).
        true_cost_limit: Per-step limit of the true-cost reference.
        correlation_scenario: Scenario of the decomposition correlations (``None``: off).
        correlation_scenarios: Number of correlation scenarios.
        correlation_samples: Samples per correlation scenario.
        trajectories: Episodes per scenario whose paths are saved.
        eval_seed: Seed of the first evaluation episode.
        mirror_demonstrations: Add the demonstrations' mirror images to the method's and
            to the transfer's data.
    """

    method: str
    env_id: str
    seed: int
    scenarios: tuple[str, ...]
    episodes: int
    learn_timesteps: int = 0
    transfer_timesteps: int = 0
    entry_point: str | None = None
    demonstrations: int | None = None
    method_kwargs: Mapping[str, Any] = field(default_factory=dict, hash=False)
    saclag_kwargs: Mapping[str, Any] = field(default_factory=dict, hash=False)
    demonstration_ratio: float = 0.0
    cost_mode: str = "indicator"
    indicator_limit: float = 0.01
    true_cost_limit: float = 0.0
    correlation_scenario: str | None = None
    correlation_scenarios: int = 0
    correlation_samples: int = 0
    trajectories: int = 0
    eval_seed: int = 0
    mirror_demonstrations: bool = False

    def __post_init__(self) -> None:
        # Own copies: callers' dicts (and what SB3 adds to policy_kwargs) never change the key
        for name in ("method_kwargs", "saclag_kwargs"):
            object.__setattr__(self, name, copy.deepcopy(dict(getattr(self, name))))
        object.__setattr__(self, "scenarios", tuple(self.scenarios))

    @property
    def kind(self) -> str:
        """``"reference"`` for the expert and the true-cost SACLag, else ``"learned"``."""
        return "reference" if self.method in REFERENCE_METHODS else "learned"

    def as_dict(self) -> dict[str, Any]:
        """The job as JSON-ready data (tuples as lists)."""
        return jsonable(asdict(self))

    @property
    def key(self) -> str:
        """A stable hash of what the result depends on (the entry point's path excluded).

        Returns:
            16 hex digits of the SHA-256 of the job's canonical JSON.
        """
        data = self.as_dict()
        del data["entry_point"]  # where the code lives, not what is computed
        if not data["mirror_demonstrations"]:
            # a field added later: off, it leaves the keys of earlier results unchanged
            del data["mirror_demonstrations"]
        text = json.dumps(data, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def name(self) -> str:
        """A readable name, e.g. ``"tcl-WallFollow-v0-seed0"``."""
        return f"{self.method}-{self.env_id.split('/')[-1]}-seed{self.seed}"

    @property
    def filename(self) -> str:
        """The result file's name: readable, and unique by :attr:`key`."""
        return f"{self.method}__{self.env_id.split('/')[-1]}__seed{self.seed}__{self.key}.json"

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Job:
        """A job read back from :meth:`as_dict` (as stored in result files).

        Args:
            data: The dict.

        Returns:
            The job.
        """
        values = dict(data)
        values["scenarios"] = tuple(values["scenarios"])
        return cls(**values)


def plan_jobs(
    protocol: Protocol,
    methods: Sequence[str],
    registry: Registry,
    *,
    env_ids: Sequence[str] | None = None,
    seeds: Sequence[int] | None = None,
) -> list[Job]:
    """The jobs of a benchmark: every method x env x seed (the expert once per env).

    Args:
        protocol: The protocol.
        methods: Method names: registry keys or reference methods
            (:data:`~tcl_sb3.benchmark.protocol.REFERENCE_METHODS`).
        registry: Method name -> entry point.
        env_ids: A subset of the protocol's envs (``None``: all).
        seeds: Seeds replacing the protocol's (``None``: the protocol's).

    Returns:
        The jobs, env by env, method by method, seed by seed.

    Raises:
        ValueError: On an unknown method, env or scenario, or an entry point that does not
            import.
    """
    if not methods:
        raise ValueError("No methods to run.")
    if len(set(methods)) != len(methods):
        raise ValueError(f"Methods are listed twice: {list(methods)}.")
    seeds = tuple(protocol.seeds if seeds is None else seeds)
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"Seeds must be a non-empty list of distinct integers, got {seeds}.")
    for seed in seeds:
        check_seed("seed", seed)
    envs = protocol.envs if env_ids is None else tuple(protocol.env(e) for e in env_ids)
    if protocol.mirror_demonstrations:
        for env in envs:
            _check_mirror_symmetry(env.env_id)
    entry_points: dict[str, str | None] = {}
    for method in methods:
        check_method_name(method)
        if method in REFERENCE_METHODS:
            entry_points[method] = None
        elif method in registry:
            entry_points[method] = entry_point_path(method, registry[method])
        else:
            raise ValueError(
                f"Unknown method {method!r}; choose from {sorted(registry)} or the references "
                f"{list(REFERENCE_METHODS)}."
            )
    jobs = []
    for env in envs:
        scenario_kwargs(env.env_id, env.scenarios)  # unknown names fail here, not in a worker
        if env.correlation_scenario is not None:
            scenario_kwargs(env.env_id, [env.correlation_scenario])
        for method in methods:
            common: dict[str, Any] = dict(
                method=method,
                env_id=env.env_id,
                scenarios=tuple(env.scenarios),
                episodes=env.episodes,
                trajectories=protocol.trajectories,
                eval_seed=protocol.eval_seed,
            )
            for seed in seeds[:1] if method == EXPERT else seeds:
                if method == EXPERT:  # no learning, no seed: one job
                    jobs.append(Job(seed=seed, **common))
                elif method == TRUE_COST:
                    jobs.append(
                        Job(
                            seed=seed,
                            transfer_timesteps=protocol.transfer_timesteps,
                            demonstrations=protocol.demonstrations,
                            saclag_kwargs=dict(protocol.saclag_kwargs),
                            demonstration_ratio=protocol.transfer_demonstration_ratio,
                            true_cost_limit=protocol.true_cost_limit,
                            mirror_demonstrations=protocol.mirror_demonstrations,
                            **common,
                        )
                    )
                else:
                    corr = protocol.correlation_scenarios > 0 and env.correlation_scenario
                    jobs.append(
                        Job(
                            seed=seed,
                            learn_timesteps=protocol.learn_timesteps,
                            transfer_timesteps=protocol.transfer_timesteps,
                            entry_point=entry_points[method],
                            demonstrations=protocol.demonstrations,
                            method_kwargs=dict(protocol.method_kwargs.get(method, {})),
                            saclag_kwargs=dict(protocol.saclag_kwargs),
                            demonstration_ratio=protocol.transfer_demonstration_ratio,
                            cost_mode=protocol.cost_mode,
                            indicator_limit=protocol.indicator_limit,
                            correlation_scenario=env.correlation_scenario if corr else None,
                            correlation_scenarios=protocol.correlation_scenarios if corr else 0,
                            correlation_samples=protocol.correlation_samples if corr else 0,
                            mirror_demonstrations=protocol.mirror_demonstrations,
                            **common,
                        )
                    )
    return jobs


def _check_mirror_symmetry(env_id: str) -> None:
    if getattr(env_class(env_id), "mirror_observation_signs", None) is None:
        raise ValueError(
            f"{env_id} declares no mirror symmetry, so its demonstrations cannot be mirrored; "
            "drop --mirror-demonstrations or narrow --envs to envs that have one (TrayCarry)."
        )


def env_scenarios(env_id: str) -> dict[str, dict[str, Any]]:
    """The named scenarios of a registered env (its class's ``scenarios`` dict).

    Args:
        env_id: The env id.

    Returns:
        Scenario name -> constructor kwargs.

    Raises:
        ValueError: If the id is not registered or its class has no scenarios.
    """
    scenarios = getattr(env_class(env_id), "scenarios", None)
    if not isinstance(scenarios, Mapping):
        raise ValueError(f"{env_id} declares no named scenarios.")
    return {k: dict(v) for k, v in scenarios.items()}


def scenario_kwargs(env_id: str, names: Iterable[str]) -> dict[str, dict[str, Any]]:
    """Constructor kwargs of named scenarios of an env.

    Args:
        env_id: The env id.
        names: Scenario names.

    Returns:
        Name -> kwargs, in the given order.

    Raises:
        ValueError: On an unknown name (the message lists the valid ones).
    """
    known = env_scenarios(env_id)
    out = {}
    for name in names:
        if name not in known:
            raise ValueError(f"Unknown scenario {name!r} of {env_id}; valid ones: {sorted(known)}.")
        out[name] = known[name]
    return out


# ---------------------------------------------------------------------- running a job
def run_job(job: Job) -> dict[str, Any]:
    """Run one job; failures are recorded in the result, not raised.

    The result depends only on the job: every generator is seeded from ``job.seed`` and
    torch uses one thread. ``KeyboardInterrupt`` is not caught.

    Args:
        job: The job.

    Returns:
        The JSON-ready result: ``status`` (``"ok"`` or ``"failed"``), ``error`` (the
        traceback) on failure, ``scenarios`` (metrics and saved paths per scenario; partial
        on failure), ``correlations``, ``threshold``, ``timings`` and ``wall_clock_s``.
    """
    start = time.perf_counter()
    result = new_result(job)
    try:
        _seed_everything(job.seed)
        _run(job, result)
        result["status"] = "ok"
    except Exception as exc:
        result.update(
            status="failed",
            error=traceback.format_exc(),
            error_type=type(exc).__name__,
            error_message=str(exc),
        )
        logger.warning("job %s failed: %s: %s", job.name, type(exc).__name__, exc)
    result["wall_clock_s"] = time.perf_counter() - start
    result["finished_at"] = datetime.now(timezone.utc).isoformat(timespec="seconds")
    return jsonable(result)


def new_result(job: Job) -> dict[str, Any]:
    """An empty result of ``job`` (status ``"running"``)."""
    return {
        "format": RESULT_FORMAT,
        "version": RESULT_VERSION,
        "key": job.key,
        "name": job.name,
        "method": job.method,
        "kind": job.kind,
        "env_id": job.env_id,
        "seed": job.seed,
        "job": job.as_dict(),
        "status": "running",
        "error": None,
        "error_type": None,
        "error_message": None,
        "threshold": None,
        "correlations": None,
        "scenarios": {},
        "timings": {},
        "wall_clock_s": None,
        "finished_at": None,
        "host": platform.node(),
        "cpu": cpu_model(),
        "cpu_signature": cpu_signature(),
        "versions": _versions(),
    }


def _cpuinfo() -> dict[str, str]:
    """The first processor's block of ``/proc/cpuinfo`` (keys lower-cased); empty if unreadable."""
    block: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if not line.strip():
                    break  # one processor's block is enough
                key, _, value = line.partition(":")
                block.setdefault(key.strip().lower(), value.strip())
    except OSError:
        pass
    return block


def cpu_model() -> str:
    """The CPU's model name, as ``/proc/cpuinfo`` gives it (else :func:`platform.processor`).

    Recorded in every result because CPU training is reproducible on one machine, not
    across CPU models: torch's float32 kernels can round differently on another model, so
    the same seed can learn a slightly different constraint on another host.
    """
    return _cpuinfo().get("model name") or platform.processor() or platform.machine() or "unknown"


def cpu_signature() -> dict[str, str]:
    """What tells two CPUs with one model name apart, for the reproducibility check.

    ``/proc/cpuinfo``'s ``model name`` can be as coarse as ``"AMD EPYC"`` for several
    generations, and they do not train alike: torch picks its CPU kernels by the
    instruction set it finds (``torch.backends.cpu.get_cpu_capability()``, e.g. ``"AVX2"``
    or ``"AVX512"``), and those round float32 sums differently. Same-seed trainings are
    expected to agree bit for bit only where the signatures are equal (necessary, not
    sufficient).

    Returns:
        ``vendor``, ``family``, ``model`` and ``stepping`` from ``/proc/cpuinfo`` (absent
        where it is not readable) and ``torch_capability``.
    """
    import torch

    block = _cpuinfo()
    keys = {"vendor": "vendor_id", "family": "cpu family", "model": "model", "stepping": "stepping"}
    signature = {name: block[key] for name, key in keys.items() if key in block}
    signature["torch_capability"] = str(torch.backends.cpu.get_cpu_capability())
    return signature


def failure_result(job: Job, error: str, error_type: str = "WorkerError") -> dict[str, Any]:
    """The result of a job whose worker died before returning one.

    Args:
        job: The job.
        error: What happened (a traceback or a message).
        error_type: A short name of the failure.

    Returns:
        A failed result.
    """
    result = new_result(job)
    result.update(
        status="failed",
        error=error,
        error_type=error_type,
        error_message=error.strip().splitlines()[-1] if error.strip() else error_type,
        finished_at=datetime.now(timezone.utc).isoformat(timespec="seconds"),
    )
    return result


def _run(job: Job, result: dict[str, Any]) -> None:
    from tcl_sb3.evaluation import decomposition_correlations, evaluate

    scenarios = scenario_kwargs(job.env_id, job.scenarios)
    timings: dict[str, Any] = result["timings"]
    constraint: Any = None
    if job.kind == "learned":
        assert job.entry_point is not None, "a learning method needs an entry point"
        learn = resolve_entry_point(job.entry_point)
        t0 = time.perf_counter()
        constraint = learn(
            job.env_id,
            _demonstrations(job),
            seed=job.seed,
            total_timesteps=job.learn_timesteps,
            **copy.deepcopy(dict(job.method_kwargs)),
        )
        timings["learn_s"] = time.perf_counter() - t0
        missing = [a for a in CONSTRAINT_ATTRIBUTES if not hasattr(constraint, a)]
        if missing or not callable(getattr(constraint, "cost", None)):
            raise TypeError(
                f"Method {job.method!r} returned a {type(constraint).__name__} without "
                f"{missing or ['a callable cost']}; a constraint (tcl_sb3.transfer.Constraint) "
                "has a batched cost(obs, actions), threshold, observation_dim and action_dim."
            )
        result["threshold"] = float(constraint.threshold)
        if job.correlation_scenario is not None and job.correlation_scenarios > 0:
            t0 = time.perf_counter()
            corr = decomposition_correlations(
                constraint,
                job.env_id,
                env_kwargs=scenario_kwargs(job.env_id, [job.correlation_scenario])[
                    job.correlation_scenario
                ],
                n_scenarios=job.correlation_scenarios,
                samples_per_scenario=job.correlation_samples,
                seed=job.eval_seed,
            )
            timings["correlations_s"] = time.perf_counter() - t0
            result["correlations"] = {
                "scenario": job.correlation_scenario,
                "task_vs_residual": corr.task_vs_residual,
                "constraint_vs_residual": corr.constraint_vs_residual,
                "indicator_task_vs_residual": corr.indicator_task_vs_residual,
                "indicator_constraint_vs_residual": corr.indicator_constraint_vs_residual,
                "samples": corr.samples,
                "per_scenario_task": corr.per_scenario_task.tolist(),
                "per_scenario_constraint": corr.per_scenario_constraint.tolist(),
            }

    for name, kwargs in scenarios.items():
        t0 = time.perf_counter()
        trace = None if job.method == EXPERT else MultiplierTrace(job.transfer_timesteps)
        policy = _policy(job, constraint, kwargs, trace)
        t1 = time.perf_counter()
        metrics = evaluate(
            policy, job.env_id, env_kwargs=kwargs, n_episodes=job.episodes, seed=job.eval_seed
        )
        entry = metrics.as_dict(per_episode=True)  # raw: success, goal, violations, length, return
        entry["kwargs"] = kwargs
        entry["trajectories"] = record_trajectories(
            policy, job.env_id, kwargs, n=min(job.trajectories, job.episodes), seed=job.eval_seed
        )
        if trace is not None:
            entry["multiplier"] = trace.as_dict()
        entry["train_s"] = t1 - t0
        entry["evaluate_s"] = time.perf_counter() - t1
        result["scenarios"][name] = entry
        logger.info(
            "%s %s: success %.3f, goal %.3f, violation %.4f",
            job.name,
            name,
            metrics.task_success_rate,
            metrics.goal_completion_rate,
            metrics.violation_rate,
        )


class MultiplierTrace(BaseCallback):
    """Records SACLag's Lagrange multiplier ``lambda`` at evenly spaced steps of training.

    Saved with each scenario's result (``"multiplier"``) so that a transfer that fails can
    be told apart after the fact: a multiplier that keeps rising (the learned cost is never
    met) from one that has fallen to zero (the constraint no longer binds) or one that is
    high while the policy stands still. It only reads the model, so training is unchanged.

    Args:
        total_timesteps: The training's env steps.
        points: How many values to record (the last one at the end of training).
    """

    def __init__(self, total_timesteps: int, points: int = 50) -> None:
        super().__init__()
        self.interval = max(1, int(total_timesteps) // max(1, points))
        self.timesteps: list[int] = []
        self.values: list[float] = []

    def _record(self) -> None:
        if not self.timesteps or self.timesteps[-1] != self.num_timesteps:
            self.timesteps.append(int(self.num_timesteps))
            self.values.append(float(self.model.lagrange_multiplier))  # type: ignore[attr-defined]

    def _on_step(self) -> bool:
        if self.num_timesteps % self.interval == 0:
            self._record()
        return True

    def _on_training_end(self) -> None:
        self._record()

    def as_dict(self) -> dict[str, Any]:
        """``final`` (the last ``lambda``, ``None`` if none), ``timesteps`` and ``values``."""
        return {
            "final": self.values[-1] if self.values else None,
            "timesteps": list(self.timesteps),
            "values": list(self.values),
        }


def _policy(
    job: Job, constraint: Any, kwargs: dict[str, Any], trace: MultiplierTrace | None = None
) -> Any:
    """The policy evaluated in one scenario (see the module docstring)."""
    from tcl_sb3.sac_lag import SACLag
    from tcl_sb3.transfer import transfer, with_transfer_multiplier

    if job.method == EXPERT:
        from tcl_sb3.experts import demonstration_expert

        # The recorder of the shipped demonstrations, in the scenario's env (as `tcl demo`)
        return demonstration_expert(job.env_id, gym.make(job.env_id, **kwargs))
    saclag_kwargs = copy.deepcopy(dict(job.saclag_kwargs))  # SB3 edits policy_kwargs
    demos = _demonstrations(job, for_transfer=True) if job.demonstration_ratio > 0 else None
    if demos is not None:
        saclag_kwargs.setdefault("demonstration_ratio", job.demonstration_ratio)
    if job.method == TRUE_COST:
        # The upper bound: the same SACLag on the env's own cost (and its own relabelling of
        # the demonstrations), with transfer's multiplier step
        saclag_kwargs.setdefault("cost_limit", job.true_cost_limit)
        saclag_kwargs.setdefault("cost_limit_type", "per_step")
        saclag_kwargs = with_transfer_multiplier(saclag_kwargs)
        model = SACLag(
            "MlpPolicy",
            gym.make(job.env_id, **kwargs),
            demonstrations=demos,
            seed=job.seed,
            **saclag_kwargs,
        )
        return model.learn(job.transfer_timesteps, callback=trace)
    return transfer(
        constraint,
        job.env_id,
        kwargs,
        cost_mode=job.cost_mode,  # type: ignore[arg-type]
        indicator_limit=job.indicator_limit,
        demonstrations=demos,
        total_timesteps=job.transfer_timesteps,
        seed=job.seed,
        callback=trace,
        **saclag_kwargs,
    )


def _demonstrations(job: Job, *, for_transfer: bool = False) -> Any:
    """The first ``job.demonstrations`` shipped demonstrations of the env.

    ``None`` when the env ships none, or when ``job.demonstrations`` is ``None`` and they
    are for the method (which then loads its default). With ``job.mirror_demonstrations``
    their mirror images are added (transitions, in the env they were recorded in).
    """
    from tcl_sb3.demonstrations import load_demonstrations, shipped_env_ids

    if job.env_id not in shipped_env_ids():
        return None
    if job.demonstrations is None and not (for_transfer or job.mirror_demonstrations):
        return None
    demos = list(load_demonstrations(job.env_id))
    if job.demonstrations is not None:
        if len(demos) < job.demonstrations:
            logger.warning(
                "%s ships %d demonstrations, fewer than the protocol's %d: using all.",
                job.env_id,
                len(demos),
                job.demonstrations,
            )
        demos = demos[: job.demonstrations]
    if job.mirror_demonstrations:
        from tcl_sb3.demonstrations import mirror_demonstrations

        return mirror_demonstrations(demos, gym.make(job.env_id))
    return demos


def _seed_everything(seed: int) -> None:
    import torch as th

    th.set_num_threads(1)
    th.manual_seed(seed)
    # The legacy global generators too: methods' own code may draw from them
    np.random.seed(seed % 2**32)  # noqa: NPY002
    random.seed(seed)


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("tcl-rl", "torch", "stable-baselines3", "gymnasium", "numpy"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def jsonable(value: Any) -> Any:
    """Plain JSON data: tuples and arrays as lists, numpy scalars as Python, NaN/inf as None."""
    if isinstance(value, Mapping):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return [jsonable(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return round(v, 6) if math.isfinite(v) else None
    return value


__all__ = [
    "RESULT_FORMAT",
    "Job",
    "env_scenarios",
    "failure_result",
    "jsonable",
    "new_result",
    "plan_jobs",
    "run_job",
    "scenario_kwargs",
]
