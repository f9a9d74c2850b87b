"""``tcl bench --backend ray`` as users run it: it joins the Ray instance already running on
the machine (here one that the test starts with ``ray start --head``), and starts a local
one when none runs, a stale record of an ended ``ray start`` included.

Each test gives its Ray a folder of its own (``RAY_TMPDIR``: where ``ray start`` records
the instance and where ``ray.init()`` looks for it) and stops only the processes it
started, so that a Ray running on the machine or in another test is left alone.
"""

from __future__ import annotations

import logging
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tcl_sb3.benchmark.backends import RayBackend, running_ray_address
from tcl_sb3.benchmark.store import load_results

ROOT = Path(__file__).resolve().parents[1]
BENCH = [
    sys.executable, "-m", "tcl_sb3.cli", "bench", "--backend", "ray", "--workers", "1",
    "--registry", "tests.test_benchmark:REGISTRY", "--methods", "fake", "--envs", "WallFollow",
    "--seeds", "0", "--transfer-timesteps", "150", "--episodes", "2", "--no-progress",
]  # fmt: skip


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def ray_env() -> Iterator[dict[str, str]]:
    """The environment of a Ray of the test's own, and the cleanup of its processes."""
    # short: Ray's socket paths under it must fit in 107 bytes
    short = "/tmp" if os.path.isdir("/tmp") else None
    folder = Path(tempfile.mkdtemp(prefix="tcl-ray-", dir=short))
    env = {
        **os.environ,
        "RAY_TMPDIR": str(folder),
        "RAY_AUTH_TOKEN": secrets.token_hex(32),  # ray start's token, which the bench reads
        "PYTHONPATH": str(ROOT),  # the test registry, on Ray's workers
    }
    env.pop("RAY_ADDRESS", None)
    yield env
    for pid in processes_of(folder):  # whatever of this Ray still runs
        os.kill(pid, signal.SIGKILL)
    shutil.rmtree(folder, ignore_errors=True)


def processes_of(folder: Path) -> list[int]:
    """The processes whose command line names ``folder`` (Ray's, from /proc)."""
    found = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if str(folder).encode() in cmdline and int(entry.name) != os.getpid():
            found.append(int(entry.name))
    return found


def test_running_ray_address(
    ray_env: dict[str, str], monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    pytest.importorskip("ray")
    monkeypatch.setenv("RAY_TMPDIR", ray_env["RAY_TMPDIR"])
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert running_ray_address() is None  # nothing runs: a local Ray is started
    # The record of a head that ended without `ray stop`: nothing answers there
    record = Path(ray_env["RAY_TMPDIR"]) / "ray" / "ray_current_cluster"
    record.parent.mkdir()
    record.write_text(f"127.0.0.1:{free_port()}")
    with caplog.at_level(logging.WARNING, logger="tcl_sb3.benchmark.backends"):
        assert running_ray_address() is None
    assert "does not answer" in caplog.text
    # A listening head is joined, without the CPUs of a local Ray
    with socket.socket() as head:
        head.bind(("", 0))  # (Ray names this machine by its IP, not 127.0.0.1)
        head.listen()
        port = head.getsockname()[1]
        record.write_text(f"127.0.0.1:{port}")
        kwargs = RayBackend(workers=3).init_kwargs()
    assert kwargs["address"].endswith(f":{port}") and "num_cpus" not in kwargs
    # RAY_ADDRESS wins, as in ray.init(); "local" always starts a local Ray
    monkeypatch.setenv("RAY_ADDRESS", "10.0.0.1:6379")
    assert running_ray_address() == "10.0.0.1:6379"
    kwargs = RayBackend("local", workers=2).init_kwargs()
    assert kwargs["address"] == "local" and kwargs["num_cpus"] == 2


def test_bench_joins_a_running_ray(ray_env: dict[str, str], tmp_path: Path) -> None:
    pytest.importorskip("ray")
    record = Path(ray_env["RAY_TMPDIR"]) / "ray" / "ray_current_cluster"
    head = subprocess.Popen(
        [
            str(Path(sys.executable).parent / "ray"), "start", "--head", "--num-cpus", "1",
            "--port", "0", "--ray-client-server-port", str(free_port()),
            "--include-dashboard=false", "--disable-usage-stats", "--block",
        ],
        env=ray_env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not record.exists():
            assert head.poll() is None, head.stderr.read() if head.stderr else ""
            assert time.monotonic() < deadline, "ray start did not start in time"
            time.sleep(0.5)
        port = record.read_text().strip().rsplit(":", 1)[1]
        out = tmp_path / "out"
        bench = subprocess.run(
            [*BENCH, "--out", str(out)],
            env=ray_env,
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=400,
        )
        assert bench.returncode == 0, bench.stderr
        assert "joining the Ray instance running at" in bench.stderr
        assert f":{port} " in bench.stderr and "--workers 1 is ignored" in bench.stderr
        (result,) = load_results(out)
        assert result["status"] == "ok"
        assert head.poll() is None  # the bench left the instance it joined running
    finally:
        head.send_signal(signal.SIGTERM)  # `ray start --block` stops its processes
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
            head.wait()


def test_bench_starts_a_local_ray_when_none_runs(ray_env: dict[str, str], tmp_path: Path) -> None:
    pytest.importorskip("ray")
    # What an ended head leaves behind without `ray stop`: ray.init() alone would wait for it
    record = Path(ray_env["RAY_TMPDIR"]) / "ray" / "ray_current_cluster"
    record.parent.mkdir()
    record.write_text(f"127.0.0.1:{free_port()}")
    out = tmp_path / "out"
    bench = subprocess.run(
        [*BENCH, "--out", str(out)], env=ray_env, cwd=ROOT, capture_output=True, text=True,
        timeout=400,
    )  # fmt: skip
    assert bench.returncode == 0, bench.stderr
    assert "does not answer; starting a local Ray instead" in bench.stderr
    assert "starting a local Ray with 1 CPUs" in bench.stderr
    (result,) = load_results(out)
    assert result["status"] == "ok"


def test_a_cluster_that_does_not_answer_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    ray = pytest.importorskip("ray")
    from tcl_sb3.benchmark import cli as bench_cli
    from tests.test_benchmark import REGISTRY

    def no_cluster(**kwargs: object) -> None:
        raise ConnectionError("Could not find any running Ray instance.")

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", no_cluster)
    argv = ["--backend", "ray", "--ray-address", "auto", "--methods", "fake", "--envs"]
    argv += ["WallFollow", "--seeds", "0", "--out", str(tmp_path), "--no-progress"]
    assert bench_cli.main(argv, registry=REGISTRY) == 2
    error = capsys.readouterr().err.strip().splitlines()[-1]  # after the log of the plan
    assert error.startswith("error: Ray at auto: Could not find any running Ray instance.")
    assert "--ray-address local" in error
