"""``benchmarks/bench_paper_grid.py --summarize``: the README's table from one bench folder."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from .conftest import load_benchmark_script

BENCH_FULL = Path(__file__).resolve().parents[1] / "benchmarks" / "results" / "bench_full"


def test_summarize_prints_the_committed_full_protocol_table(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    before = sorted(p.name for p in BENCH_FULL.rglob("*"))
    script = load_benchmark_script("bench_paper_grid")
    monkeypatch.setattr(sys, "argv", ["bench_paper_grid.py", "--summarize", str(BENCH_FULL)])
    script.main()
    rows = {
        line.split(" | ")[0].lstrip("| "): line.strip("| ").split(" | ")
        for line in capsys.readouterr().out.splitlines()
        if line.startswith("| ") and not line.startswith("| Method")
    }
    # the numbers README.md and docs/benchmark.md quote, redrawn from the result files
    assert rows["TCL"][1:6] == ["85.4 ± 17.1", "85.1 ± 11.8", "85.3 ± 10.6", "0.11 ± 0.01", "3"]
    assert rows["TCL"][6:8] == ["96.7 ± 0.6", "0.10 ± 0.03"]
    assert rows["SACLag on true cost (reference)"][3] == "87.9 ± 6.7"
    assert len(rows) == 8  # six methods and two references
    assert sorted(p.name for p in BENCH_FULL.rglob("*")) == before  # it writes nothing
