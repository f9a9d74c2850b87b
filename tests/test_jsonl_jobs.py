"""Jobs appended to a JSON-lines file as they finish, and the file read back."""

from __future__ import annotations

from pathlib import Path

from tcl_sb3.benchmark.jsonl_jobs import read_jsonl, run_jobs


def test_results_are_appended_and_read_back(tmp_path: Path) -> None:
    results = tmp_path / "results.jsonl"
    assert read_jsonl(results) == []  # no file yet: nothing done
    jobs = [{"seed": 0}, {"seed": 1}]
    # `dict` is a picklable job function: each result is a copy of its job
    yielded = list(run_jobs(dict, jobs, results, workers=1))
    assert sorted(r["seed"] for r in yielded) == [0, 1]
    list(run_jobs(dict, [{"seed": 2}], results, workers=1))  # appends, keeps the others
    results.write_text(results.read_text() + "\n")  # a blank line is skipped
    assert sorted(r["seed"] for r in read_jsonl(results)) == [0, 1, 2]
