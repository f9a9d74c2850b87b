"""tcl bench's processes: pool workers end with the benchmark however it ends (``kill -9``
included), and one run at a time uses an output folder (a lock file)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from tcl_sb3.benchmark import cli as bench_cli
from tcl_sb3.benchmark.store import FolderInUse, ResultStore
from tests.test_benchmark import REGISTRY as BENCH_REGISTRY
from tests.test_benchmark import tiny

ROOT = Path(__file__).resolve().parents[1]


def sleepy_learn(
    env_id: str, demonstrations: Any = None, *, seed: int, total_timesteps: int, **kwargs: Any
) -> Any:
    """A method that trains for minutes: it marks its worker's pid, then sleeps."""
    (Path(os.environ["TCL_TEST_MARKERS"]) / str(os.getpid())).touch()
    time.sleep(600)
    raise AssertionError("not reached in the tests")


REGISTRY = {"sleepy": sleepy_learn}


def descendants(pid: int) -> set[int]:
    """Every process below ``pid``, from /proc."""
    parents: dict[int, int] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parents[int(entry.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, parent in parents.items() if parent in frontier} - found
        found |= frontier
    return found


def running(pid: int) -> bool:
    """Whether ``pid`` exists and is not a zombie waiting for its new parent to reap it."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_leaves_no_process_and_frees_the_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out, markers = tmp_path / "out", tmp_path / "markers"
    markers.mkdir()
    argv = [
        "--registry", "tests.test_benchmark_processes:REGISTRY", "--methods", "sleepy",
        "--envs", "WallFollow", "--seeds", "0,1", "--workers", "2", "--episodes", "1",
        "--out", str(out), "--no-progress",
    ]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT), "TCL_TEST_MARKERS": str(markers)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "tcl_sb3.cli", "bench", *argv],
        cwd=ROOT,
        env=env,
        stderr=subprocess.PIPE,
        text=True,
    )
    children: set[int] = set()
    try:
        deadline = time.monotonic() + 120
        while len(list(markers.iterdir())) < 2:  # both workers are training
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            assert time.monotonic() < deadline, "the workers did not start in time"
            time.sleep(0.2)
        children = descendants(proc.pid)
        workers = {int(p.name) for p in markers.iterdir()}
        # the two workers, the fork server and multiprocessing's resource tracker
        assert workers <= children and len(children) >= 4, children
        # A second run on the same folder fails at once, naming the first one
        code = bench_cli.main(argv, registry=REGISTRY)
        err = capsys.readouterr().err
        assert code == 2 and err.startswith("error: ") and len(err.splitlines()) == 1, err
        assert f"pid {proc.pid}" in err and str(out) in err
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        deadline = time.monotonic() + 10
        while any(running(p) for p in children) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [p for p in children if running(p)], "processes outlived the benchmark"
    finally:
        for pid in {proc.pid, *children}:
            if running(pid):
                os.kill(pid, signal.SIGKILL)
        proc.wait()
    with ResultStore(out).lock():  # the lock went with the killed run
        pass
    assert not list((out / "results").glob("*.json"))


def test_one_run_at_a_time_uses_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from tcl_sb3.benchmark import run_benchmark

    argv = ["--methods", "fake", "--envs", "WallFollow", "--seeds", "0", "--workers", "1"]
    argv += ["--out", str(tmp_path), "--no-progress"]
    with ResultStore(tmp_path).lock() as lock:
        assert lock.read_text().strip() == str(os.getpid())
        assert bench_cli.main(argv, registry=BENCH_REGISTRY) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: --out: another benchmark run") and err.count("\n") == 1
        assert f"(pid {os.getpid()})" in err and f"kill {os.getpid()}" in err
        with pytest.raises(FolderInUse, match=f"pid {os.getpid()}") as info:
            run_benchmark(
                tiny(), tmp_path, methods=["fake"], registry=BENCH_REGISTRY, progress=False
            )
        assert info.value.pid == os.getpid() and info.value.folder == tmp_path
        assert not (tmp_path / "plan.json").exists()  # nothing was planned or run
    assert lock.read_text() == ""  # released: no pid left behind
    with ResultStore(tmp_path).lock():  # and free again
        pass
