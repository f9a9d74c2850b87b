"""Jobs appended to a JSON-lines file as they finish, and the file read back."""

from __future__ import annotations

import argparse
from pathlib import Path

from tcl_sb3.benchmark.jsonl_jobs import add_job_arguments, read_jsonl, run_jobs, run_or_report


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


def test_the_command_line_runs_or_reports() -> None:
    parser = argparse.ArgumentParser()
    add_job_arguments(parser, "results.jsonl")
    called: list[tuple[str, int]] = []

    def run(args: argparse.Namespace) -> None:
        called.append(("run", args.workers))

    def report(args: argparse.Namespace) -> None:
        called.append(("report", args.workers))

    assert run_or_report(parser.parse_args([]), run, report) == 0
    assert run_or_report(parser.parse_args(["--report", "--workers", "3"]), run, report) == 0
    assert called == [("run", 2), ("report", 3)]
    assert "only report OUT/results.jsonl" in parser.format_help()
