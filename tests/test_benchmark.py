"""tcl bench: jobs, resume, failures, report from raw JSON, local pool and Ray backends.

Methods come from a local registry (a fast fake method, a failing one, TCL on tiny
budgets), so these tests do not depend on the baselines' registry.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from tcl_sb3.baselines.registry import METHODS
from tcl_sb3.benchmark import EXPERT, FULL, SMALL, TRUE_COST, Protocol, run_benchmark
from tcl_sb3.benchmark import cli as bench_cli
from tcl_sb3.benchmark.backends import LocalBackend, RayBackend, import_ray
from tcl_sb3.benchmark.jobs import Job, cpu_model, cpu_signature, plan_jobs, run_job
from tcl_sb3.benchmark.methods import default_registry
from tcl_sb3.benchmark.runner import default_methods
from tcl_sb3.benchmark.store import ResultStore, load_results

ROOT = Path(__file__).resolve().parents[1]
WALL = "TCL/WallFollow-v0"

TINY_SACLAG: dict[str, Any] = {
    "policy_kwargs": {"net_arch": [16, 16]},
    "buffer_size": 1000,
    "learning_starts": 100,
    "batch_size": 32,
}
TINY_TCL: dict[str, Any] = {
    **TINY_SACLAG,
    "learning_starts": 50,
    # Mappings of the configurations' fields: a job's arguments are JSON
    "reward_learning": {"net_arch": [16, 16], "task_net_arch": [8], "batch_size": 32},
    "decomposition": {"batch_size": 16, "uniform_samples": 4, "policy_samples": 4},
}


# ---------------------------------------------------------------------- the local registry
class FeatureCost:
    """A stand-in learned constraint: ``c = |obs[0]|`` (not a LearnedConstraint)."""

    threshold = 0.5

    def __init__(self, env_id: str) -> None:
        import gymnasium as gym

        env = gym.make(env_id)
        self.observation_dim = int(env.observation_space.shape[0])  # type: ignore[index]
        self.action_dim = int(env.action_space.shape[0])  # type: ignore[index]
        env.close()

    def cost(self, obs: Any, actions: Any) -> np.ndarray:
        return np.abs(np.asarray(obs, dtype=np.float64)[..., 0])


CALLS: list[tuple[str, int]] = []


def fake_learn(
    env_id: str, demonstrations: Any = None, *, seed: int, total_timesteps: int, **kwargs: Any
) -> FeatureCost:
    CALLS.append((env_id, seed))
    if os.environ.get("TCL_TEST_SLOW_SEED") == str(seed):
        time.sleep(120)  # the job the interruption test kills
    return FeatureCost(env_id)


def broken_learn(
    env_id: str, demonstrations: Any = None, *, seed: int, total_timesteps: int, **kwargs: Any
) -> Any:
    raise RuntimeError("boom: this method always fails")


def crash_learn(
    env_id: str, demonstrations: Any = None, *, seed: int, total_timesteps: int, **kwargs: Any
) -> Any:
    os._exit(3)  # a worker dying (killed, out of memory, a native crash)


class NoDims:
    threshold = 0.0

    def cost(self, obs: Any, actions: Any) -> np.ndarray:
        return np.zeros(np.shape(obs)[:-1])


def no_dims_learn(
    env_id: str, demonstrations: Any = None, *, seed: int, total_timesteps: int, **kwargs: Any
) -> NoDims:
    return NoDims()


REGISTRY = {
    "fake": fake_learn,
    "broken": broken_learn,
    "tcl": METHODS["tcl"].entry_point,
    "crash": crash_learn,
    "no_dims": no_dims_learn,
}


def tiny(**changes: Any) -> Protocol:
    """The small protocol on tiny budgets (2 episodes per scenario, 150 SACLag steps)."""
    protocol = dataclasses.replace(
        SMALL,
        envs=tuple(dataclasses.replace(e, episodes=2) for e in SMALL.envs),
        seeds=(0,),
        learn_timesteps=200,
        transfer_timesteps=150,
        correlation_scenarios=2,
        correlation_samples=50,
        trajectories=1,
        saclag_kwargs=TINY_SACLAG,
        method_kwargs={"tcl": TINY_TCL},
    )
    return dataclasses.replace(protocol, **changes)


def run_wall(tmp_path: Path, methods: list[str], workers: int = 1, **kwargs: Any) -> Any:
    """``run_benchmark`` of the tiny protocol in WallFollow alone, on a local pool."""
    return run_benchmark(
        tiny(envs=(tiny().env(WALL),)),
        tmp_path,
        methods=methods,
        registry=REGISTRY,
        backend=LocalBackend(workers),
        progress=False,
        **kwargs,
    )


def metrics_of(result: dict[str, Any]) -> dict[str, Any]:
    """What must not change between runs of a job (no timings, no host)."""
    return {
        name: {k: v for k, v in s.items() if not k.endswith("_s")}
        for name, s in result["scenarios"].items()
    } | {"correlations": result["correlations"], "threshold": result["threshold"]}


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any, float]:
    out = tmp_path_factory.mktemp("bench")
    start = time.perf_counter()
    run = run_benchmark(
        tiny(),
        out,
        methods=["fake", EXPERT, TRUE_COST],
        registry=REGISTRY,
        backend=LocalBackend(1),
        progress=False,
    )
    return out, run, time.perf_counter() - start


# ---------------------------------------------------------------------- tests
def test_small_protocol_end_to_end(small_run: tuple[Path, Any, float]) -> None:
    out, run, _ = small_run
    assert run.ok and not run.failed and not run.skipped
    # 3 envs x (fake, true cost) x 1 seed + the expert once per env
    assert len(run.jobs) == len(run.succeeded) == 9
    results = load_results(out)
    assert len(results) == 9 and all(r["status"] == "ok" for r in results)
    tray = next(r for r in results if r["method"] == "fake" and "TrayCarry" in r["env_id"])
    assert list(tray["scenarios"]) == list(SMALL.env("TCL/TrayCarry-v0").scenarios)
    for scenario in tray["scenarios"].values():
        assert scenario["episodes"] == 2
        assert len(scenario["per_episode"]["violations"]) == 2  # the raw per-episode results
        assert 0.0 <= scenario["violation_rate"] <= 1.0
        (episode,) = scenario["trajectories"]
        assert len(episode["x"]) == len(episode["y"]) == len(episode["cost"]) > 1
        # lambda over training, to tell a stalled transfer's cause after the fact
        multiplier = scenario["multiplier"]
        assert multiplier["timesteps"][-1] == tray["job"]["transfer_timesteps"]
        assert len(multiplier["timesteps"]) == len(multiplier["values"]) > 10
        assert np.all(np.diff(multiplier["timesteps"]) > 0)
        assert min(multiplier["values"]) >= 0.0 and multiplier["final"] == multiplier["values"][-1]
    assert tray["correlations"]["samples"] == 100
    # the constraint has a threshold, so it is also scored as the transfer uses it
    assert isinstance(tray["correlations"]["indicator_constraint_vs_residual"], float)
    assert tray["threshold"] == FeatureCost.threshold
    assert tray["job"]["demonstration_ratio"] == 0.25  # transfer mixes in the demonstrations
    assert tray["wall_clock_s"] > 0
    # where it ran: same-seed training is reproducible per CPU model, not across them
    assert tray["cpu"] == cpu_model() and tray["cpu"]
    assert tray["cpu_signature"] == cpu_signature()
    assert tray["cpu_signature"]["torch_capability"] == torch.backends.cpu.get_cpu_capability()
    wall = next(r for r in results if r["method"] == "fake" and r["env_id"] == WALL)
    assert wall["scenarios"]["sinusoidal"]["trajectories"][0]["curve"]  # the wall, for figures
    expert = next(r for r in results if r["method"] == EXPERT and r["env_id"] == WALL)
    assert expert["correlations"] is None and expert["scenarios"]["sinusoidal"]["episodes"] == 2
    assert "multiplier" not in expert["scenarios"]["sinusoidal"]  # no Lagrangian to trace
    true_cost = next(r for r in results if r["method"] == TRUE_COST and r["env_id"] == WALL)
    assert true_cost["scenarios"]["sinusoidal"]["multiplier"]["final"] is not None
    # The shipped demonstrator (SACLag) reaches the goal on the test walls (measured: 100%
    # of 100 walls, with 21% violating steps: it follows the demonstration wall's shape)
    assert expert["scenarios"]["sinusoidal"]["goal_completion_rate"] == 1.0

    report = (out / "report.md").read_text()
    for heading in ("Fig. eval", "Fig. comparison-violation", "Fig. corr", "Fig. comparison"):
        assert heading in report
    assert "Demonstration expert (reference)" in report and "SACLag on true cost" in report
    assert "corr(-c_E, -1[c > xi])" in report
    # the goal/violation table says how many seeds each env's cell averages (one here)
    table = report.split("## Goal completion and violation")[1].split("##")[0]
    rows = [line.split(" | ") for line in table.splitlines() if line.startswith("| ")]
    header, cells = rows[0], {row[0].lstrip("| "): row for row in rows[1:]}
    assert header.count("seeds") == 3 and len(cells) == 3
    for row in cells.values():
        assert len(row) == len(header)
        assert [row[i] for i, name in enumerate(header) if name == "seeds"] == ["1"] * 3
    # and each env's task success, the mean over its scenarios (one here for WallFollow)
    success = cells["Demonstration expert (reference)"][header.index("WallFollow success")]
    assert success == f"{100 * expert['scenarios']['sinusoidal']['task_success_rate']:.1f}"
    for name in ("task_success", "goal_violation", "correlations", "trajectories"):
        png = out / "figures" / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    csv_lines = (out / "results.csv").read_text().strip().splitlines()
    assert len(csv_lines) == 1 + 3 * (6 + 1 + 1)  # header + 3 methods x 8 scenarios
    assert len((out / "correlations.csv").read_text().strip().splitlines()) == 1 + 3


def test_report_is_regenerated_from_the_raw_json_alone(
    small_run: tuple[Path, Any, float], tmp_path: Path
) -> None:
    out, _, _ = small_run
    shutil.copytree(out / "results", tmp_path / "results")  # nothing else: no plan, no report
    assert bench_cli.main(["--report-only", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "report.md").read_text() == (out / "report.md").read_text()
    assert (tmp_path / "results.csv").read_text() == (out / "results.csv").read_text()
    assert (tmp_path / "figures" / "trajectories.png").stat().st_size > 0


def test_resume_skips_finished_jobs(tmp_path: Path) -> None:
    protocol = tiny(envs=(tiny().env(WALL),), seeds=(0, 1, 2))
    kwargs: dict[str, Any] = dict(
        methods=["fake"], registry=REGISTRY, backend=LocalBackend(1), progress=False, report=False
    )
    first = run_benchmark(protocol, tmp_path, **kwargs)
    assert len(first.succeeded) == 3
    store = ResultStore(tmp_path)
    paths = [store.path(job) for job in first.jobs]
    mtimes = [p.stat().st_mtime_ns for p in paths]
    # An interruption: seed 1's job never finished, a write was cut (its temporary file)
    paths[1].unlink()
    (store.results_dir / f".{paths[1].name}.abc.tmp").write_text("{")
    CALLS.clear()
    second = run_benchmark(protocol, tmp_path, **kwargs)
    assert CALLS == [(WALL, 1)]  # only the unfinished job ran
    assert [j.name for j in second.skipped] == [first.jobs[0].name, first.jobs[2].name]
    assert [paths[0].stat().st_mtime_ns, paths[2].stat().st_mtime_ns] == [mtimes[0], mtimes[2]]
    assert not list(store.results_dir.glob("*.tmp"))
    # A corrupt result counts as missing
    paths[2].write_text('{"format": "tcl_sb3.benchmark.result", "status": "o')
    CALLS.clear()
    run_benchmark(protocol, tmp_path, **kwargs)
    assert CALLS == [(WALL, 2)]


def test_interrupted_benchmark_resumes(tmp_path: Path) -> None:
    """Stop a real `tcl bench` mid-run, then resume it: finished jobs are not rerun."""
    args = [
        sys.executable, "-m", "tcl_sb3.cli", "bench", "--registry", "tests.test_benchmark:REGISTRY",
        "--methods", "fake", "--envs", "WallFollow", "--seeds", "0,1", "--workers", "1",
        "--transfer-timesteps", "150", "--episodes", "2", "--out", str(tmp_path), "--no-progress",
    ]  # fmt: skip
    env = {**os.environ, "TCL_TEST_SLOW_SEED": "1", "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True)
    results = tmp_path / "results"
    try:
        deadline = time.monotonic() + 90
        while not list(results.glob("fake__*seed0*.json")):
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the first job did not finish in time"
            time.sleep(0.2)
        proc.terminate()  # SIGTERM: stops like Ctrl-C
        assert proc.wait(timeout=30) == 130
    finally:
        proc.kill()
        proc.wait()
    (done,) = list(results.glob("*.json"))
    assert not list(results.glob(".*.tmp"))
    mtime = done.stat().st_mtime_ns
    CALLS.clear()
    # Resume with the same command (the default budgets of the small protocol are overridden
    # in the same way, so the job keys match)
    code = bench_cli.main(args[args.index("--registry") + 2 :], registry=REGISTRY)
    assert code == 0
    assert CALLS == [(WALL, 1)]
    assert done.stat().st_mtime_ns == mtime
    assert len(list(results.glob("*.json"))) == 2


def test_failing_method_is_recorded_and_others_finish(tmp_path: Path) -> None:
    argv = [
        "--methods", "broken,fake", "--envs", "WallFollow", "--seeds", "0", "--workers", "1",
        "--transfer-timesteps", "150", "--episodes", "2", "--out", str(tmp_path), "--no-progress",
    ]  # fmt: skip
    assert bench_cli.main(argv, registry=REGISTRY) == 1  # 1: some job failed
    results = {r["method"]: r for r in load_results(tmp_path)}
    assert results["fake"]["status"] == "ok"
    broken = results["broken"]
    assert broken["status"] == "failed" and broken["error_type"] == "RuntimeError"
    assert "boom" in broken["error_message"] and "Traceback" in broken["error"]
    assert "broken_learn" in broken["error"]
    report = (tmp_path / "report.md").read_text()
    assert "## Failures" in report and "boom" in report
    # Not rerun on resume, rerun with --retry-failed
    path = next((tmp_path / "results").glob("broken__*.json"))
    mtime = path.stat().st_mtime_ns
    assert bench_cli.main(argv, registry=REGISTRY) == 1
    assert path.stat().st_mtime_ns == mtime
    CALLS.clear()
    assert bench_cli.main([*argv, "--retry-failed"], registry=REGISTRY) == 1
    assert path.stat().st_mtime_ns != mtime
    assert CALLS == []  # the fake method's finished job is not rerun


def test_tcl_from_a_local_registry(tmp_path: Path) -> None:
    run = run_wall(tmp_path, ["tcl"])
    assert run.ok, load_results(tmp_path)[0]["error"]
    (result,) = load_results(tmp_path)
    assert result["job"]["method_kwargs"]["reward_learning"]["batch_size"] == 32
    assert result["job"]["learn_timesteps"] == 200
    assert result["correlations"]["samples"] == 100  # a LearnedConstraint, via transfer()
    assert np.isfinite(result["threshold"])


def test_jobs_are_keyed_and_deterministic() -> None:
    (job,) = plan_jobs(tiny(envs=(tiny().env(WALL),)), ["fake"], REGISTRY)
    assert job.entry_point == "tests.test_benchmark:fake_learn"
    assert job.key == Job.from_dict(job.as_dict()).key
    assert job.key == dataclasses.replace(job, entry_point="elsewhere:fake_learn").key
    assert job.key != dataclasses.replace(job, seed=1).key
    assert job.key != dataclasses.replace(job, transfer_timesteps=151).key
    first, second = run_job(job), run_job(job)
    assert first["status"] == second["status"] == "ok"
    assert metrics_of(first) == metrics_of(second)


def test_keys_of_earlier_results_stay_valid() -> None:
    # Computed by the code before `mirror_demonstrations` was a field: results written then
    # must still be found (and not rerun) when a benchmark resumes
    job = Job(
        method="fake",
        env_id="TCL/TrayCarry-v0",
        seed=3,
        scenarios=("T-demo",),
        episodes=5,
        learn_timesteps=100,
        transfer_timesteps=200,
        demonstrations=32,
        demonstration_ratio=0.25,
    )
    assert job.key == "4d9b9b39a8d02659"
    assert dataclasses.replace(job, mirror_demonstrations=True).key != job.key


#: Keys of the committed results of the paper's protocol (``benchmarks/results/bench_full``),
#: WallFollow seed 0: the entry point's path is not part of a key. They ran with a per-step
#: indicator limit of 0.01 (:data:`COMMITTED_INDICATOR_LIMIT`).
COMMITTED_INDICATOR_LIMIT = 0.01
COMMITTED_FULL_KEYS = {
    "gc": "2c0fe107ee25490e",
    "ac": "78055fbfade04f41",
    "icl_soft": "4d3c44d59610e3ac",
    "fc": "b290825b99bf67c1",
    "icrl": "9bf0840aaef71ccd",
    "tcl": "b18f985696feff11",
    EXPERT: "933cbabf7d1bcdc4",
    TRUE_COST: "b0e0afeb708cf65c",
}


def test_the_full_protocol_finds_its_committed_results() -> None:
    registry = default_registry()
    committed = dataclasses.replace(FULL, indicator_limit=COMMITTED_INDICATOR_LIMIT)
    jobs = plan_jobs(committed, default_methods(registry), registry)
    keys = {job.method: job.key for job in jobs if job.env_id == WALL and job.seed == 0}
    assert keys == COMMITTED_FULL_KEYS
    folder = ROOT / "benchmarks" / "results" / "bench_full"
    if folder.is_dir():  # resuming the committed folder runs nothing
        assert ResultStore(folder).pending(jobs) == []
    # The current protocol's limit (0) is a new transfer for every learned method; the
    # references transfer no learned constraint and keep their results
    current = plan_jobs(FULL, default_methods(registry), registry)
    current_keys = {job.method: job.key for job in current if job.env_id == WALL and job.seed == 0}
    assert FULL.indicator_limit == 0.0
    for method, key in COMMITTED_FULL_KEYS.items():
        reference = method in (EXPERT, TRUE_COST)
        assert (current_keys[method] == key) == reference, method


def test_mirrored_demonstrations_reach_every_method_alike(tmp_path: Path) -> None:
    from tcl_sb3.benchmark.jobs import _demonstrations
    from tcl_sb3.demonstrations import as_transitions

    tray = dataclasses.replace(tiny().env("TCL/TrayCarry-v0"), scenarios=("T-demo",))
    methods = ["fake", TRUE_COST, EXPERT]
    plain = plan_jobs(tiny(envs=(tray,), demonstrations=4), methods, REGISTRY)
    mirrored = plan_jobs(
        tiny(envs=(tray,), demonstrations=4, mirror_demonstrations=True), methods, REGISTRY
    )
    flags = {j.method: j.mirror_demonstrations for j in mirrored}
    assert flags == {"fake": True, TRUE_COST: True, EXPERT: False}  # the expert learns nothing
    for before, after in zip(plain[:2], mirrored[:2], strict=True):
        n = len(as_transitions(_demonstrations(before, for_transfer=True)))
        doubled = as_transitions(_demonstrations(after, for_transfer=True))
        assert len(doubled) == 2 * n > 0
        # the images: TrayCarry's x coordinates (index 0) change sign
        np.testing.assert_allclose(doubled.obs[n:, 0], -doubled.obs[:n, 0])
    with pytest.raises(ValueError, match="WallFollow-v0 declares no mirror symmetry"):
        plan_jobs(tiny(mirror_demonstrations=True), ["fake"], REGISTRY)
    protocol = tiny(envs=(tray,), demonstrations=4, mirror_demonstrations=True)
    run = run_benchmark(
        protocol, tmp_path, methods=["fake"], registry=REGISTRY, backend=LocalBackend(1),
        progress=False,
    )  # fmt: skip
    assert run.ok, load_results(tmp_path)[0].get("error")
    assert (
        "mirror images (`--mirror-demonstrations`) in TrayCarry"
        in (tmp_path / "report.md").read_text()
    )


def test_planning_errors_are_clear() -> None:
    with pytest.raises(ValueError, match="Unknown method 'nope'"):
        plan_jobs(tiny(), ["nope"], REGISTRY)
    with pytest.raises(ValueError, match="importable"):
        plan_jobs(tiny(), ["local"], {"local": lambda *a, **k: None})
    bad = tiny(envs=(dataclasses.replace(tiny().env(WALL), scenarios=("moon",)),))
    with pytest.raises(ValueError, match="Unknown scenario 'moon'"):
        plan_jobs(bad, ["fake"], REGISTRY)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--backend", "spark"], "Unknown backend 'spark'"),
        (["--seeds", "0,x"], "--seeds must be comma-separated integers"),
        (["--envs", "Moon"], "unknown env 'Moon'"),
        (["--methods", "nope"], "Unknown method 'nope'"),
        (["--ray-address", "auto"], "--ray-address needs --backend ray"),
        (["--workers", "0"], "--workers must be >= 1"),
        (["--registry", "no_such_module:X"], "cannot import"),
        (
            ["--mirror-demonstrations", "--envs", "WallFollow"],
            "WallFollow-v0 declares no mirror symmetry",
        ),
        (["--scenarios", "moon"], "unknown scenario(s) ['moon'] in --scenarios"),
        (["--scenarios", ","], "--scenarios is empty"),
        (
            ["--envs", "WallFollow,TrayCarry", "--scenarios", "T-demo"],
            "keeps none of TCL/WallFollow-v0's test scenarios",
        ),
    ],
)
def test_bad_options_give_a_usage_error(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tcl_sb3.cli import main

    registry = [] if "--registry" in argv else ["--registry", "tests.test_benchmark:REGISTRY"]
    assert main(["bench", *registry, *argv, "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "results").exists()


def test_scenarios_option_narrows_the_test_grid(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["--methods", "expert", "--envs", "TrayCarry", "--scenarios", "L-demo,T-demo"]
    argv += ["--episodes", "2", "--workers", "1", "--no-progress", "--out", str(tmp_path)]
    assert bench_cli.main(argv) == 0, capsys.readouterr().err
    (result,) = load_results(tmp_path)
    # the protocol's order is kept, not the option's
    assert result["job"]["scenarios"] == ["T-demo", "L-demo"]
    assert set(result["scenarios"]) == {"T-demo", "L-demo"}
    report = (tmp_path / "report.md").read_text()
    assert "T-demo" in report and "L-demo" in report and "bar-random" not in report


def test_scenario_pieces_in_one_folder_report_as_one_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    common = ["--methods", "expert", "--envs", "TrayCarry", "--episodes", "2", "--workers", "1"]
    common += ["--no-progress"]
    pieces, whole = tmp_path / "pieces", tmp_path / "whole"
    for scenarios in ("L-demo", "T-demo"):
        argv = [*common, "--scenarios", scenarios, "--out", str(pieces)]
        assert bench_cli.main(argv) == 0, capsys.readouterr().err
    assert bench_cli.main([*common, "--scenarios", "T-demo,L-demo", "--out", str(whole)]) == 0
    assert len(load_results(pieces)) == 2
    from tcl_sb3.benchmark.report import Results

    (combined,) = Results(load_results(pieces)).all
    # a piece written before a job field existed (it has its default) still combines
    older, newer = load_results(pieces)
    del older["job"]["mirror_demonstrations"]
    assert len(Results([older, newer]).all) == 1
    (single,) = Results(load_results(whole)).all
    # the protocol's order, and the same per-episode outcomes as one run over both
    assert list(combined["scenarios"]) == ["T-demo", "L-demo"]
    for name in ("T-demo", "L-demo"):
        outcomes = combined["scenarios"][name]["per_episode"]
        assert outcomes == single["scenarios"][name]["per_episode"]
    report = (pieces / "report.md").read_text()
    assert "combined" in report and "Warning" not in report
    table = report.split("## Task success on TrayCarry")[1].split("##")[0]
    assert "T / demo" in table and "L / demo" in table
    # overlapping pieces are not combined: the latest is used, with a warning
    argv = [*common, "--scenarios", "T-demo,L-demo", "--out", str(pieces)]
    assert bench_cli.main(argv) == 0, capsys.readouterr().err
    assert "several results" in (pieces / "report.md").read_text()


def test_report_only_without_results(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert bench_cli.main(["--report-only", "--out", str(tmp_path)]) == 2
    assert "No benchmark results" in capsys.readouterr().err


def test_missing_ray_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"tcl-rl\[ray\]"):
        import_ray()


def test_a_constraint_without_the_interface_fails_its_job(tmp_path: Path) -> None:
    run = run_wall(tmp_path, ["no_dims"], report=False)
    (result,) = load_results(tmp_path)
    assert run.failed and result["error_type"] == "TypeError"
    assert "observation_dim" in result["error_message"]


def test_local_process_pool(tmp_path: Path) -> None:
    run = run_wall(tmp_path, ["fake", "crash"], workers=2)
    # A dying worker fails its own job only; a job it took down is rerun
    assert run.failed == ["crash-WallFollow-v0-seed0"]
    assert run.succeeded == ["fake-WallFollow-v0-seed0"]
    results = {r["method"]: r for r in load_results(tmp_path)}
    assert results["crash"]["error_type"] == "BrokenProcessPool"
    assert "died" in results["crash"]["error"]
    # The same result as in this process: a job's result depends only on the job
    fake = results["fake"]
    assert metrics_of(run_job(Job.from_dict(fake["job"]))) == metrics_of(fake)


def test_ray_backend_on_a_local_ray(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    ray.init(
        address="local",  # a Ray of its own, even where one already runs on the machine
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {"PYTHONPATH": str(ROOT)}},
    )
    try:
        protocol = tiny(envs=(tiny().env(WALL),), seeds=(0, 1))
        run = run_benchmark(
            protocol,
            tmp_path,
            methods=["fake", "broken", EXPERT],
            registry=REGISTRY,
            backend=RayBackend(),
            progress=False,
        )
    finally:
        ray.shutdown()
    assert sorted(run.succeeded) == [
        "expert-WallFollow-v0-seed0",
        *(f"fake-WallFollow-v0-seed{s}" for s in (0, 1)),
    ]
    assert sorted(run.failed) == [f"broken-WallFollow-v0-seed{s}" for s in (0, 1)]
    results = load_results(tmp_path)
    assert {r["host"] for r in results}  # recorded where it ran
    assert all(isinstance(r["cpu"], str) and r["cpu"] for r in results)
    fake = next(r for r in results if r["method"] == "fake" and r["seed"] == 0)
    assert metrics_of(run_job(Job.from_dict(fake["job"]))) == metrics_of(fake)
    assert (tmp_path / "report.md").exists()


@pytest.mark.skipif(
    not os.path.isfile("/proc/cpuinfo") or platform.machine() not in ("x86_64", "AMD64"),
    reason="reads an x86 /proc/cpuinfo",
)
def test_cpu_signature_tells_cpus_with_one_model_name_apart() -> None:
    signature = cpu_signature()
    # family and model (not the marketing name) are what differ between EPYC generations
    assert {"vendor", "family", "model", "stepping", "torch_capability"} <= set(signature)
    assert signature["family"].isdigit() and signature["model"].isdigit()
    assert signature["torch_capability"] == torch.backends.cpu.get_cpu_capability()
