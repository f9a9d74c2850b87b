"""A packed results folder (``results.jsonl.gz``): written atomically, read like ``results/``."""

from __future__ import annotations

import gzip
import json
from pathlib import Path
from typing import Any

import pytest

from tcl_sb3.benchmark import cli as bench_cli
from tcl_sb3.benchmark import run_benchmark
from tcl_sb3.benchmark.backends import LocalBackend
from tcl_sb3.benchmark.store import (
    PACK_FILE,
    RESULT_FORMAT,
    ResultStore,
    load_results,
    pack_bytes,
    read_pack,
    result_filename,
    write_pack,
)

from .test_benchmark import CALLS, REGISTRY, WALL, tiny


def _result(seed: int, key: str, **extra: Any) -> dict[str, Any]:
    return {
        "format": RESULT_FORMAT,
        "key": key,
        "name": f"tcl-WallFollow-v0-seed{seed}",
        "method": "tcl",
        "env_id": WALL,
        "seed": seed,
        "status": "ok",
        **extra,
    }


def _write_loose(root: Path, *results: dict[str, Any]) -> None:
    (root / "results").mkdir(parents=True, exist_ok=True)
    for r in results:
        (root / "results" / result_filename(r)).write_text(json.dumps(r, indent=1))


def test_pack_holds_the_loose_results_and_reads_back_equal(tmp_path: Path) -> None:
    results = [_result(1, "b" * 16, threshold=0.25), _result(0, "a" * 16, scenarios={"x": {}})]
    _write_loose(tmp_path, *results)
    before = load_results(tmp_path)
    path = write_pack(tmp_path)
    assert path == tmp_path / PACK_FILE
    assert not (tmp_path / "results").exists()  # the packed files are removed
    assert load_results(tmp_path) == before
    assert [r["seed"] for r in read_pack(path)] == [0, 1]  # in file-name order
    # one compact result JSON per line, no time stamp in the gzip header
    lines = gzip.decompress(path.read_bytes()).decode().splitlines()
    assert [json.loads(line) for line in lines] == before
    assert path.read_bytes() == pack_bytes(reversed(before))
    assert path.read_bytes()[4:8] == b"\0\0\0\0"  # MTIME


def test_a_loose_file_replaces_its_packed_result(tmp_path: Path) -> None:
    _write_loose(tmp_path, _result(0, "a" * 16, threshold=0.1))
    write_pack(tmp_path)
    _write_loose(tmp_path, _result(0, "a" * 16, threshold=0.2), _result(1, "c" * 16))
    assert [r.get("threshold") for r in load_results(tmp_path)] == [0.2, None]
    write_pack(tmp_path, remove_loose=False)
    assert len(list((tmp_path / "results").glob("*.json"))) == 2
    assert [r.get("threshold") for r in read_pack(tmp_path / PACK_FILE)] == [0.2, None]


def test_a_resumed_benchmark_skips_the_packed_jobs(tmp_path: Path) -> None:
    protocol = tiny(envs=(tiny().env(WALL),), seeds=(0, 1))
    kwargs: dict[str, Any] = dict(
        methods=["fake"], registry=REGISTRY, backend=LocalBackend(1), progress=False, report=False
    )
    first = run_benchmark(protocol, tmp_path, **kwargs)
    store = ResultStore(tmp_path)
    store.path(first.jobs[1]).unlink()  # seed 1 not run yet
    write_pack(tmp_path)
    assert ResultStore(tmp_path).status(first.jobs[0]) == "ok"
    CALLS.clear()
    second = run_benchmark(protocol, tmp_path, **kwargs)
    assert CALLS == [(WALL, 1)]  # seed 0 is read from the pack
    assert [j.name for j in second.skipped] == [first.jobs[0].name]
    assert len(load_results(tmp_path)) == 2


@pytest.mark.parametrize(
    "content, message",
    [
        (b"not gzip", "not a readable results pack"),
        (gzip.compress(b'{"format": "other"}\n', mtime=0), "line 1 is not a benchmark result"),
        (gzip.compress(b'{"format": "tcl_sb3.benchmark.result",\n', mtime=0), "line 1 is not JSON"),
        (gzip.compress(b"[" * 100 + b"]" * 100 + b"\n", mtime=0), "MAX_JSON_DEPTH"),
        (gzip.compress(b'{"a": NaN}\n', mtime=0), "not JSON"),
    ],
    # Named ids: the contents' gzip headers would otherwise differ between xdist workers
    ids=["not-gzip", "other-format", "truncated-json", "too-deep", "nan"],
)
def test_an_unreadable_pack_is_a_value_error_naming_it(
    tmp_path: Path, content: bytes, message: str
) -> None:
    (tmp_path / PACK_FILE).write_bytes(content)
    with pytest.raises(ValueError, match=message):
        load_results(tmp_path)


def test_a_line_over_the_cap_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from tcl_sb3.benchmark import store

    _write_loose(tmp_path, _result(0, "a" * 16, note="x" * 200))
    write_pack(tmp_path)
    monkeypatch.setattr(store, "MAX_PACKED_RESULT_BYTES", 100)
    with pytest.raises(ValueError, match="line 1 is over MAX_PACKED_RESULT_BYTES"):
        read_pack(tmp_path / PACK_FILE)


def test_tcl_bench_pack_then_report(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = {
        "episodes": 2,
        "task_success_rate": 0.5,
        "goal_completion_rate": 1.0,
        "violation_rate": 0.1,
        "episode_violation_rate": 0.5,
        "per_episode": {
            "success": [True, False],
            "goal_reached": [True, True],
            "violations": [0, 3],
        },
    }
    job = {"scenarios": ["sinusoidal"], "learn_timesteps": 10, "transfer_timesteps": 10}
    _write_loose(
        tmp_path,
        _result(0, "a" * 16, kind="learned", job=job, scenarios={"sinusoidal": scenario}),
    )
    assert bench_cli.main(["--pack", "--report-only", "--out", str(tmp_path)]) == 0
    assert (tmp_path / PACK_FILE).is_file() and not (tmp_path / "results").exists()
    report = (tmp_path / "report.md").read_text()
    assert "| WallFollow | TCL | 1 | 2 | 1 | 0 (0%) | 1 (100%) |" in report
    assert bench_cli.main(["--pack", "--out", str(tmp_path / "none")]) == 2
    assert "No benchmark results" in capsys.readouterr().err
